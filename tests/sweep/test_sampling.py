"""Sampling of a sweep: --vary parsing, the Latin hypercube, configurations per sample."""

import numpy as np
import pytest

from smabundle.errors import ParameterError
from smabundle.params import PAPER, apply_overrides
from smabundle.sweep.sampling import config_for, draw_samples, latin_hypercube, parse_vary


def test_aliases_and_fields():
    v = parse_vary("h=80:110", PAPER)
    assert (v.section, v.field, v.low, v.high) == ("thermal", "heat_transfer_W_per_m2K", 80.0, 110.0)
    assert parse_vary("R=10:13", PAPER).field == "resistance_ohm"
    assert parse_vary("ambient=25", PAPER).low == parse_vary("ambient=25", PAPER).high == 25.0
    assert parse_vary("load.damping_N_s_per_m=0:5", PAPER).section == "load"


@pytest.mark.parametrize("item, match", [
    ("h", "NAME=LO:HI"),
    ("h=110:80", "above the high end"),
    ("h=a:b", "not a number"),
    ("bogus=1:2", "not known"),
    ("thermal.nope=1:2", "unknown field thermal.nope"),
    ("sim.substeps=10:20", "shared by the whole batch"),
    ("spread.groups=1:4", "shared by the whole batch"),
    ("wire_spread=0:2", "spread.groups=1"),
])
def test_bad_vary(item, match):
    homogeneous = apply_overrides(PAPER, {"spread": {"groups": 1}})
    with pytest.raises(ParameterError, match=match):
        parse_vary(item, homogeneous)


def test_latin_hypercube_one_point_per_stratum_and_seeded():
    u = latin_hypercube(50, 3, seed=7)
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 50).astype(int)) == list(range(50))
    assert np.array_equal(u, latin_hypercube(50, 3, seed=7))
    assert not np.array_equal(u, latin_hypercube(50, 3, seed=8))


def test_samples_in_range_and_configs():
    vs = [parse_vary("h=80:110", PAPER), parse_vary("ambient=20:30", PAPER)]
    x = draw_samples(PAPER, vs, 20, seed=1)
    assert x.shape == (20, 2)
    assert np.all((x[:, 0] >= 80) & (x[:, 0] < 110)) and np.all((x[:, 1] >= 20) & (x[:, 1] < 30))
    c = config_for(PAPER, vs, x[3])
    assert c.thermal.heat_transfer_W_per_m2K == x[3, 0] and c.thermal.ambient_C == x[3, 1]
    assert c.wire == PAPER.wire
    with pytest.raises(ParameterError, match="samples=0"):
        draw_samples(PAPER, vs, 0, seed=1)


def test_wire_spread_scales_every_spread():
    base = apply_overrides(PAPER, {"spread": {"groups": 4, "resistance_rel_std": 0.04,
                                              "transformation_temp_std_K": 1.5}})
    v = parse_vary("wire_spread=0:2", base)
    c = config_for(base, [v], [1.5])
    assert c.spread.resistance_rel_std == pytest.approx(0.06)
    assert c.spread.transformation_temp_std_K == pytest.approx(2.25)
    assert c.spread.groups == 4
    assert config_for(base, [v], [0.0]).spread.resistance_rel_std == 0.0
