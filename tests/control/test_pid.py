"""The PID baseline: the law by hand, output limits and anti-windup."""

import pytest

from smabundle.control import PID, PIDGains
from smabundle.errors import ParameterError


def test_pi_law_by_hand():
    pid = PID(PIDGains(kp_V_per_mm=2.0, ki_V_per_mm_s=10.0), Ts_s=0.005, voltage_limit_V=30.0)
    # e = 1 mm: P = 2, I = 10 * 0.005 * 1 = 0.05 per tick
    assert pid.step(0.0, 1e-3) == pytest.approx(2.05)
    assert pid.step(0.0, 1e-3) == pytest.approx(2.10)
    assert pid.integral_V == pytest.approx(0.10)


def test_derivative_on_measurement():
    pid = PID(PIDGains(kp_V_per_mm=0.0, ki_V_per_mm_s=0.0, kd_V_s_per_mm=1.0, derivative_tau_s=0.0),
              Ts_s=0.01, voltage_limit_V=30.0)
    assert pid.step(0.0, 1e-3) == 0.0  # no derivative kick on a reference step
    # measurement falls by 0.05 mm in 0.01 s: d = +5 mm/s -> 5 V
    assert pid.step(-0.05e-3, 1e-3) == pytest.approx(5.0)


def test_limits_and_anti_windup():
    pid = PID(PIDGains(kp_V_per_mm=5.0, ki_V_per_mm_s=50.0), Ts_s=0.005, voltage_limit_V=30.0)
    for _ in range(2000):  # 10 s far below a 4 mm reference
        v = pid.step(0.0, 4e-3)
    assert v == 30.0
    # P = 20 V; the integral (+1 V per tick) stopped where P + I met the limit, 10 V,
    # instead of winding up to 2000 V
    assert pid.integral_V == pytest.approx(10.0)
    # at the reference the output leaves saturation at once: no wind-up to unwind
    assert pid.step(4e-3, 4e-3) == pytest.approx(10.0)
    # far above: one-way, exactly zero; clipped at 0 V the integral is frozen too
    # (it keeps the last holding level instead of winding down below it)
    for _ in range(100):
        assert pid.step(8e-3, 0.0) == 0.0
    assert pid.integral_V == pytest.approx(10.0)


def test_conditional_integration_freezes():
    pid = PID(PIDGains(kp_V_per_mm=100.0, ki_V_per_mm_s=10.0), Ts_s=0.005, voltage_limit_V=30.0)
    pid.step(0.0, 1e-3)  # P = 100 V: saturated, the integral is frozen
    assert pid.integral_V == 0.0


def test_bad_gains():
    with pytest.raises(ParameterError, match="kp_V_per_mm"):
        PIDGains(kp_V_per_mm=-1.0, ki_V_per_mm_s=0.0)
    with pytest.raises(ParameterError, match="Ts_s"):
        PID(PIDGains(1.0, 1.0), Ts_s=0.0, voltage_limit_V=30.0)
