"""``smabundle run``: a controller on a rig (simulated or serial) in real time, logged per tick.

    smabundle run --backend sim | serial:PORT [--baud N] --controller lqr|h2|pid
                  --reference step:1|staircase|square|csv:FILE --duration S --log FILE
                  [--rate-hz 200]

Exit status: 0 after a complete run; 3 after a rig fault (one line on stderr says what and
when; the log holds the fault record); 130 after Ctrl-C and 143 after SIGTERM (0 V, clean
close); 2 for a usage or configuration mistake.
"""

from __future__ import annotations

import sys

from .. import cli
from ..errors import ConfigError, SmabundleError


def build(args):
    """Everything a run needs from the arguments: (config, controller, reference array, ...)."""
    from ..control import make_controller
    from ..rt.backends import BackendContext, make_backend
    from ..rt.clock import MonotonicClock
    from ..rt.loop import check_rate, config_at_rate
    from ..rt.safety import SafetyLimits
    from ..sim.filters import ButterworthFilter
    from ..sim.references import parse_reference

    base = cli.config_from_args(args)
    rate = check_rate(args.rate_hz if args.rate_hz is not None else base.sim.control_rate_Hz)
    config = config_at_rate(base, rate)
    ref = parse_reference(args.reference)
    duration = ref.default_duration_s if args.duration is None else args.duration
    if not duration > 0:
        raise ConfigError(f"--duration {duration!r} must be a positive number of seconds")
    period = 1.0 / rate
    reference = ref.sample_m(duration, period)
    try:
        controller = make_controller(args.controller, config)
    except SmabundleError as exc:
        raise ConfigError(f"controller {args.controller!r} at {rate:g} Hz: {exc}") from None
    filters = [ButterworthFilter.from_config(config) for _ in range(3)]
    spin_us = min(500.0, 0.1e6 * period) if args.spin_us is None else args.spin_us
    if not 0 <= spin_us <= 1e6 * period:
        raise ConfigError(f"--spin-us {args.spin_us!r} must be in 0..{1e6 * period:g} (one period)")
    clock = MonotonicClock(spin_s=spin_us * 1e-6)
    options = {"baud": args.baud, "seed": args.seed, "noise": not args.no_noise, "poll": args.poll}
    if args.timeout_ms is not None:
        if not args.timeout_ms > 0:
            raise ConfigError(f"--timeout-ms {args.timeout_ms!r} must be positive")
        options["timeout_s"] = args.timeout_ms * 1e-3
    if args.max_stale_ms is not None:
        if not args.max_stale_ms > 0:
            raise ConfigError(f"--max-stale-ms {args.max_stale_ms!r} must be positive")
        options["max_stale_s"] = args.max_stale_ms * 1e-3
    backend = make_backend(args.backend, BackendContext(config, clock, rate, options))
    limits = SafetyLimits.from_config(config, rate, stuck_s=args.stuck_s)
    return config, controller, ref, reference, duration, filters, clock, backend, limits


