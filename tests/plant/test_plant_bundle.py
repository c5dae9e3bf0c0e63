"""The bundle: groups and spread, electrical topology, the Plant wrapper and its refusals."""

import math

import numpy as np
import pytest

from smabundle.errors import ParameterError
from smabundle.params import HOMOGENEOUS, resolve_config
from smabundle.plant import (
    Plant,
    bundle_current_A,
    bundle_power_W,
    bundle_substep,
    group_counts,
    pack,
    rest_state,
)
from smabundle.plant.bundle import G_AS, G_CONDUCTANCE, G_HEAT_CAPACITY, G_RESISTANCE

PROFILE = ((30.0, 0.8), (0.0, 0.4), (25.0, 0.6), (0.0, 1.2))


def _run(config):
    plant = Plant(config)
    trace = []
    for volts, seconds in PROFILE:
        for _ in range(int(round(seconds / config.sim.control_period_s))):
            plant.advance(volts, config.sim.control_period_s)
            trace.append(plant.outputs())
    return plant, trace


@pytest.mark.parametrize("groups", [2, 4, 5])
def test_zero_spread_groups_equal_the_homogeneous_bundle(groups):
    p1, t1 = _run(HOMOGENEOUS)
    pg, tg = _run(resolve_config(base=HOMOGENEOUS, sets=[f"spread.groups={groups}"]))
    # each group's thermal state is the same number as the single group's
    assert np.all(pg.temperature_C == p1.temperature_C[0])
    assert np.all(pg.fraction == p1.fraction[0])
    for a, b in zip(t1, tg):
        assert b.temperature_C == pytest.approx(a.temperature_C, rel=1e-15)
        assert b.austenite_fraction == pytest.approx(a.austenite_fraction, rel=1e-15, abs=1e-15)
        # the load sees sums over groups: equal to rounding
        assert b.displacement_m == pytest.approx(a.displacement_m, rel=1e-10, abs=1e-14)
        assert b.force_N == pytest.approx(a.force_N, rel=1e-12)
        assert b.current_A == pytest.approx(a.current_A, rel=1e-14)
    assert max(o.displacement_m for o in t1) > 5e-3  # the profile did move the load


def test_group_counts_sum_to_the_wire_count():
    assert list(group_counts(48, 5)) == [10, 10, 10, 9, 9]
    assert list(group_counts(48, 1)) == [48]
    with pytest.raises(ParameterError, match="spread.groups=49 must not exceed bundle.wire_count=48"):
        group_counts(48, 49)


def test_spread_is_reproducible_and_stratified():
    sets = ["spread.groups=8", "spread.resistance_rel_std=0.1", "spread.heat_transfer_rel_std=0.2",
            "spread.transformation_temp_std_K=3", "spread.extra_heat_capacity_fraction=0.5",
            "spread.extra_heat_capacity_rel_std=0.1"]
    a = pack(resolve_config(base=HOMOGENEOUS, sets=sets + ["spread.seed=3"])).groups
    b = pack(resolve_config(base=HOMOGENEOUS, sets=sets + ["spread.seed=3"])).groups
    c = pack(resolve_config(base=HOMOGENEOUS, sets=sets + ["spread.seed=4"])).groups
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # stratified normal quantiles: symmetric, so the log-mean is the nominal exactly
    r = HOMOGENEOUS.wire.resistance_ohm
    assert np.mean(np.log(a[:, G_RESISTANCE] / r)) == pytest.approx(0.0, abs=1e-14)
    assert np.mean(a[:, G_AS]) == pytest.approx(68.0, abs=1e-12)
    from scipy.special import ndtri

    quantiles = ndtri((np.arange(8) + 0.5) / 8)
    assert np.sort(a[:, G_AS] - 68.0) == pytest.approx(3 * quantiles)
    c_wire = HOMOGENEOUS.wire.mass_kg * HOMOGENEOUS.wire.specific_heat_J_per_kgK
    assert np.median(a[:, G_HEAT_CAPACITY]) == pytest.approx(1.5 * c_wire, rel=0.05)
    assert np.std(np.log(a[:, G_CONDUCTANCE])) == pytest.approx(0.2 * np.std(quantiles))


def test_electrical_topology():
    """8 sets of 6 wires: each wire sees V/6, the bundle current is V / R_bundle."""
    packed = pack(HOMOGENEOUS)
    R = HOMOGENEOUS.bundle_resistance_ohm
    assert bundle_current_A(30.0, packed.groups, packed.body) == pytest.approx(30.0 / R, rel=1e-14)
    assert bundle_power_W(30.0, packed.groups, packed.body) == pytest.approx(900.0 / R, rel=1e-14)
    # a measured bundle resistance is honoured
    packed = pack(resolve_config(base=HOMOGENEOUS, sets=["bundle.resistance_ohm=12.5"]))
    assert bundle_current_A(24.0, packed.groups, packed.body) == pytest.approx(24.0 / 12.5, rel=1e-14)
    # with spread: current = power / V
    packed = pack(resolve_config(base=HOMOGENEOUS, sets=["spread.groups=4", "spread.resistance_rel_std=0.1"]))
    assert bundle_current_A(20.0, packed.groups, packed.body) == pytest.approx(
        bundle_power_W(20.0, packed.groups, packed.body) / 20.0, rel=1e-14
    )


def test_plain_python_baseline_matches_compiled():
    packed = pack(resolve_config(base=HOMOGENEOUS, sets=["spread.groups=3", "spread.transformation_temp_std_K=2"]))
    a = rest_state(packed)
    b = rest_state(packed)
    for _ in range(3000):
        bundle_substep(*a, 30.0, packed.groups, packed.body, 1e-4)
        bundle_substep.py_func(*b, 30.0, packed.groups, packed.body, 1e-4)
    for x, y in zip(a, b):
        assert x == pytest.approx(y, rel=1e-9, abs=1e-15)
    assert a[1].max() > 0  # transformation started


def test_plant_outputs_reset_and_units():
    plant = Plant(HOMOGENEOUS)
    o = plant.outputs()
    assert (o.displacement_m, o.temperature_C, o.austenite_fraction, o.current_A) == (0.0, 25.0, 0.0, 0.0)
    plant.advance(20.0, 1.0)
    o = plant.outputs()
    assert plant.time_s == pytest.approx(1.0)
    assert o.current_A == pytest.approx(20.0 / HOMOGENEOUS.bundle_resistance_ohm)
    assert o.power_W == pytest.approx(400.0 / HOMOGENEOUS.bundle_resistance_ohm)
    assert o.temperature_C > 40.0
    plant.reset()
    assert plant.outputs().temperature_C == 25.0 and plant.time_s == 0.0


@pytest.mark.parametrize(
    "voltage, duration, words",
    [
        (31.0, 0.005, "voltage_V=31.0 must be within the rig's command range 0..30 V"),
        (-1.0, 0.005, "voltage_V=-1.0"),
        (math.nan, 0.005, "voltage_V=nan"),
        ("5", 0.005, "voltage_V='5' must be a number"),
        (5.0, 1.5e-4, "duration_s=0.00015 must be a whole number of physics substeps"),
        (5.0, 0.0, "duration_s=0.0 must be a positive"),
        (5.0, -1.0, "duration_s=-1.0 must be a positive"),
        (5.0, math.inf, "duration_s=inf"),
    ],
)
def test_plant_refuses_bad_input(voltage, duration, words):
    plant = Plant(HOMOGENEOUS)
    with pytest.raises(ParameterError) as info:
        plant.advance(voltage, duration)
    assert words in str(info.value)
    assert plant.time_s == 0.0
