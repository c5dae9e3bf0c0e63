"""Sensors and amplifier: the Section 4 specifications."""

import numpy as np
import pytest

from smabundle.params import PAPER, resolve_config
from smabundle.sim import sensors as sn


def test_linearity_error_within_spec_and_tared():
    sp = sn.sensor_params(PAPER, seed=4)
    fs = PAPER.sensors.position_range_m
    r = np.linspace(0, fs, 3001)
    e = np.array([sn.linearity_error_m(sp, v) for v in r])
    assert np.max(np.abs(e)) == pytest.approx(0.00361 * fs, rel=1e-3)  # +-0.361 % FS, worst case
    assert e[0] == pytest.approx(0.0, abs=1e-15) and e[-1] == pytest.approx(0.0, abs=1e-12)
    assert sn.measure_position_m(sp, 0.0, 0.0) == 0.0  # tared at rest
    # 1 mm of travel reads 1 mm plus the change of the linearity error
    rest = PAPER.sensors.position_rest_reading_m
    want = 1e-3 + sn.linearity_error_m(sp, rest + 1e-3) - sn.linearity_error_m(sp, rest)
    assert sn.measure_position_m(sp, 1e-3, 0.0) == pytest.approx(want, rel=1e-12)


def test_ideal_sensors_without_noise():
    sp = sn.sensor_params(PAPER, noise=False)
    assert sn.measure_position_m(sp, 1.234e-3, 5.0) == pytest.approx(1.234e-3, rel=1e-12)
    assert sn.measure_force_N(sp, 49.0, 5.0) == 49.0
    assert sn.measure_current_A(sp, 2.5, 5.0) == pytest.approx(2.5)


def test_noise_levels_and_range():
    sp = sn.sensor_params(PAPER)
    assert sn.measure_position_m(sp, 0.0, 1.0) == pytest.approx(PAPER.sensors.position_noise_m, rel=1e-9)
    assert sn.measure_force_N(sp, 49.0, 3.0) == pytest.approx(49.0 + 0.445)  # 3 sigma = accuracy
    assert sn.measure_current_A(sp, 2.0, 1.0) == pytest.approx(2.0 + 1e-3)  # 1 mV/A shunt
    assert sn.measure_force_N(sp, 1000.0, 0.0) == 445.0  # load cell range
    # the transducer cannot read below its range: rest sits 2 mm above its zero
    assert sn.measure_position_m(sp, -5e-3, 0.0) == pytest.approx(-sp[sn.SP_POS_TARE])


def test_quantization():
    cfg = resolve_config(sets=["sensors.adc_bits=8"])
    sp = sn.sensor_params(cfg, noise=False)
    q = cfg.sensors.position_range_m / 256
    reading = sn.measure_position_m(sp, 1e-3, 0.0) + sp[sn.SP_POS_TARE]
    assert reading / q == pytest.approx(round(reading / q), abs=1e-9)
    assert abs(sn.measure_position_m(sp, 1e-3, 0.0) - 1e-3) <= q


def test_amplifier_supply_limits():
    ap = sn.amplifier_params(PAPER)
    assert sn.amplifier_output_V(ap, 15.0) == 15.0
    assert sn.amplifier_output_V(ap, -1.0) == 0.0
    assert sn.amplifier_output_V(ap, 100.0) == PAPER.rig.supply_V  # 48 V supply
    cfg = resolve_config(sets=["rig.supply_current_A=2.0"])
    ap = sn.amplifier_params(cfg)
    assert sn.amplifier_output_V(ap, 30.0) == pytest.approx(2.0 * cfg.bundle_resistance_ohm)


def test_chain_reproducible():
    a, b, c = sn.SensorChain(PAPER, seed=7), sn.SensorChain(PAPER, seed=7), sn.SensorChain(PAPER, seed=8)
    for chain in (a, b, c):
        chain.reset(0.0, 49.0, 0.0)
    ra = [a.read(1e-3, 49.0, 2.0) for _ in range(20)]
    rb = [b.read(1e-3, 49.0, 2.0) for _ in range(20)]
    rc = [c.read(1e-3, 49.0, 2.0) for _ in range(20)]
    assert ra == rb and ra != rc
    a.reset(0.0, 49.0, 0.0)
    assert [a.read(1e-3, 49.0, 2.0) for _ in range(20)] == ra
