"""The compiled open-loop driver (smabundle.sim.integrate) against the Plant wrapper."""

import csv
import math

import numpy as np
import pytest

from smabundle.errors import ParameterError
from smabundle.params import HOMOGENEOUS, resolve_config
from smabundle.plant import Plant
from smabundle.sim.integrate import simulate_openloop


def test_openloop_equals_plant_stepping():
    f = lambda t: 30.0 if t < 1.0 else (12.0 if t < 1.5 else 0.0)  # noqa: E731
    r = simulate_openloop(HOMOGENEOUS, f, 2.5)
    plant = Plant(HOMOGENEOUS)
    tc = HOMOGENEOUS.sim.control_period_s
    for k in range(len(r.time_s) - 1):
        plant.advance(f(k * tc), tc)
    o = plant.outputs()
    assert r.time_s.shape == (501,) and r.time_s[-1] == pytest.approx(2.5)
    assert r.displacement_m[-1] == o.displacement_m
    assert r.temperature_C[-1] == o.temperature_C
    assert r.force_N[-1] == o.force_N
    assert r.voltage_V[0] == 30.0 and r.voltage_V[-1] == 0.0
    assert r.displacement_m.max() > 1e-3


def test_final_values_and_csv(tmp_path):
    r = simulate_openloop(HOMOGENEOUS, 10.0, 1.0)
    fin = r.final()
    assert fin["force_kg"] == pytest.approx(4.99, rel=1e-9)
    assert fin["current_A"] == pytest.approx(10.0 / HOMOGENEOUS.bundle_resistance_ohm)
    assert fin["displacement_mm"] == pytest.approx(r.displacement_m[-1] * 1e3)
    path = r.to_csv(tmp_path / "run.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 201
    assert float(rows[-1]["temperature_C"]) == fin["temperature_C"]
    assert float(rows[0]["force_N"]) == pytest.approx(4.99 * 9.81)


@pytest.mark.parametrize(
    "voltage, duration, words",
    [
        (30.5, 1.0, "voltage_V=30.5"),
        (math.nan, 1.0, "voltage_V=nan"),
        (-0.1, 1.0, "voltage_V=-0.1"),
        (5.0, 0.0, "duration_s=0.0 must be a positive"),
        (5.0, -2.0, "duration_s=-2.0"),
        (5.0, 0.0123, "duration_s=0.0123 must be a whole number of control periods (0.005 s each)"),
        (lambda t: 40.0 * t, 1.0, "voltage_V(t=0.755 s)=30.2"),
    ],
)
def test_openloop_refusals(voltage, duration, words):
    with pytest.raises(ParameterError) as info:
        simulate_openloop(HOMOGENEOUS, voltage, duration)
    assert words in str(info.value)


def test_other_rates_are_whole_substeps():
    config = resolve_config(base=HOMOGENEOUS, sets=["sim.control_rate_Hz=100", "sim.substeps=20"])
    r = simulate_openloop(config, 20.0, 0.5)
    base = simulate_openloop(HOMOGENEOUS, 20.0, 0.5)
    assert len(r.time_s) == 51
    # 2 kHz vs 10 kHz physics: the same trajectory to first order in dt
    assert r.temperature_C[-1] == pytest.approx(base.temperature_C[-1], rel=2e-3)
    assert np.all(np.diff(r.time_s) == pytest.approx(0.01))
