"""``smabundle openloop --voltage V --duration S [--json] [--out DIR]``."""

from __future__ import annotations

import json
from pathlib import Path

from .. import cli
from ..errors import ParameterError

_ROWS = (
    ("temperature_C", "temperature", "C"),
    ("austenite_fraction", "austenite fraction", ""),
    ("displacement_mm", "displacement", "mm"),
    ("force_kg", "reaction force", "kg"),
    ("current_A", "current", "A"),
    ("power_W", "power", "W"),
)


def run(args) -> int:
    from ..sim.integrate import simulate_openloop

    config = cli.config_from_args(args)
    result = simulate_openloop(config, args.voltage, args.duration)
    final = result.final()
    written = {}
    if args.out is not None:
        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(f"--out {str(out)!r} cannot be created: {exc.strerror}") from None
        from ..report.openloop import plot_openloop

        csv_path = result.to_csv(out / "openloop.csv")
        png_path = plot_openloop(
            result, out / "openloop.png",
            title=f"open loop: {args.voltage:g} V for {args.duration:g} s",
        )
        written = {"csv": str(csv_path), "png": str(png_path)}
    if args.json:
        payload = {"voltage_V": float(args.voltage), "duration_s": float(args.duration), **final}
        if written:
            payload["files"] = written
        print(json.dumps(payload, indent=2))
    else:
        print(f"open loop: {args.voltage:g} V for {args.duration:g} s from rest at "
              f"{config.thermal.ambient_C:g} C")
        for key, label, unit in _ROWS:
            print(f"  {label:<20} {final[key]:>12.6g}  {unit}".rstrip())
        for kind, path in written.items():
            print(f"  wrote {kind}: {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "openloop", help="constant bundle voltage from rest at ambient (nonlinear plant)",
        description="Hold a constant bundle voltage from rest at ambient and print the final "
        "state; --out writes a CSV time series and a PNG plot.",
    )
    cli.add_config_arguments(p)
    p.add_argument("--voltage", type=float, required=True, metavar="V",
                   help="bundle voltage (V), within the rig's 0..30 V command range")
    p.add_argument("--duration", type=float, required=True, metavar="S",
                   help="duration (s), a whole number of control periods")
    p.add_argument("--json", action="store_true", help="print the final values as JSON")
    p.add_argument("--out", metavar="DIR", help="write openloop.csv and openloop.png here")
    p.set_defaults(func=run)
