"""The benchmarks' competitors run the SAME closed loop as the engine; ``smabundle bench --json``."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import baselines as bl  # noqa: E402
from bench_engine import BENCH  # noqa: E402  (the paper's homogeneous bundle, linear branches)

from smabundle.cli import main  # noqa: E402
from smabundle.control import make_controller  # noqa: E402
from smabundle.params import PAPER, apply_overrides  # noqa: E402
from smabundle.sim import engine  # noqa: E402
from smabundle.sim.closed_loop import simulate  # noqa: E402


def test_plain_python_is_the_compiled_loop():
    ctrl = make_controller("lqr", PAPER)
    r = simulate(PAPER, ctrl, "square", 0.05, seed=4)  # the calibrated bundle: groups, shaped branches
    traces = bl.plain_python_run(bl.loop_args(PAPER, ctrl, "square", 0.05, 4))
    assert np.array_equal(traces, r.traces, equal_nan=True)
    # really plain Python: the pure copy of the loop calls no compiled function
    f = bl.pure(engine.pb.run_prepared)
    assert type(f).__name__ == "function" and type(f.__globals__["_advance_row"]).__name__ == "function"
    g = bl.pure(engine.pb.group_advance)
    assert type(g.__globals__["thermal_core_shaped"]).__name__ == "function"


def test_python_control_model_is_the_same_loop():
    pytest.importorskip("control")
    ctrl = make_controller("lqr", BENCH)
    r = simulate(BENCH, ctrl, "step:1", 0.3, seed=2)
    out = bl.python_control_run(BENCH, ctrl, "step:1", 0.3, 2)
    assert r["voltage_V"].max() == 30.0 and r["temperature_C"][-1] > r["temperature_C"][0] + 1.0  # heating
    np.testing.assert_allclose(out[:, 0], r["position_m"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out[:, 1], r["position_measured_m"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out[:, 2], r["voltage_V"], rtol=1e-12, atol=1e-12)


def test_numpy_batch_is_the_same_loop():
    configs = [apply_overrides(BENCH, {"thermal": {"heat_transfer_W_per_m2K": h, "ambient_C": a},
                                       "bundle": {"resistance_ohm": r}})
               for h, a, r in [(80.0, 20.0, 10.0), (110.0, 30.0, 13.0)]]
    plan = engine.plan_batch(configs, "lqr", "square", 0.3, seed=1)
    ours = plan.run(columns=("position_m", "position_measured_m", "voltage_V", "temperature_C"))
    theirs = bl.numpy_batch_run(plan)
    assert ours[:, :, 2].max() == 30.0 and abs(ours[0, -1, 3] - ours[1, -1, 3]) > 0.1  # the samples differ
    np.testing.assert_allclose(theirs, ours, rtol=1e-9, atol=1e-15)


def test_bench_command_json(capsys):
    assert main(["bench", "--json", "--quick"]) == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("single_s", "batch1000_s", "python_control_s", "plain_python_s", "tick_us"):
        assert key in r
    assert r["single_s"] > 0 and r["plain_python_s"] > r["single_s"]
    assert r["ratios"]["numpy_over_batch"] > 1
