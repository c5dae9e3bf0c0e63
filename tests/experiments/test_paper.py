"""The experiments on the simulated rig: metric plumbing, targets, the PID tuning procedure."""

import numpy as np
import pytest

from smabundle.experiments import evaluate, result_metrics, run_experiment
from smabundle.experiments.tuning import tune_pid
from smabundle.params import PAPER
from smabundle.sim.closed_loop import simulate


def test_pid_staircase_metrics_consistent():
    run = run_experiment(PAPER, "pid", "staircase", duration_scale=0.25)
    mt, r = run.metrics, run.result
    assert [p["level_mm"] for p in mt["plateaus"]] == [0.0, 2.0, 4.0, 2.0, 0.0]
    y = r["position_measured_m"] * 1e3
    assert mt["rms_error_mm"] == pytest.approx(np.sqrt(np.mean((y - r["reference_m"] * 1e3) ** 2)))
    assert mt["peak_voltage_V"] <= 30.0
    assert mt["estimation_error_std_mm"] is None  # a PID has no estimator
    assert "rise_time_s" not in mt


def test_step_metrics_match_a_python_loop(paper_design):
    """The compiled loop on the linear design model against the runtime objects in a Python loop."""
    from smabundle.control import ObserverServo
    from smabundle.experiments import metrics as m
    from smabundle.sim.filters import ButterworthFilter

    d = paper_design
    r = simulate(PAPER, ObserverServo(d), "step:1", plant="linear", noise=False)
    servo, filt = ObserverServo(d), ButterworthFilter.from_config(PAPER)
    Ad, Bd, Cd = 0.99916519, 0.010701227483, 0.9006
    x, ys, vs = 25.0, [], []  # the linear model starts at its 0 mm point x = T'
    filt.reset(0.0)
    for ref in r["reference_m"]:
        y_o = Cd * (x - 25.0) * 1e-3  # Eq. (39), m
        v = servo.step(filt.step(y_o), ref)
        ys.append(y_o * 1e3)
        vs.append(v)
        x = Ad * x + Bd * (v / 10.0) ** 2  # Eq. (14), u = command^2
    np.testing.assert_allclose(r["position_m"] * 1e3, ys, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r["voltage_V"], vs, rtol=1e-9, atol=1e-9)
    mt = result_metrics(r)
    y_meas = r["position_measured_m"] * 1e3
    assert mt["rise_time_s"] == pytest.approx(m.rise_time_s(r.time_s, y_meas, 0.0, 1.0))
    assert 0.0 < mt["rise_time_s"] < 0.2
    assert mt["steady_state_error_pct"] == pytest.approx(0.0, abs=1e-7)
    assert mt["peak_voltage_V"] == 30.0


def test_tuning_picks_smallest_admissible_itae():
    out = tune_pid(PAPER, kp_grid=(100.0, 300.0), ki_grid=(400.0, 1347.0))
    adm = [s for s in out["grid"] if s["overshoot_pct"] <= 10 and abs(s["steady_state_error_pct"]) <= 2]
    assert out["admissible"] == len(adm) == 3  # (100, 1347) overshoots 6 % but misses the 2 % sse
    assert out["best"]["itae"] == min(s["itae"] for s in adm)
    assert (out["best"]["kp"], out["best"]["ki"]) == (300.0, 1347.0)  # the stored TUNED_PAPER_GAINS


def test_targets_fail_on_missing_values():
    rows = evaluate({})
    assert rows and not any(r["pass"] for r in rows)
    assert {r["controller"] for r in rows} == {"lqr", "h2", "pid"}
