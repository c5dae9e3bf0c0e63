"""``smabundle report LOG [--out DIR] [--json]``: a run log's metrics and figures.

The same metrics (:func:`smabundle.experiments.paper.result_metrics`) and figures
(:mod:`smabundle.report.figures`) as a simulation, computed from the measured traces of a
real-time run; plus the run's timing report and its fault record, if any.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import ConfigError


def run(args) -> int:
    from ..experiments.paper import plateau_summary, result_metrics, scalar_metrics
    from ..rt.log import read_log, to_result

    run_log = read_log(args.log)
    result = to_result(run_log)
    gravity = float(run_log.meta.get("config", {}).get("load", {}).get("gravity_m_per_s2", 9.81))
    metrics = result_metrics(result, gravity)
    timing = (run_log.end or {}).get("timing")
    files = {}
    if args.out is not None:
        from ..report import figures

        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"--out {str(out)!r} cannot be created: {exc.strerror}") from None
        name = result.meta["controller"]
        kind = result.meta["reference_kind"]
        if kind == "staircase":
            files["figure"] = str(figures.fig5_staircase({name: result}, out / "staircase.png"))
        elif kind == "square":
            files["figure"] = str(figures.fig6_square({name: result}, out / "square.png"))
        else:
            files["figure"] = str(figures.fig3_step({name: result}, out / "step.png"))
            files["figure_voltage_force"] = str(
                figures.fig4_voltage_force_estimation({name: result}, gravity, out / "step_voltage_force.png")
            )
        summary = {"log": str(args.log), "metrics": metrics, "timing": timing, "fault": run_log.fault,
                   "truncated": run_log.truncated}
        (out / "metrics.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
        files["metrics"] = str(out / "metrics.json")
    if args.json:
        print(json.dumps({"log": str(args.log), "ticks": run_log.ticks, "metrics": metrics, "timing": timing,
                          "fault": run_log.fault, "files": files}, indent=2, default=str))
        return 0
    m = result.meta
    print(f"{m['controller']} on {m['reference']}: {run_log.ticks} ticks, {m['duration_s']:g} s "
          f"(backend {run_log.meta.get('backend', '?')}, {run_log.meta.get('rate_hz', '?')} Hz)")
    for key, value in scalar_metrics(metrics).items():
        text = "n/a" if value is None else (f"{value:.6g}" if isinstance(value, float) else str(value))
        print(f"  {key:<26} {text}")
    if m["reference_kind"] != "step":
        print(f"  plateaus: {plateau_summary(metrics)}")
    if timing:
        us = 1e6
        print(f"  timing: {timing['overruns']} overruns; period error p50 {timing['period_error_p50_s'] * us:.1f} us, "
              f"p99 {timing['period_error_p99_s'] * us:.1f} us, p99.9 {timing['period_error_p999_s'] * us:.1f} us, "
              f"max {timing['period_error_max_s'] * us:.1f} us; compute p99 {timing['compute_p99_s'] * us:.1f} us")
    else:
        print("  timing: no end record (the run did not finish: crash or kill)")
    if run_log.fault:
        f = run_log.fault
        print(f"  fault: {f['kind']} at tick {f['tick']} (t = {f['t_s']:.3f} s): {f['message']}")
    for kind, path in files.items():
        print(f"  wrote {kind}: {path}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="metrics and figures of a run log (smabundle run --log)",
        description="Turn a real-time run log into the same metrics and figures as a simulation, "
        "with its timing report and fault record.",
    )
    p.add_argument("log", metavar="LOG", help="a log written by smabundle run")
    p.add_argument("--out", metavar="DIR", help="write the figures and metrics.json here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=run)