def run(args) -> int:
    from ..rt.clock import set_realtime_priority
    from ..rt.log import TickLog
    from ..rt.loop import run_loop

    config, controller, ref, reference, duration, filters, clock, backend, limits = build(args)
    rate = config.sim.control_rate_Hz
    scheduling = set_realtime_priority(args.rt_priority)
    # default: 50 ms of overrun ticks in a row (10 at 200 Hz, 50 at 1 kHz), at least 3
    max_overruns = max(3, int(round(0.05 * rate))) if args.max_overruns is None else args.max_overruns
    if max_overruns < 0:
        raise ConfigError(f"--max-overruns {max_overruns!r} must be >= 0")
    meta = {
        "command": " ".join(sys.argv),
        "controller": args.controller,
        "reference": ref.spec,
        "reference_kind": ref.kind,
        "plateaus": [list(p) for p in ref.plateaus(duration)],
        "duration_s": duration,
        "rate_hz": rate,
        "period_s": 1.0 / rate,
        "feedback": args.feedback,
        "backend": args.backend,
        "limits": limits.__dict__,
        "flush_every": args.flush_every,
        "max_consecutive_overruns": max_overruns,
        "scheduling": scheduling,
        "config": config.to_dict(),
    }
    log = TickLog(args.log, meta, flush_every=args.flush_every)
    try:
        result = run_loop(
            backend, controller, reference, clock=clock, rate_hz=rate, duration_s=duration, log=log,
            limits=limits, filters=filters, feedback=args.feedback,
            max_consecutive_overruns=max_overruns,
        )
    finally:
        log.close()
    if not args.quiet:
        print(f"run: {args.controller} on {args.backend}, {ref.spec}, {result.ticks} ticks -> {args.log} "
              f"[{scheduling}]")
        print(result.timing.format())
        if result.clamped:
            print(f"  command clamped to 0..{limits.voltage_limit_V:g} V on {result.clamped} ticks")
    if result.fault is not None:
        f = result.fault
        if f.kind == "interrupt":
            print("smabundle run: interrupted: command set to 0 V, rig closed", file=sys.stderr)
        else:
            print(f"smabundle run: fault: {f.one_line()}", file=sys.stderr)
    return result.exit_code


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        help="run a controller on a rig in real time (sim or serial backend), log every tick",
        description="Fixed-rate real-time loop (200 Hz default, at most 1 kHz) driving a rig through a "
        "backend, with the safety interlocks of docs/rig-protocol.md. Exit 0: done; 3: rig fault; "
        "130: Ctrl-C; 143: SIGTERM; 2: usage error.",
    )
    cli.add_config_arguments(p)
    p.add_argument("--backend", default="sim", metavar="sim|serial:PORT",
                   help="the rig: 'sim' (in process) or 'serial:PORT' (docs/rig-protocol.md)")
    p.add_argument("--baud", type=int, default=115200, metavar="N", help="serial baud rate (default 115200)")
    p.add_argument("--controller", default="lqr", choices=("lqr", "h2", "pid"), help="controller (default lqr)")
    p.add_argument("--reference", default="step:1", metavar="SPEC",
                   help="step:MM | staircase | square | csv:FILE (default step:1)")
    p.add_argument("--duration", type=float, metavar="S", help="run length, s (default: the reference's)")
    p.add_argument("--log", required=True, metavar="FILE", help="tick log to write (docs/rig-protocol.md)")
    p.add_argument("--rate-hz", type=float, metavar="HZ", help="loop rate, Hz, at most 1000 (default 200)")
    p.add_argument("--feedback", choices=("filtered", "raw"), default="filtered",
                   help="position fed to the controller (default: the 25 Hz Butterworth-filtered one)")
    p.add_argument("--timeout-ms", type=float, metavar="MS",
                   help="serial: longest wait for a measurement each tick (default 60 %% of a period)")
    p.add_argument("--max-stale-ms", type=float, metavar="MS",
                   help="serial: no fresh measurement for this long is a timeout fault "
                        "(default 15, at least 3 ticks)")
    p.add_argument("--poll", action="store_true",
                   help="serial: busy-poll for each reply instead of sleeping (less wake-up latency, "
                        "one core busy during the round trip)")
    p.add_argument("--max-overruns", type=int, metavar="N",
                   help="overrun ticks in a row that fault the run; 0: skip only "
                        "(default: 50 ms worth, 10 at 200 Hz)")
    p.add_argument("--stuck-s", type=float, default=0.5, metavar="S",
                   help="identical raw readings for this long mean a stuck sensor; 0 disables (default 0.5)")
    p.add_argument("--flush-every", type=int, default=1, metavar="N",
                   help="flush the log every N ticks (kill -9 loses at most N-1 ticks; default 1)")
    p.add_argument("--spin-us", type=float, metavar="US",
                   help="busy-wait this long before each deadline after sleeping "
                        "(default: 10 %% of the period, at most 500)")
    p.add_argument("--rt-priority", type=int, default=20, metavar="P",
                   help="run under SCHED_FIFO at this priority if permitted; 0: normal scheduling (default 20)")
    p.add_argument("--seed", type=int, help="sim backend: sensor noise seed (default sensors.seed)")
    p.add_argument("--no-noise", action="store_true", help="sim backend: noise-free sensors")
    p.add_argument("--quiet", action="store_true", help="no timing report on stdout")
    p.set_defaults(func=run)
