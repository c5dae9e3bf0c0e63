"""``smabundle reproduce [--out DIR]``: the paper's Section 6 on the simulated rig."""

from __future__ import annotations

import argparse

from .. import cli
from ..errors import ParameterError


def run(args) -> int:
    from ..report.reproduction import reproduce

    if not args.duration_scale > 0:
        raise ParameterError(f"--duration-scale {args.duration_scale!r} must be positive")
    config = cli.config_from_args(args)
    out = reproduce(config, args.out, seed=args.seed, duration_scale=args.duration_scale,
                    figures=not args.no_figures)
    for key, path in out["files"].items():
        print(f"{key}: {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "reproduce", help="all of the paper's experiments: metrics.json, Fig. 3-6, report.md",
        description="Run the 1 mm step, the staircase and the square wave for LQR, H2 and PID on the "
                    "simulated rig; write metrics.json, figures beside the paper's Fig. 3-6 and report.md "
                    "with every published figure next to ours (pass/fail). Progress goes to stderr.",
    )
    p.add_argument("--out", default="reproduction", metavar="DIR", help="output directory (default ./reproduction)")
    p.add_argument("--seed", type=int, default=None, help="noise seed (default sensors.seed)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--duration-scale", type=float, default=1.0, help=argparse.SUPPRESS)  # smoke tests
    cli.add_config_arguments(p)
    p.set_defaults(func=run)
