"""Metrics of a closed-loop run: pure functions of arrays (times in s, positions in mm).

Every function takes plain arrays so it can be checked on hand-computed traces
and applied to a rig's log as well as to a :class:`~smabundle.sim.result.SimResult`.
"""

from __future__ import annotations

import math

import numpy as np

#: the window at the end of a step/plateau over which "steady state" is averaged, s
STEADY_WINDOW_S = 2.0
#: the settling band, fraction of the step
SETTLING_BAND = 0.02


def _window(t: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    return (t >= start_s - 1e-12) & (t < end_s - 1e-12)


def _crossing_time(t: np.ndarray, y: np.ndarray, level: float, rising: bool) -> float:
    """First time ``y`` reaches ``level`` (linear interpolation between samples); NaN if never."""
    hit = y >= level if rising else y <= level
    idx = np.flatnonzero(hit)
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    frac = 0.0 if y1 == y0 else (level - y0) / (y1 - y0)
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def rise_time_s(t, y_mm, start_mm: float, final_mm: float, start_s: float = 0.0, end_s: float = math.inf,
                low: float = 0.1, high: float = 0.9) -> float:
    """Time from the first crossing of 10 % to the first crossing of 90 % of the step.

    Parameters
    ----------
    t, y_mm : array
        Times (s) and positions (mm).
    start_mm, final_mm : float
        Level before the step and the reference after it.
    start_s, end_s : float
        The step's window.

    Returns
    -------
    float
        Seconds; NaN if 90 % is never reached in the window.
    """
    t, y = np.asarray(t, float), np.asarray(y_mm, float)
    w = _window(t, start_s, end_s)
    t, y = t[w], y[w]
    d = final_mm - start_mm
    rising = d > 0
    t_lo = _crossing_time(t, y, start_mm + low * d, rising)
    t_hi = _crossing_time(t, y, start_mm + high * d, rising)
    return t_hi - t_lo


def steady_state_error_pct(t, y_mm, start_mm: float, final_mm: float, end_s: float,
                           window_s: float = STEADY_WINDOW_S) -> float:
    """Mean of ``y - final`` over the last ``window_s`` before ``end_s``, in % of the step."""
    t, y = np.asarray(t, float), np.asarray(y_mm, float)
    w = _window(t, end_s - window_s, end_s)
    return float(100.0 * (np.mean(y[w]) - final_mm) / (final_mm - start_mm))


def overshoot_pct(t, y_mm, start_mm: float, final_mm: float, start_s: float = 0.0,
                  end_s: float = math.inf) -> float:
    """Largest excursion beyond the reference in the window, % of the step (0 if none)."""
    t, y = np.asarray(t, float), np.asarray(y_mm, float)
    w = _window(t, start_s, end_s)
    d = final_mm - start_mm
    beyond = (y[w] - final_mm) * math.copysign(1.0, d)
    return float(max(0.0, 100.0 * np.max(beyond) / abs(d)))


def settling_time_s(t, y_mm, start_mm: float, final_mm: float, start_s: float = 0.0,
                    end_s: float = math.inf, band: float = SETTLING_BAND) -> float:
    """Time after ``start_s`` from which ``|y - final| <= band |step|`` until ``end_s``; NaN if never."""
    t, y = np.asarray(t, float), np.asarray(y_mm, float)
    w = _window(t, start_s, end_s)
    t, y = t[w], y[w]
    outside = np.abs(y - final_mm) > band * abs(final_mm - start_mm)
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    if last == len(t) - 1:
        return math.nan
    return float(t[last + 1] - start_s)


def rms_error_mm(reference_mm, y_mm) -> float:
    """Root-mean-square tracking error, mm."""
    e = np.asarray(y_mm, float) - np.asarray(reference_mm, float)
    return float(np.sqrt(np.mean(e * e)))


def peak_voltage_V(voltage_V) -> float:
    return float(np.max(voltage_V))


def hold_voltage_V(t, voltage_V, end_s: float, window_s: float = STEADY_WINDOW_S) -> float:
    """Mean bundle voltage over the last ``window_s`` before ``end_s``, V."""
    t = np.asarray(t, float)
    return float(np.mean(np.asarray(voltage_V, float)[_window(t, end_s - window_s, end_s)]))


def force_range_kg(force_N, gravity_m_per_s2: float = 9.81) -> tuple[float, float]:
    """``(min, max)`` of the reaction force expressed as kg (force / g), as the paper plots it."""
    f = np.asarray(force_N, float) / gravity_m_per_s2
    return float(np.min(f)), float(np.max(f))


def estimation_error_std_mm(estimation_error_mm, skip: int = 1) -> float:
    """Standard deviation of measured minus estimated output (mm), the paper's Fig. 4.

    The first ``skip`` ticks are left out: there the estimator starts at ambient
    (``xhat = 0``) and its first correction absorbs the offset ``C T'``.
    """
    e = np.asarray(estimation_error_mm, float)[skip:]
    e = e[np.isfinite(e)]
    return float(np.std(e)) if e.size else math.nan


def energy_J(power_W, period_s: float) -> float:
    """Electrical energy, J: ``sum P_k Ts`` (power held over each period)."""
    return float(np.sum(power_W) * period_s)


def plateau_errors(t, y_mm, plateaus, window_s: float = STEADY_WINDOW_S, tolerance_pct: float = 10.0,
                   zero_tolerance_mm: float = 0.1) -> list[dict]:
    """Settled error of every plateau of a piecewise-constant reference.

    For each ``(start_s, end_s, level_mm)``: the mean of ``y`` over the last
    ``min(window_s, plateau / 2)`` seconds, its error in mm and in % of the level,
    and ``within`` = ``|error| <= tolerance_pct`` % of the level (for a 0 mm level:
    ``|error| <= zero_tolerance_mm``).
    """
    t, y = np.asarray(t, float), np.asarray(y_mm, float)
    out = []
    for start, end, level in plateaus:
        win = min(window_s, (end - start) / 2)
        w = _window(t, end - win, end)
        if not w.any():
            continue
        err = float(np.mean(y[w]) - level)
        pct = 100.0 * err / level if level != 0 else math.nan
        within = abs(err) <= zero_tolerance_mm if level == 0 else abs(pct) <= tolerance_pct
        out.append({"start_s": float(start), "end_s": float(end), "level_mm": float(level),
                    "error_mm": err, "error_pct": pct, "within": bool(within)})
    return out


def descent_voltage_V(t, voltage_V, plateaus, window_s: float = 1.0) -> list[float]:
    """Lowest voltage in the first ``window_s`` after every downward reference edge, V.

    The paper: on the way down "the control voltage is reduced (exactly to zero volts)".
    """
    t, v = np.asarray(t, float), np.asarray(voltage_V, float)
    out = []
    for (_, _, prev), (start, _, level) in zip(plateaus[:-1], plateaus[1:]):
        if level < prev:
            w = _window(t, start, start + window_s)
            if w.any():
                out.append(float(np.min(v[w])))
    return out
