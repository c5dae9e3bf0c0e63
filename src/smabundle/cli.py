"""The ``smabundle`` command line: argument parsing only; the work is in the library.

Each sub-command lives in ``smabundle.commands.<module>`` and provides
``register(subparsers)`` (adds its parser, sets ``func``) and the function it
sets, ``run(args) -> int``. A user mistake raises a :class:`SmabundleError`,
printed here as one line with exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import SmabundleError

#: Sub-command modules, in the order ``smabundle --help`` lists them.
COMMAND_MODULES = (
    "params",
    "openloop",
    "linear",
    "design",
    "simulate",
    "reproduce",
    "sweep",
    "bench",
    "run",
    "rig_sim",
    "report",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse's code too)
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """``--config FILE`` and ``--set section.field=value`` for commands that take a config."""
    parser.add_argument("--config", metavar="FILE", help="TOML file overriding the paper configuration")
    parser.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="SECTION.FIELD=VALUE",
        help="override one parameter (repeatable)",
    )


def config_from_args(args: argparse.Namespace):
    from .params import resolve_config

    return resolve_config(getattr(args, "config", None), getattr(args, "sets", []))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="smabundle", description="SMA wire-bundle actuator toolkit (Lee & Mavroidis 2002)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__package__}.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SmabundleError as exc:
        print(f"smabundle {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"smabundle {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stderr.close()
        return 0
