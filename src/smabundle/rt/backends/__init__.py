"""Rig backends by name, imported only when chosen.

``--backend NAME[:ARG]`` picks an entry of :data:`BACKENDS` (``sim``, ``serial:PORT``) or
of the ``smabundle.backends`` entry-point group (a lab's own package). Each entry names
its module and factory and the third-party modules it needs; nothing is imported until
the backend is chosen, and a missing driver gives a one-line install hint.

Adding a backend (NI-DAQmx, LabJack, ...; ``docs/rig-protocol.md`` "Adding a backend"):

1. subclass :class:`~smabundle.rt.backends.base.Backend` (``open``, ``read`` -> ``Sample``,
   ``write``, ``close``), import the driver inside ``open()`` or at the top of its own
   module, raise :class:`~smabundle.rt.safety.FaultError` for link faults;
2. give it a factory ``create(arg, ctx) -> Backend`` (``ctx`` is a :class:`BackendContext`);
3. register it: ``register_backend(BackendSpec("nidaqmx", "mylab.daq", "create",
   requires=("nidaqmx",), install_hint="python -m pip install nidaqmx"))``, or, from a
   separate package, an entry point ``[project.entry-points."smabundle.backends"]
   nidaqmx = "mylab.daq:SPEC"`` pointing at such a ``BackendSpec``.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import dataclass, field
from typing import Any

from ...errors import ConfigError
from .base import Backend, Sample


@dataclass(frozen=True)
class BackendContext:
    """What a backend factory gets besides its ``ARG``: configuration, clock, rate, options."""

    config: Any
    clock: Any
    rate_hz: float
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class BackendSpec:
    """A registered backend: where its factory lives and which drivers it needs."""

    name: str
    module: str
    factory: str
    requires: tuple[str, ...] = ()
    install_hint: str = ""
    needs_arg: bool = False
    help: str = ""


def _create_sim(arg, ctx: BackendContext) -> Backend:
    from .sim import SimBackend

    if arg:
        raise ConfigError(f"--backend sim takes no argument, got sim:{arg}")
    return SimBackend(ctx.config, ctx.clock, seed=ctx.options.get("seed"), noise=ctx.options.get("noise", True))


def _create_serial(arg, ctx: BackendContext) -> Backend:
    from .serial import SerialBackend

    opts = ctx.options
    period = 1.0 / ctx.rate_hz
    timeout_s = opts.get("timeout_s") or 0.6 * period
    # a timeout fault after 15 ms (--max-stale-ms) without a fresh measurement (at least 3
    # ticks): far shorter than the bundle's thermal time constant (about a second), longer
    # than a scheduling hiccup
    max_stale_s = opts.get("max_stale_s") or 0.015
    max_missed = max(3, math.ceil(max_stale_s * ctx.rate_hz - 1e-9))
    return SerialBackend(arg, baud=opts.get("baud", 115200), timeout_s=timeout_s, max_missed=max_missed,
                         poll=bool(opts.get("poll", False)))


BACKENDS: dict[str, BackendSpec] = {
    "sim": BackendSpec("sim", __name__, "_create_sim", help="the simulated rig, in process"),
    "serial": BackendSpec(
        "serial",
        __name__,
        "_create_serial",
        requires=("serial",),
        install_hint="python -m pip install pyserial",
        needs_arg=True,
        help="a rig speaking docs/rig-protocol.md on serial:PORT",
    ),
}


def register_backend(spec: BackendSpec) -> None:
    """Add (or replace) a backend in the registry."""
    if not spec.name or ":" in spec.name:
        raise ConfigError(f"backend name {spec.name!r} must be non-empty and without ':'")
    BACKENDS[spec.name] = spec


def _entry_point_spec(name: str) -> BackendSpec | None:
    from importlib.metadata import entry_points

    for ep in entry_points(group="smabundle.backends"):
        if ep.name == name:
            spec = ep.load()
            if not isinstance(spec, BackendSpec):
                raise ConfigError(f"entry point smabundle.backends:{name} must be a BackendSpec")
            return spec
    return None


def parse_backend(text: str) -> tuple[str, str | None]:
    """``"serial:/dev/ttyACM0"`` -> ``("serial", "/dev/ttyACM0")``; ``"sim"`` -> ``("sim", None)``."""
    name, sep, arg = str(text).partition(":")
    return name.strip().lower(), (arg if sep else None)


def make_backend(text: str, ctx: BackendContext) -> Backend:
    """The backend named by ``--backend`` text; its driver is imported here, not before."""
    name, arg = parse_backend(text)
    spec = BACKENDS.get(name) or _entry_point_spec(name)
    if spec is None:
        known = ", ".join(f"{n}{':PORT' if s.needs_arg else ''}" for n, s in BACKENDS.items())
        raise ConfigError(f"unknown backend {text!r}; expected one of {known}")
    if spec.needs_arg and not arg:
        raise ConfigError(f"backend {name!r} needs an argument: --backend {name}:PORT")
    for module in spec.requires:
        if importlib.util.find_spec(module) is None:
            hint = f": {spec.install_hint}" if spec.install_hint else ""
            raise ConfigError(f"backend {name!r} needs the Python package providing {module!r}{hint}")
    factory = getattr(importlib.import_module(spec.module), spec.factory)
    return factory(arg, ctx)


__all__ = ["Backend", "Sample", "BackendContext", "BackendSpec", "BACKENDS", "register_backend", "make_backend",
           "parse_backend"]
