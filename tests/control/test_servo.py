"""The observer-based servo (Eq. 15-19) against a plain numpy transcription of the equations."""

import numpy as np
import pytest

from smabundle.control import ObserverServo, make_controller, servo_params
from smabundle.control import kernels
from smabundle.errors import DesignError, ParameterError
from smabundle.params import PAPER


def reference_servo(design, positions_m, references_m):
    """Eq. (15)-(19) and (40)-(41) written out with numpy, one tick at a time."""
    Ad, Bd, Cd, K, L = (np.asarray(a, float).reshape(-1)[0] for a in
                        (design.Ad, design.Bd, design.Cd, design.K, design.L))
    offset = Cd * design.T_prime_C  # C T'
    umax = (design.voltage_limit_V / design.amplifier_gain) ** 2
    xhat, u_prev, out = 0.0, 0.0, []
    for pos, ref in zip(positions_m, references_m):
        y = pos * 1e3 + offset
        yd = ref * 1e3 + offset
        xp = Ad * xhat + Bd * u_prev  # Eq. (16) prediction
        xhat = xp + L * (y - Cd * xp)  # Eq. (16) correction
        x_ss = yd / Cd  # Eq. (18), scalar closed form
        u_ss = (1 - Ad) * x_ss / Bd
        u = u_ss - K * (xhat - x_ss)  # Eq. (15), (19)
        u_prev = min(max(u, 0.0), umax)  # applied input, u = command^2
        out.append(np.sqrt(u_prev) * design.amplifier_gain)
    return np.array(out)


def test_servo_matches_equations(paper_design):
    rng = np.random.default_rng(3)
    pos = np.cumsum(rng.normal(0, 2e-5, 400))
    ref = np.where(np.arange(400) < 200, 1e-3, 0.2e-3)
    servo = ObserverServo(paper_design)
    got = np.array([servo.step(p, r) for p, r in zip(pos, ref)])
    want = reference_servo(paper_design, pos, ref)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    # both limits are exercised by this sequence
    assert got.max() == pytest.approx(30.0) and got.min() == 0.0


def test_feedforward_is_eq18(paper_design):
    p = servo_params(paper_design)
    ad, bd, cd, k, el, nx, sc = kernels.servo_offsets(1)
    Ad, Bd, Cd = 0.99916519, 0.010701227483, 0.9006
    assert p[nx] == pytest.approx(1 / Cd, rel=1e-12)  # x_ss per mm of y_d
    assert p[sc] == pytest.approx((1 - Ad) / (Cd * Bd), rel=1e-9)  # u_ss per mm
    assert p[sc + 1] == pytest.approx(Cd * 25.0)  # C T', Eq. (40)-(42)
    assert p[sc + 2] == pytest.approx(3.0)  # 30 V / 10x


def test_estimator_fed_with_applied_input(paper_design):
    """After a saturated tick the estimator predicts with u = 3^2, not the unsaturated u."""
    servo = ObserverServo(paper_design)
    v = servo.step(0.0, 5e-3)  # far away: saturated
    assert v == pytest.approx(30.0)
    assert servo.u_applied == pytest.approx(9.0)
    raw = servo.state[2 + kernels.SERVO_S_U_RAW]
    assert raw > 9.0
    xhat0 = servo.x_hat
    servo.step(0.0, 5e-3)
    Ad, Bd, Cd, L = 0.99916519, 0.010701227483, 0.9006, 1.110429
    xp = Ad * xhat0 + Bd * 9.0
    assert servo.x_hat == pytest.approx(xp + L * (Cd * 25.0 - Cd * xp), rel=1e-12)


def test_one_way_exactly_zero(paper_design):
    servo = ObserverServo(paper_design)
    for _ in range(50):
        servo.step(4e-3, 4e-3)
    assert servo.step(4e-3, 0.0) == 0.0  # the reference below: the wires must cool
    assert servo.u_applied == 0.0


def test_reset_restores_state(paper_design):
    servo = ObserverServo(paper_design)
    first = [servo.step(0.0, 1e-3) for _ in range(5)]
    servo.reset()
    again = [servo.step(0.0, 1e-3) for _ in range(5)]
    assert first == again


def test_estimation_error_small(paper_design):
    """With Cd L = 1.00005 the posterior residual is 5e-5 of the innovation (Fig. 4)."""
    servo = ObserverServo(paper_design)
    servo.step(0.0, 0.0)
    servo.step(0.001e-3, 0.0)
    assert abs(servo.estimation_error_mm) < 1e-4
    assert servo.estimate_m == pytest.approx(0.001e-3 - servo.estimation_error_mm * 1e-3, rel=1e-9, abs=1e-15)


def test_refuses_dd(paper_design):
    from dataclasses import replace

    with pytest.raises(DesignError, match="Dd"):
        ObserverServo(replace(paper_design, Dd=np.array([[0.1]])))


def test_refuses_shape(paper_design):
    from dataclasses import replace

    with pytest.raises(DesignError, match="K"):
        ObserverServo(replace(paper_design, K=np.array([1.0, 2.0])))


def test_py_func_is_same_law(paper_design):
    servo = ObserverServo(paper_design)
    state2 = servo.state.copy()
    for pos, ref in [(0.0, 1e-3), (1e-4, 1e-3), (8e-4, 1e-3), (1.2e-3, 1e-3)]:
        a = kernels.servo_step(servo.params, servo.state, pos, ref)
        b = kernels.servo_step.py_func(servo.params, state2, pos, ref)
        assert a == pytest.approx(b, rel=1e-14, abs=1e-14)


def test_make_controller_checks():
    with pytest.raises(ParameterError, match="expected one of lqr, h2, pid"):
        make_controller("lqg")
    pid = make_controller("pid", PAPER)
    assert pid.Ts_s == PAPER.sim.control_period_s


def test_make_controller_refuses_period(paper_design):
    from dataclasses import replace

    with pytest.raises(ParameterError, match="control period"):
        make_controller("lqr", PAPER, design=replace(paper_design, Ts_s=0.01))
