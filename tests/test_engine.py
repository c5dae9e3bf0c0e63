"""The batch engine: every sample bit-identical to the single run of its configuration."""

import numpy as np
import pytest

from smabundle.control import make_controller
from smabundle.errors import ParameterError
from smabundle.experiments.paper import result_metrics
from smabundle.params import PAPER, apply_overrides
from smabundle.sim import engine
from smabundle.sim.closed_loop import simulate
from smabundle.sim.references import square


def _configs(spread=False):
    base = PAPER
    if spread:
        base = apply_overrides(PAPER, {"spread": {"groups": 3, "resistance_rel_std": 0.05,
                                                  "heat_transfer_rel_std": 0.1,
                                                  "transformation_temp_std_K": 2.0, "seed": 4}})
    out = []
    for h, amb, r in [(80.0, 20.0, 10.0), (100.0, 25.0, 11.0), (110.0, 30.0, 13.0)]:
        out.append(apply_overrides(base, {"thermal": {"heat_transfer_W_per_m2K": h, "ambient_C": amb},
                                          "bundle": {"resistance_ohm": r}}))
    return out


@pytest.mark.parametrize("controller", ["lqr", "pid"])
def test_batch_equals_single_runs_bit_for_bit(controller):
    configs = _configs()
    ref = square(0.8, 8.0)  # 10x faster than the paper's: both edges within 2.5 s
    plan = engine.plan_batch(configs, controller, ref, 2.5, seed=3)
    traces = plan.run()
    ctrl = make_controller(controller, configs[0])
    for i, c in enumerate(configs):
        single = simulate(c, ctrl, ref, 2.5, seed=3)
        assert np.array_equal(single.traces, traces[i], equal_nan=True), f"sample {i}"
    # the samples really differ (the parameters matter) and the run did move the load
    assert np.max(traces[:, :, 1]) > 0.5e-3
    assert not np.array_equal(traces[0], traces[2])


def test_batch_with_wire_groups_and_metrics():
    configs = _configs(spread=True)
    ctrl = make_controller("h2", configs[0])
    results = engine.simulate_batch(configs, ctrl, "step:1", 3.0, seed=1)
    plan = engine.plan_batch(configs, ctrl, "step:1", 3.0, seed=1)
    kept = plan.run(1, 3, columns=engine.METRIC_COLUMNS)
    for i, c in enumerate(configs):
        single = simulate(c, ctrl, "step:1", 3.0, seed=1)
        assert np.array_equal(single.traces, results[i].traces, equal_nan=True)
        if i >= 1:
            m_batch = result_metrics(plan.result(kept[i - 1], i, engine.METRIC_COLUMNS))
            assert m_batch == result_metrics(single)


def test_block_size_and_padding_do_not_change_samples():
    configs = _configs() * 3  # 9 samples: blocks of 4 leave a padded block
    plan = engine.plan_batch(configs, "lqr", "step:1", 0.5)
    a = plan.run(columns=("position_m", "voltage_V"), block=4)
    b = plan.run(columns=("position_m", "voltage_V"), block=1, parallel=False)
    assert a.shape == (9, 100, 2)
    assert np.array_equal(a, b)
    assert np.array_equal(a[0], a[3]) and np.array_equal(a[2], a[8])


def test_errors():
    with pytest.raises(ParameterError, match="at least one"):
        engine.plan_batch([], "lqr")
    other = apply_overrides(PAPER, {"sim": {"substeps": 25}})
    with pytest.raises(ParameterError, match="sim section differs"):
        engine.plan_batch([PAPER, other], "lqr")
    grouped = apply_overrides(PAPER, {"spread": {"groups": 2}})
    with pytest.raises(ParameterError, match="spread.groups"):
        engine.plan_batch([PAPER, grouped], "lqr")
    plan = engine.plan_batch([PAPER], "pid", "step:1", 0.1)
    with pytest.raises(ParameterError, match="trace column 'bogus'"):
        plan.run(columns=("bogus",))
    with pytest.raises(ParameterError, match="sample range"):
        plan.run(0, 2)


def test_batch_with_stress_shift_and_coulomb_equals_single_runs():
    """The branches the benchmark plant leaves off (Clausius-Clapeyron shift, Coulomb friction,
    shaped branches) are taken by the batch exactly as by the single run."""
    base = apply_overrides(PAPER, {"wire": {"cc_slope_austenite_Pa_per_K": 7e6,
                                            "cc_slope_martensite_Pa_per_K": 7e6},
                                   "load": {"coulomb_friction_N": 2.0}})
    configs = [apply_overrides(base, {"thermal": {"ambient_C": a}}) for a in (20.0, 28.0)]
    ctrl = make_controller("lqr", configs[0])
    traces = engine.plan_batch(configs, ctrl, "step:1", 1.5, seed=2).run()
    for i, c in enumerate(configs):
        single = simulate(c, ctrl, "step:1", 1.5, seed=2)
        assert np.array_equal(single.traces, traces[i], equal_nan=True), f"sample {i}"
    assert np.max(traces[:, :, 1]) > 0.2e-3
