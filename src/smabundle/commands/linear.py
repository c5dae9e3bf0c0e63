"""``smabundle linear [--json]``: the continuous and discrete design model, Eq. (37)-(41)."""

from __future__ import annotations

import json

from .. import cli


def run(args) -> int:
    from ..linear import design_model, discretize

    config = cli.config_from_args(args)
    model = design_model(config, heat_capacity=args.heat_capacity, T_prime_C=args.t_prime)
    ts = config.sim.control_period_s
    d = discretize(model, ts)
    if args.json:
        payload = {
            "A": model.A.tolist(), "B": model.B.tolist(), "C": model.C.tolist(),
            "D": model.D.tolist(), "Ad": d.Ad.tolist(), "Bd": d.Bd.tolist(),
            "Cd": d.Cd.tolist(), "Dd": d.Dd.tolist(), "Ts_s": d.Ts_s, "T_prime_C": model.T_prime_C,
            "heat_capacity": args.heat_capacity,
            "heat_transfer_W_per_m2K": model.heat_transfer_W_per_m2K,
            "resistance_ohm": model.resistance_ohm,
            "specific_heat_J_per_kgK": model.specific_heat_J_per_kgK,
            "input_gain": model.input_gain,
            "time_constant_s": model.time_constant_s,
            "dc_gain_mm_per_V2": model.dc_gain_mm_per_V2,
        }
        print(json.dumps(payload, indent=2))
        return 0
    rows = [
        ("A", model.A[0, 0], "1/s", "-h Aa / (rho c Vv), Eq. (37)"),
        ("B", model.B[0, 0], "K/(s V^2)", "Ka^2 / (rho c Vv R), u = command^2, Eq. (37)"),
        ("C", model.C[0, 0], "mm/K", "L0 H / (Af - As), Eq. (39)"),
        ("D", model.D[0, 0], "mm/V^2", ""),
        ("Ad", d.Ad[0, 0], "", f"ZOH at Ts = {ts:g} s, Eq. (14)"),
        ("Bd", d.Bd[0, 0], "K/V^2", ""),
        ("Cd", d.Cd[0, 0], "mm/K", ""),
        ("Dd", d.Dd[0, 0], "mm/V^2", ""),
        ("Ts_s", d.Ts_s, "s", ""),
        ("T_prime_C", model.T_prime_C, "K", "offset T', Eq. (42)"),
        ("time constant", model.time_constant_s, "s", "-1/A"),
        ("DC gain", model.dc_gain_mm_per_V2, "mm/V^2", "-C B / A"),
    ]
    print(f"linear design model (c = {model.specific_heat_J_per_kgK:g} J/(kg K), "
          f"h = {model.heat_transfer_W_per_m2K:g} W/(m^2 K), R = {model.resistance_ohm:.4g} ohm, "
          f"Ka = {model.amplifier_gain:g})")
    for name, value, unit, note in rows:
        print(f"  {name:<14} {value:>14.6g}  {unit:<10} {note}".rstrip())
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "linear", help="the linear design model (Eq. 37-41) and its ZOH discretization",
        description="x = T - T_inf (K), u = amplifier command^2 (V^2), y in mm; discretized by "
        "zero-order hold at the control period.",
    )
    cli.add_config_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--heat-capacity", choices=("transforming", "single"), default="transforming",
                   help="c in Eq. (37): 2695 (default) or 235 J/(kg K)")
    p.add_argument("--t-prime", type=float, default=25.0, metavar="K",
                   help="the offset T' of Eq. (42) (default 25)")
    p.set_defaults(func=run)
