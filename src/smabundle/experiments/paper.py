"""The paper's three experiments (Section 6) on the simulated rig, and their metrics.

``step``: 1 mm for 10 s (Fig. 3-4); ``staircase``: 0 -> 2 -> 4 -> 2 -> 0 mm, 16 s
plateaus (Fig. 5); ``square``: 0.08 Hz between 1 and 3 mm, relaxation 1.5x the
contraction span, 80 s (Fig. 6). All with the 4.99 kg payload of the
configuration and the sensor noise on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params import Config
from . import metrics as m

#: experiment name -> (reference specification, duration in s)
EXPERIMENTS = {
    "step": ("step:1", 10.0),
    "staircase": ("staircase", 80.0),
    "square": ("square", 80.0),
}


def check_experiment(name: str) -> str:
    if name not in EXPERIMENTS:
        raise ParameterError(f"experiment {name!r} is not known; expected one of {', '.join(EXPERIMENTS)}")
    return name


def _finite(x: float) -> float | None:
    """JSON-friendly: NaN and inf become None."""
    return float(x) if isinstance(x, (int, float)) and math.isfinite(x) else None


def result_metrics(result, gravity_m_per_s2: float = 9.81) -> dict:
    """All metrics of a :class:`~smabundle.sim.result.SimResult` (keys with units).

    Common to every run: ``rms_error_mm``, ``peak_voltage_V``, ``force_min_kg``,
    ``force_max_kg`` (filtered load cell / g), ``estimation_error_std_mm``,
    ``energy_J``, ``plateaus`` (settled error of every plateau), ``all_plateaus_within``
    and ``descent_voltage_min_V``. A run whose reference is a single step adds
    ``rise_time_s``, ``steady_state_error_pct``, ``overshoot_pct``,
    ``settling_time_s`` and ``hold_voltage_V`` for that step (from 0 mm).
    """
    t = result.time_s
    y = result["position_measured_m"] * 1e3
    ref = result["reference_m"] * 1e3
    v = result["voltage_V"]
    plateaus = [tuple(p) for p in result.meta["plateaus"]]
    fmin, fmax = m.force_range_kg(result["force_measured_N"], gravity_m_per_s2)
    out: dict = {}
    if len(plateaus) == 1 and plateaus[0][2] != 0.0:
        start_s, end_s, level = plateaus[0]
        out["rise_time_s"] = _finite(m.rise_time_s(t, y, 0.0, level, start_s, end_s))
        out["steady_state_error_pct"] = _finite(m.steady_state_error_pct(t, y, 0.0, level, end_s))
        out["overshoot_pct"] = _finite(m.overshoot_pct(t, y, 0.0, level, start_s, end_s))
        out["settling_time_s"] = _finite(m.settling_time_s(t, y, 0.0, level, start_s, end_s))
        out["hold_voltage_V"] = _finite(m.hold_voltage_V(t, v, end_s))
    out["rms_error_mm"] = _finite(m.rms_error_mm(ref, y))
    out["peak_voltage_V"] = _finite(m.peak_voltage_V(v))
    out["force_min_kg"] = _finite(fmin)
    out["force_max_kg"] = _finite(fmax)
    out["estimation_error_std_mm"] = _finite(m.estimation_error_std_mm(result["estimation_error_mm"]))
    out["energy_J"] = _finite(result.energy_J)
    pl = m.plateau_errors(t, y, plateaus)
    out["plateaus"] = [{k: (_finite(x) if isinstance(x, float) else x) for k, x in p.items()} for p in pl]
    out["all_plateaus_within"] = bool(all(p["within"] for p in pl))
    descents = m.descent_voltage_V(t, v, plateaus)
    out["descent_voltage_min_V"] = _finite(max(descents)) if descents else None
    return out


@dataclass
class ExperimentRun:
    """One experiment: its name, the controller, the SimResult and its metrics."""

    experiment: str
    controller: str
    result: object
    metrics: dict


def run_experiment(config: Config, controller: str, experiment: str, seed: int | None = None,
                   duration_scale: float = 1.0, noise: bool = True) -> ExperimentRun:
    """Run one of :data:`EXPERIMENTS` with a named controller on the simulated rig.

    ``duration_scale`` shortens every run (a smoke test); the staircase plateaus
    and the square wave are scaled with it, the 1 mm step keeps its shape.
    """
    from ..sim.closed_loop import simulate
    from ..sim.references import parse_reference, square, staircase

    check_experiment(experiment)
    spec, duration = EXPERIMENTS[experiment]
    if not (duration_scale > 0):
        raise ParameterError(f"duration_scale={duration_scale!r} must be positive")
    if experiment == "staircase":
        reference = staircase(16.0 * duration_scale)
    elif experiment == "square":
        reference = square(0.08 / duration_scale, 80.0 * duration_scale)
    else:
        reference = parse_reference(spec)
    result = simulate(config, controller, reference, duration * duration_scale, seed=seed, noise=noise)
    return ExperimentRun(experiment, controller, result, result_metrics(result, config.load.gravity_m_per_s2))


def scalar_metrics(metrics: dict) -> dict:
    """The metrics without the per-plateau list (for tables)."""
    return {k: v for k, v in metrics.items() if k != "plateaus"}


def plateau_summary(metrics: dict) -> str:
    """``level: error%`` of every plateau, one string (for tables)."""
    parts = []
    for p in metrics.get("plateaus", []):
        if p["level_mm"] == 0:
            parts.append(f"{p['level_mm']:g} mm: {p['error_mm']:+.3f} mm")
        else:
            parts.append(f"{p['level_mm']:g} mm: {p['error_pct']:+.1f} %")
    return "; ".join(parts)


def array_summary(x) -> dict:
    x = np.asarray(x, float)
    return {"min": float(x.min()), "max": float(x.max()), "mean": float(x.mean())}
