"""The compiled closed loop: the servo on its own design model, limits, seeds, results."""

import json

import numpy as np
import pytest

from smabundle.control import ObserverServo
from smabundle.errors import ParameterError
from smabundle.params import HOMOGENEOUS, PAPER
from smabundle.sim import closed_loop as cl
from smabundle.sim.closed_loop import simulate


def test_linear_plant_zero_steady_state_error(paper_design):
    """Noise-free, on the design model itself, the servo of Eq. (15)-(19) has no error."""
    r = simulate(PAPER, ObserverServo(paper_design), "step:1", plant="linear", noise=False)
    y_mm = r["position_m"] * 1e3
    assert np.max(np.abs(y_mm[-400:] - 1.0)) < 1e-9
    # the hold input is the feed-forward u_ss of Eq. (18): V = 10 sqrt(u_ss)
    u_ss = (1 - 0.99916519) * (1.0 / 0.9006 + 25.0) / 0.010701227483
    assert r["voltage_V"][-1] == pytest.approx(10 * np.sqrt(u_ss), rel=1e-9)
    assert r["voltage_V"][0] == 30.0  # saturated at motion start


def test_linear_plant_staircase_and_one_way(paper_design):
    r = simulate(PAPER, ObserverServo(paper_design), "staircase", plant="linear", noise=False)
    y_mm, v = r["position_m"] * 1e3, r["voltage_V"]
    n = 3200  # 16 s plateaus at 200 Hz
    for i, level in enumerate([0.0, 2.0, 4.0, 2.0, 0.0]):
        assert y_mm[(i + 1) * n - 1] == pytest.approx(level, abs=1e-9)
    assert v.min() == 0.0 and v.max() == 30.0
    assert np.all((v >= 0.0) & (v <= 30.0))
    assert v[3 * n] == 0.0 and v[4 * n] == 0.0  # exactly 0 V on the way down


def test_nonlinear_limits_and_seed(paper_design):
    servo = ObserverServo(paper_design)
    a = simulate(PAPER, servo, "step:1", duration_s=2.0, seed=5)
    b = simulate(PAPER, servo, "step:1", duration_s=2.0, seed=5)
    c = simulate(PAPER, servo, "step:1", duration_s=2.0, seed=6)
    np.testing.assert_array_equal(a.traces, b.traces)
    assert not np.array_equal(a.traces, c.traces)
    assert np.all((a["voltage_V"] >= 0) & (a["voltage_V"] <= 30.0))
    # the rest of the bundle: the load cell sees the payload's weight
    assert a["force_N"][0] == pytest.approx(4.99 * 9.81, rel=1e-6)


def test_py_func_is_the_same_loop(paper_design):
    servo = ObserverServo(paper_design)
    args = {}
    orig = cl.run_closed_loop

    def capture(*a):
        args["a"] = a
        return orig(*a)

    cl.run_closed_loop = capture
    try:
        r = simulate(PAPER, servo, "step:1", duration_s=0.1, seed=1)
    finally:
        cl.run_closed_loop = orig
    a = list(args["a"])
    for i, x in enumerate(a):  # fresh copies of every state array
        if isinstance(x, np.ndarray):
            a[i] = x.copy()
    a[3], a[4], a[5] = (s.copy() for s in cl.pb.rest_state(cl.pb.pack(PAPER)))
    a[-1] = np.zeros_like(r.traces)
    cl.run_closed_loop.py_func(*a)
    np.testing.assert_allclose(a[-1], r.traces, rtol=1e-12, atol=1e-15)


def test_result_save(tmp_path, paper_design):
    r = simulate(PAPER, ObserverServo(paper_design), "step:1", duration_s=0.05)
    csv_path, json_path = r.save(tmp_path / "out")
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[0] == "time_s" and "voltage_V" in header and len(csv_path.read_text().splitlines()) == 11
    meta = json.loads(json_path.read_text())
    assert meta["reference"] == "step:1" and meta["seed"] == 0
    assert set(r.to_frame()) == {"time_s", *cl.COLUMNS}


def test_bad_arguments(paper_design):
    servo = ObserverServo(paper_design)
    with pytest.raises(ParameterError, match="plant"):
        simulate(PAPER, servo, "step:1", plant="lumped")
    with pytest.raises(ParameterError, match="duration_s"):
        simulate(PAPER, servo, "step:1", duration_s=-1)


@pytest.mark.parametrize("method", ["lqr", "h2"])
def test_design_library_servo_on_its_model(method, paper_design):
    """make_controller uses design.calibration; the servo has no error on that design's model."""
    from smabundle.control import make_controller
    from smabundle.design.calibration import controller_design

    d = controller_design(method, "paper", PAPER)
    servo = make_controller(method, PAPER)
    assert servo.design.K[0, 0] == pytest.approx(d.K[0, 0], rel=1e-12)
    # the published-number fixture of these tests is the same model (to the rounding of Ad, Cd)
    assert d.Bd[0, 0] == pytest.approx(paper_design.Bd[0, 0], rel=1e-3)
    assert d.Cd[0, 0] == pytest.approx(paper_design.Cd[0, 0], rel=1e-4)
    r = simulate(PAPER, servo, "staircase:5", plant="linear", noise=False)
    y_mm = r["position_m"] * 1e3
    for i, level in enumerate([0.0, 2.0, 4.0, 2.0, 0.0]):
        assert y_mm[(i + 1) * 1000 - 1] == pytest.approx(level, abs=1e-9)


def test_filtered_noise_level_at_rest(paper_design):
    """At rest (0 mm, below As) the controller sees the transducer noise through the filter:
    std = sigma * sqrt(sum h_k^2), h the Butterworth impulse response (scipy).

    On the homogeneous bundle with Table 1's linear branches the servo's 0 mm hold
    (T' = 25 K above ambient) is far below As, so the load does not move at all; the
    calibrated bundle's toe would start to transform there."""
    from scipy import signal

    from smabundle.sim.references import Reference

    rest = Reference("csv", "rest", 80.0, ((0.0, 0.0),))
    r = simulate(HOMOGENEOUS, ObserverServo(paper_design), rest, seed=2)
    assert np.max(np.abs(r["position_m"])) < 1e-15  # 25 K above ambient holds, far below As
    sos = signal.butter(2, 25.0, fs=200.0, output="sos")
    impulse = signal.sosfilt(sos, np.r_[1.0, np.zeros(999)])
    want = HOMOGENEOUS.sensors.position_noise_m * np.sqrt(np.sum(impulse**2))
    assert np.std(r["position_measured_m"]) == pytest.approx(want, rel=0.05)
    assert np.mean(r["position_measured_m"]) == pytest.approx(0.0, abs=want / 10)  # tared
