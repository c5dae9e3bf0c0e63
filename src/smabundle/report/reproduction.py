"""``smabundle reproduce``: all experiments, metrics.json, Fig. 3-6 and report.md.

:func:`reproduce` runs the paper's three experiments (step, staircase, square)
for the LQR, H2 and PID controllers on a configuration (the ``paper`` one by
default), with the sensor noise on, and writes into ``out``:

* ``metrics.json``: ``{controller: {experiment: {metric: value}}}``;
* ``fig3_step.png``, ``fig4_voltage_force_estimation.png``, ``fig5_staircase.png``,
  ``fig6_square.png``: to lay beside the paper's figures;
* ``report.md``: every published figure next to ours with pass/fail, and the
  metrics tables.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Callable

from ..errors import ConfigError
from ..experiments.paper import EXPERIMENTS, plateau_summary, run_experiment
from ..experiments.targets import evaluate

CONTROLLER_ORDER = ("lqr", "h2", "pid")


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def reproduce(config, out: str | Path = "reproduction", *, controllers=CONTROLLER_ORDER,
              experiments=tuple(EXPERIMENTS), seed: int | None = None, duration_scale: float = 1.0,
              figures: bool = True, progress: Callable[[str], None] | None = _stderr) -> dict:
    """Run everything and write the reproduction; returns ``{"metrics", "rows", "files", "elapsed_s"}``."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output directory {str(out)!r} cannot be created: {exc.strerror}") from None
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    metrics: dict = {}
    results: dict = {e: {} for e in experiments}
    total = len(controllers) * len(experiments)
    i = 0
    for c in controllers:
        metrics[c] = {}
        for e in experiments:
            i += 1
            t1 = time.perf_counter()
            run = run_experiment(config, c, e, seed=seed, duration_scale=duration_scale)
            metrics[c][e] = run.metrics
            results[e][c] = run.result
            say(f"[{i}/{total}] {c:>3} {e:<9} {run.result.meta['duration_s']:6.1f} s simulated "
                f"in {time.perf_counter() - t1:5.2f} s")
    files = {"metrics": str(out / "metrics.json")}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if figures:
        say("figures ...")
        from . import figures as fg

        g = config.load.gravity_m_per_s2
        if "step" in results:
            files["fig3"] = str(fg.fig3_step(results["step"], out / "fig3_step.png"))
            servo = {c: r for c, r in results["step"].items() if c != "pid"} or results["step"]
            files["fig4"] = str(fg.fig4_voltage_force_estimation(servo, g, out / "fig4_voltage_force_estimation.png"))
        if "staircase" in results:
            files["fig5"] = str(fg.fig5_staircase(results["staircase"], out / "fig5_staircase.png"))
        if "square" in results:
            files["fig6"] = str(fg.fig6_square(results["square"], out / "fig6_square.png"))
    rows = evaluate(metrics)
    elapsed = time.perf_counter() - t0
    (out / "report.md").write_text(render_report(metrics, rows, files, config, elapsed, duration_scale, seed))
    files["report"] = str(out / "report.md")
    passed = sum(r["pass"] for r in rows)
    say(f"{passed}/{len(rows)} published figures reproduced; wrote {out} in {elapsed:.1f} s")
    return {"metrics": metrics, "rows": rows, "files": files, "elapsed_s": elapsed}


def config_overrides(config) -> list[str]:
    """``section.field=value`` for every field that differs from the built-in ``PAPER``."""
    from ..params import PAPER

    base, ours = PAPER.to_dict(), config.to_dict()
    return [f"`{sec}.{k}={v!r}`" for sec, fields in ours.items() for k, v in fields.items()
            if base[sec][k] != v]


def _cell(x, spec=".3g") -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return f"{x:{spec}}"
    return str(x)


_COLUMNS = (
    ("rise_time_s", "rise (s)", ".3f"),
    ("steady_state_error_pct", "sse (%)", "+.2f"),
    ("overshoot_pct", "overshoot (%)", ".1f"),
    ("settling_time_s", "settle 2 % (s)", ".2f"),
    ("hold_voltage_V", "hold (V)", ".2f"),
    ("peak_voltage_V", "peak (V)", ".1f"),
    ("force_min_kg", "F min (kg)", ".3f"),
    ("force_max_kg", "F max (kg)", ".3f"),
    ("estimation_error_std_mm", "est. std (mm)", ".2e"),
    ("rms_error_mm", "rms (mm)", ".3f"),
    ("energy_J", "energy (J)", ".0f"),
    ("descent_voltage_min_V", "V down (V)", ".3g"),
)


def render_report(metrics: dict, rows: list[dict], files: dict, config, elapsed_s: float,
                  duration_scale: float = 1.0, seed: int | None = None) -> str:
    """The Markdown of report.md."""
    passed = sum(r["pass"] for r in rows)
    overrides = config_overrides(config)
    lines = [
        "# Reproduction of Lee & Mavroidis (2002), Section 6, on the simulated rig",
        "",
        f"Generated by `smabundle reproduce` in {elapsed_s:.1f} s. Configuration: the paper's "
        f"(Table 1, Section 4), overrides: {', '.join(overrides) if overrides else 'none'}; "
        f"{config.spread.groups} wire group(s), "
        f"{config.load.mass_kg:g} kg payload, sensor noise on (seed {config.sensors.seed if seed is None else seed}), "
        f"{config.sim.control_rate_Hz:g} Hz control, {config.sim.substeps} physics substeps per period.",
        "",
    ]
    if duration_scale != 1.0:
        lines += [f"**Shortened run** (duration scale {duration_scale:g}): not comparable with the paper.", ""]
    lines += [
        f"## Published figures: {passed}/{len(rows)} reproduced",
        "",
        "| figure | quantity | controller | published | tolerance | ours | pass |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['figure']} | {r['quantity']} | {r['controller']} | {r['published']} | "
                     f"{r['tolerance']} | {r['ours']} | {'PASS' if r['pass'] else 'FAIL'} |")
    lines += ["", "## Metrics", ""]
    head = "| controller | experiment | " + " | ".join(h for _, h, _ in _COLUMNS) + " |"
    lines += [head, "|" + "---|" * (len(_COLUMNS) + 2)]
    for c, per in metrics.items():
        for e, mt in per.items():
            cells = " | ".join(_cell(mt.get(k), spec) for k, _, spec in _COLUMNS)
            lines.append(f"| {c} | {e} | {cells} |")
    lines += ["", "Settled plateau errors (mean of the last 2 s of each plateau):", ""]
    for c, per in metrics.items():
        for e, mt in per.items():
            if e != "step":
                lines.append(f"- {c} {e}: {plateau_summary(mt)}")
    lines += ["", "## Figures", ""]
    for key, caption in (("fig3", "Fig. 3: unit step"), ("fig4", "Fig. 4: voltage, force, estimation error"),
                         ("fig5", "Fig. 5: step series"), ("fig6", "Fig. 6: square wave")):
        if key in files:
            lines.append(f"![{caption}]({Path(files[key]).name})")
            lines.append("")
    lines += [
        "Definitions: rise time 0.1 -> 0.9 of the step on the filtered transducer reading; steady-state "
        "error the mean of the last 2 s relative to the step; force the filtered load cell divided by g; "
        "estimation error the measured minus the estimated output (Eq. 16 posterior), first tick left out; "
        "`V down` the lowest voltage within 1 s after each downward step (the worst edge).",
        "",
    ]
    return "\n".join(lines)
