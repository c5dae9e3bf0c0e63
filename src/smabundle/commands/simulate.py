"""``smabundle simulate --controller lqr|h2|pid --reference SPEC [--duration S] [--out DIR] [--json]``."""

from __future__ import annotations

import json
from pathlib import Path

from .. import cli


def run(args) -> int:
    from ..experiments.paper import plateau_summary, result_metrics, scalar_metrics
    from ..sim.closed_loop import simulate

    config = cli.config_from_args(args)
    result = simulate(config, args.controller, args.reference, args.duration, seed=args.seed,
                      noise=not args.no_noise, plant=args.plant)
    metrics = result_metrics(result, config.load.gravity_m_per_s2)
    files = {}
    if args.out is not None:
        csv_path, json_path = result.save(Path(args.out))
        (Path(args.out) / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
        files = {"traces": str(csv_path), "meta": str(json_path), "metrics": str(Path(args.out) / "metrics.json")}
    if args.json:
        payload = {"controller": args.controller, "reference": result.meta["reference"],
                   "duration_s": result.meta["duration_s"], "seed": result.meta["seed"],
                   "plant": args.plant, "metrics": metrics}
        if files:
            payload["files"] = files
        print(json.dumps(payload, indent=2))
        return 0
    print(f"{args.controller} on {result.meta['reference']} for {result.meta['duration_s']:g} s "
          f"({args.plant} plant, seed {result.meta['seed']}, noise {'on' if not args.no_noise else 'off'})")
    for key, value in scalar_metrics(metrics).items():
        text = "n/a" if value is None else (f"{value:.6g}" if isinstance(value, float) else str(value))
        print(f"  {key:<26} {text}")
    if result.meta["reference_kind"] != "step":
        print(f"  plateaus: {plateau_summary(metrics)}")
    for kind, path in files.items():
        print(f"  wrote {kind}: {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="one closed-loop experiment on the simulated rig",
        description="Run one controller on one reference on the simulated rig (plant, amplifier, "
                    "sensors with noise, 25 Hz filters) and print its metrics.",
    )
    p.add_argument("--controller", choices=("lqr", "h2", "pid"), default="lqr")
    p.add_argument("--reference", default="step:1", metavar="SPEC",
                   help="step:A (mm) | staircase[:PLATEAU_S] | square[:HZ] | csv:FILE (time_s,position_mm)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds (default: 10 for a step, 80 for the staircase and the square wave)")
    p.add_argument("--seed", type=int, default=None, help="noise seed (default sensors.seed)")
    p.add_argument("--no-noise", action="store_true", help="ideal sensors (no noise, no linearity error)")
    p.add_argument("--plant", choices=("nonlinear", "linear"), default="nonlinear",
                   help="the bundle physics, or the controller's own linear design model")
    p.add_argument("--out", metavar="DIR", help="write traces.csv, traces.json and metrics.json here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    cli.add_config_arguments(p)
    p.set_defaults(func=run)
