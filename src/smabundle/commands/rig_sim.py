"""``smabundle rig-sim``: the simulated rig firmware on a pseudo-terminal (or a given port).

    smabundle rig-sim [--port auto|PATH] [--port-file FILE] [--fault KIND@N[:ARG] ...]

``--port auto`` (the default) creates a pty pair, prints ``rig-sim: serving on /dev/pts/N``
(and writes the path to ``--port-file`` if given); point ``smabundle run --backend
serial:/dev/pts/N`` at it. ``--port PATH`` opens an existing device instead (one end of a
``socat`` pair, a real serial line for a loopback test). It serves until SIGINT/SIGTERM,
``--idle-exit S`` seconds without input, or an injected ``disconnect``.
"""

from __future__ import annotations

import os
import signal
import sys
import tty

from .. import cli
from ..errors import ConfigError


def run(args) -> int:
    from ..rt.clock import set_realtime_priority
    from ..rt.firmware import FaultSpec, RigFirmware, open_pty

    config = cli.config_from_args(args)
    faults = [FaultSpec.parse(f) for f in args.fault]
    if args.watchdog_ms <= 0:
        raise ConfigError(f"--watchdog-ms {args.watchdog_ms!r} must be positive")
    if args.lockstep_ms is not None and not args.lockstep_ms > 0:
        raise ConfigError(f"--lockstep-ms {args.lockstep_ms!r} must be positive")
    if args.idle_exit is not None and not args.idle_exit > 0:
        raise ConfigError(f"--idle-exit {args.idle_exit!r} must be positive")
    keep = []
    if args.port == "auto":
        fd, slave, path = open_pty()
        keep.append(slave)
    else:
        path = args.port
        try:
            fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        except OSError as exc:
            raise ConfigError(f"cannot open --port {path!r}: {exc.strerror}") from None
        try:
            tty.setraw(fd)
        except Exception:  # not a terminal (a FIFO, say): bytes pass unchanged anyway
            pass
    scheduling = set_realtime_priority(args.rt_priority)
    fw = RigFirmware(
        fd, config, lockstep_s=None if args.lockstep_ms is None else args.lockstep_ms * 1e-3,
        watchdog_s=args.watchdog_ms * 1e-3, faults=faults, seed=args.seed, noise=not args.no_noise,
        keep_fds=keep, keep_state=args.keep_state,
    )
    if args.port_file:
        tmp = f"{args.port_file}.tmp"
        with open(tmp, "w") as fh:
            fh.write(path + "\n")
        os.replace(tmp, args.port_file)  # appears complete or not at all
    print(f"rig-sim: serving on {path} [{scheduling}]", flush=True)

    def _stop(signum, frame):
        fw.stop()

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        served = fw.serve(idle_timeout_s=args.idle_exit)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    print(
        f"rig-sim: {served} sample requests, {fw.commands} commands, {fw.watchdog_trips} watchdog trips; "
        f"output at 0 V",
        file=sys.stderr,
    )
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "rig-sim",
        help="simulated rig firmware speaking the serial protocol on a pty, with fault injection",
        description="The simulated plant and sensors behind the serial rig protocol of "
        "docs/rig-protocol.md, on a new pseudo-terminal (printed) or a given device. "
        "Faults: drop@N[:K], corrupt@N[:K], stall@N[:S], disconnect@N, stuck@N:CH, nan@N:CH, "
        "overcurrent@N (N: sample request number; CH: position, force, current).",
    )
    cli.add_config_arguments(p)
    p.add_argument("--port", default="auto", metavar="auto|PATH",
                   help="'auto': create a pty pair and print its slave path (default); PATH: open that device")
    p.add_argument("--port-file", metavar="FILE", help="also write the port path to FILE")
    p.add_argument("--fault", action="append", default=[], metavar="KIND@N[:ARG]", help="inject a fault (repeatable)")
    p.add_argument("--watchdog-ms", type=float, default=50.0, metavar="MS",
                   help="no command for this long -> 0 V (default 50)")
    p.add_argument("--lockstep-ms", type=float, metavar="MS",
                   help="advance the plant exactly MS per sample request instead of in real time")
    p.add_argument("--idle-exit", type=float, metavar="S", help="exit after S seconds without input")
    p.add_argument("--rt-priority", type=int, default=20, metavar="P",
                   help="SCHED_FIFO priority if permitted; 0: normal scheduling (default 20)")
    p.add_argument("--keep-state", action="store_true",
                   help="carry the bundle's state over from one host session to the next (default: each "
                        "connection starts from rest at ambient)")
    p.add_argument("--seed", type=int, help="sensor noise seed (default sensors.seed)")
    p.add_argument("--no-noise", action="store_true", help="noise-free sensors")
    p.set_defaults(func=run)
