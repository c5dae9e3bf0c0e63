"""``smabundle design --method lqr|h2 [--calibration paper|table1] [--json]``.

K, L, the controller and estimator poles, the servo feed-forward per mm of
reference (Eq. 18) and the closed-loop H2 norm of a design calibration
(``smabundle.design.calibration``), next to the gains the paper prints.
"""

from __future__ import annotations

import json

from .. import cli


def _fmt_poles(poles) -> str:
    out = []
    for z in poles:
        z = complex(z)
        out.append(f"{z.real:.6g}" if abs(z.imag) < 1e-15 else f"{z.real:.6g}{z.imag:+.6g}j")
    return ", ".join(out)


def run(args) -> int:
    from ..design.calibration import PUBLISHED_GAINS, controller_design

    config = cli.config_from_args(args)
    d = controller_design(args.method, args.calibration, config, h2_estimator=args.h2_estimator)
    if args.json:
        payload = d.to_dict()
        payload["published"] = PUBLISHED_GAINS[args.method]
        payload["output_offset_mm"] = d.output_offset_mm
        print(json.dumps(payload, indent=2))
        return 0
    pub = PUBLISHED_GAINS[args.method]
    m = d.model
    print(f"{args.method.upper()} design, calibration {d.calibration!r} "
          f"(h = {m.heat_transfer_W_per_m2K:.6g} W/(m^2 K), R = {m.resistance_ohm:.6g} ohm, "
          f"C = {m.output_gain_mm_per_K:.6g} mm/K, c = {m.specific_heat_J_per_kgK:g} J/(kg K), "
          f"Ts = {d.Ts_s:g} s)")
    w = d.weights
    wtxt = (f"Q = {w['output_weight']:g} on y, R = {w['input_weight']:g} on u, "
            f"process noise {w['process_noise']:g}, measurement noise {w['measurement_noise']:g}")
    if "h2_state_weight" in w:
        wtxt += f", {w['h2_state_weight']:.10g} on x'"
    print(f"  weights: {wtxt}")
    rows = [
        ("K", f"{d.K[0, 0]:.7g}" if d.K.size == 1 else str(d.K.tolist()), f"{pub['K']:.7g}",
         "Eq. (20)" if args.method == "lqr" else "Eq. (26)"),
        ("L (Eq. 16)", f"{d.L[0, 0]:.7g}" if d.L.size == 1 else str(d.L.tolist()),
         f"{pub['L']:.7g}" if args.method == "lqr" else "",
         "filter form, Eq. (22)" if args.method == "lqr" else "improved estimator, Eq. (28)"),
        ("L predictor", f"{d.L_predictor[0, 0]:.7g}" if d.L_predictor.size == 1 else str(d.L_predictor.tolist()),
         f"{pub['L']:.7g}" if args.method == "h2" else "", "Ad L: the form the paper prints for H2"),
        ("controller poles", _fmt_poles(d.controller_poles), "", "eig(Ad - Bd K)"),
        ("estimator poles", _fmt_poles(d.estimator_poles), "", "eig((I - L Cd) Ad)"),
        ("x_ss per mm", f"{d.x_ss_per_mm[0, 0]:.7g}" if d.x_ss_per_mm.size == 1 else str(d.x_ss_per_mm.tolist()),
         "", "K/mm, Eq. (18)"),
        ("u_ss per mm", f"{d.u_ss_per_mm[0, 0]:.7g}" if d.u_ss_per_mm.size == 1 else str(d.u_ss_per_mm.tolist()),
         "", "V^2/mm (u = command^2), Eq. (18)"),
        ("H2 norm", f"{d.h2_norm:.7g}", "", "closed loop, w -> z, Eq. (25)"),
        ("output offset", f"{d.output_offset_mm:.7g}", "", "mm, Cd T', Eq. (40)"),
    ]
    print(f"  {'':<17} {'computed':>14} {'published':>11}")
    for name, value, published, note in rows:
        print(f"  {name:<17} {value:>14} {published:>11}  {note}".rstrip())
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "design", help="controller gains: LQR/Kalman or H2 (Eq. 14-29), next to the paper's",
        description="Discrete LQR + Kalman or H2 design of the bundle's linear model at the control "
        "period; 'paper' is the calibration that reproduces the published gains, 'table1' takes "
        "Table 1 literally (docs/reproduction.md).",
    )
    cli.add_config_arguments(p)
    p.add_argument("--method", choices=("lqr", "h2"), required=True, help="design method")
    p.add_argument("--calibration", choices=("paper", "table1"), default="paper",
                   help="design model parameters (default: paper)")
    p.add_argument("--h2-estimator", choices=("improved", "predictor"), default="improved",
                   help="H2 gain put in Eq. (16): the improved estimator (default) or the printed predictor gain")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)
