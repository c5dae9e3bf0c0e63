"""Metrics on hand-computed traces."""

import math

import numpy as np
import pytest

from smabundle.experiments import metrics as m


def ramp_trace():
    """y rises linearly 0 -> 1.2 mm over 0..1.2 s, then steps back to 1.0 mm at 2 s."""
    t = np.arange(0, 10, 0.01)
    y = np.clip(t, 0, 1.2)
    y[t >= 2.0] = 1.0
    return t, y


def test_rise_time_linear_ramp():
    t, y = ramp_trace()
    # 0.1 mm at t = 0.1 s, 0.9 mm at t = 0.9 s
    assert m.rise_time_s(t, y, 0.0, 1.0) == pytest.approx(0.8, abs=1e-9)
    # interpolation between samples: 0.1 -> 0.9 of a 2 mm step on a 0.5 mm/s ramp
    t2 = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    assert m.rise_time_s(t2, 0.5 * t2, 0.0, 2.0) == pytest.approx((1.8 - 0.2) / 0.5)
    assert math.isnan(m.rise_time_s(t, 0.5 * y, 0.0, 1.0))  # never reaches 90 %


def test_rise_time_downward():
    t = np.arange(0, 5, 0.01)
    y = 4.0 - np.clip(t, 0, 2.0)  # 4 -> 2 mm at 1 mm/s
    assert m.rise_time_s(t, y, 4.0, 2.0) == pytest.approx(1.6, abs=1e-9)


def test_overshoot_settling_steady_state():
    t, y = ramp_trace()
    assert m.overshoot_pct(t, y, 0.0, 1.0) == pytest.approx(20.0)
    assert m.settling_time_s(t, y, 0.0, 1.0) == pytest.approx(2.0)  # inside 2 % from the 2 s drop
    assert m.steady_state_error_pct(t, y, 0.0, 1.0, end_s=10.0) == pytest.approx(0.0)
    y2 = y.copy()
    y2[t >= 8.0] = 0.95  # last 2 s at 0.95 mm: -5 %
    assert m.steady_state_error_pct(t, y2, 0.0, 1.0, end_s=10.0) == pytest.approx(-5.0)
    assert math.isnan(m.settling_time_s(t, y2, 0.0, 1.0))  # leaves the band at the end
    assert m.overshoot_pct(t, np.minimum(y, 0.9), 0.0, 1.0) == 0.0


def test_rms_voltage_force_energy():
    assert m.rms_error_mm([0, 0, 0, 0], [1, -1, 1, -1]) == pytest.approx(1.0)
    t = np.arange(0, 10, 0.5)
    v = np.where(t < 1, 30.0, 15.0)
    assert m.peak_voltage_V(v) == 30.0
    assert m.hold_voltage_V(t, v, end_s=10.0) == 15.0
    assert m.force_range_kg([49.05, 53.955], 9.81) == pytest.approx((5.0, 5.5))
    assert m.energy_J([10.0, 10.0, 20.0], 0.5) == pytest.approx(20.0)
    assert m.estimation_error_std_mm([5.0, 1.0, -1.0, 1.0, -1.0]) == pytest.approx(1.0)  # first tick left out


def test_plateaus_and_descent():
    t = np.arange(0, 30, 0.1)
    ref_plateaus = [(0.0, 10.0, 2.0), (10.0, 20.0, 4.0), (20.0, 30.0, 0.0)]
    y = np.select([t < 10, t < 20], [1.9, 4.5], 0.05)
    v = np.select([t < 10, t < 20], [15.0, 20.0], 0.0)
    pl = m.plateau_errors(t, y, ref_plateaus)
    assert [p["error_pct"] for p in pl[:2]] == pytest.approx([-5.0, 12.5])
    assert [p["within"] for p in pl] == [True, False, True]
    assert pl[2]["error_mm"] == pytest.approx(0.05)
    assert m.descent_voltage_V(t, v, ref_plateaus) == [0.0]
