"""The published figures of Section 6 and the checks that hold a reproduction against them.

Each :class:`Target` names what the paper reports, the tolerance the issue sets
(issue 4, "What the reproduction must show"), and a function of the metrics
``{controller: {experiment: {metric: value}}}`` that returns our value as text
and whether it passes. Nothing here is tuned to pass: a missing value fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Target:
    figure: str  # where the paper shows it
    quantity: str
    controller: str
    published: str
    tolerance: str
    check: Callable[[dict], tuple[str, bool]]


def _get(metrics: dict, controller: str, experiment: str, key: str):
    return metrics.get(controller, {}).get(experiment, {}).get(key)


def _fmt(x, spec: str = ".3g", unit: str = "") -> str:
    return "n/a" if x is None else f"{x:{spec}}{unit}"


def _rise(controller):
    def check(m):
        x = _get(m, controller, "step", "rise_time_s")
        return _fmt(x, ".3f", " s"), x is not None and 0.53 * 0.8 <= x <= 0.53 * 1.2
    return check


def _sse(controller, limit_pct):
    def check(m):
        x = _get(m, controller, "step", "steady_state_error_pct")
        return _fmt(x, "+.2f", " %"), x is not None and abs(x) <= limit_pct
    return check


def _peak(controller):
    def check(m):
        x = _get(m, controller, "step", "peak_voltage_V")
        return _fmt(x, ".2f", " V"), x is not None and x >= 30.0 - 1e-6
    return check


def _hold(controller):
    def check(m):
        x = _get(m, controller, "step", "hold_voltage_V")
        return _fmt(x, ".2f", " V"), x is not None and 12.0 <= x <= 18.0
    return check


def _force(controller):
    def check(m):
        lo = _get(m, controller, "step", "force_min_kg")
        hi = _get(m, controller, "step", "force_max_kg")
        ok = lo is not None and hi is not None and lo >= 4.9 and hi <= 5.5
        return f"{_fmt(lo, '.3f')}-{_fmt(hi, '.3f')} kg", ok
    return check


def _est(controller):
    def check(m):
        x = _get(m, controller, "step", "estimation_error_std_mm")
        return _fmt(x, ".2e", " mm"), x is not None and x < 1e-4
    return check


def _plateaus(controller, experiment):
    def check(m):
        pl = _get(m, controller, experiment, "plateaus") or []
        if not pl:
            return "n/a", False
        worst = max(pl, key=lambda p: abs(p["error_pct"]) if p["level_mm"] else -1.0)
        text = f"worst {worst['level_mm']:g} mm plateau {worst['error_pct']:+.1f} %"
        zeros = [p for p in pl if p["level_mm"] == 0]
        if zeros:
            text += f"; 0 mm {max(abs(p['error_mm']) for p in zeros):.3f} mm"
        bad = sum(not p["within"] for p in pl)
        text += f"; {len(pl) - bad}/{len(pl)} within"
        return text, bad == 0
    return check


def _descent(controller):
    def check(m):
        x = _get(m, controller, "staircase", "descent_voltage_min_V")
        return _fmt(x, ".3g", " V"), x is not None and x == 0.0
    return check


def _pid_worse(experiment):
    def check(m):
        p = _get(m, "pid", experiment, "rms_error_mm")
        best = [x for x in (_get(m, "lqr", experiment, "rms_error_mm"), _get(m, "h2", experiment, "rms_error_mm"))
                if x is not None]
        if p is None or not best:
            return "n/a", False
        return f"PID {p:.3f} mm vs LQR/H2 {min(best):.3f} mm", p > max(best)
    return check


def targets() -> list[Target]:
    """Every published figure of the issue's table, per controller."""
    out: list[Target] = []
    for c, name, sse in (("lqr", "LQR", 10.0), ("h2", "H2", 4.0)):
        out += [
            Target("Fig. 3", "1 mm step: rise time 0.1 -> 0.9 mm", c, "0.53 s", "+-20 %", _rise(c)),
            Target("Fig. 3", "1 mm step: steady-state error", c, f"within {sse:g} %", f"+-{sse:g} %",
                   _sse(c, sse)),
            Target("Fig. 4", "voltage at motion start", c, "30 V (saturated)", "peak = 30 V", _peak(c)),
            Target("Fig. 4", "voltage to hold 1 mm", c, "about 15 V", "12-18 V", _hold(c)),
            Target("Fig. 4", "reaction force during the step", c, "5.0-5.4 kg", "within 4.9-5.5 kg", _force(c)),
            Target("Fig. 4", "estimation error std", c, "2.9e-5 mm" if c == "lqr" else "4.8e-5 mm", "< 1e-4 mm",
                   _est(c)),
            Target("Fig. 5", "staircase plateaus", c, "tracks 0-2-4-2-0 mm", "each within 10 % (0 mm: 0.1 mm)",
                   _plateaus(c, "staircase")),
            Target("Fig. 5", "voltage on the way down", c, "exactly 0 V", "= 0 V after each downward step",
                   _descent(c)),
            Target("Fig. 6", "square wave plateaus, 80 s", c, "tracks 1-3 mm", "each within 10 %",
                   _plateaus(c, "square")),
        ]
    out += [
        Target("Sec. 6", "PID worse than LQR/H2 outside its tuning (staircase)", "pid", "qualitative",
               "rms error above both", _pid_worse("staircase")),
        Target("Sec. 6", "PID worse than LQR/H2 outside its tuning (square)", "pid", "qualitative",
               "rms error above both", _pid_worse("square")),
    ]
    return out


def evaluate(metrics: dict) -> list[dict]:
    """Rows ``{figure, quantity, controller, published, tolerance, ours, pass}``."""
    rows = []
    for t in targets():
        ours, ok = t.check(metrics)
        rows.append({"figure": t.figure, "quantity": t.quantity, "controller": t.controller,
                     "published": t.published, "tolerance": t.tolerance, "ours": ours, "pass": bool(ok)})
    return rows
