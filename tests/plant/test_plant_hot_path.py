"""The hot path of the plant (constants per held voltage, no division per substep) is the
plain step, bit for bit; its scalar pieces are the physics they replace, to rounding."""

import numpy as np
import pytest

from smabundle.params import HOMOGENEOUS, PAPER, apply_overrides
from smabundle.plant import bundle_substep, group_step, pack, rest_state, run_substeps
from smabundle.plant import bundle as pb
from smabundle.plant.mechanics import load_step
from smabundle.plant.phase import branch_fraction
from smabundle.plant.thermal import branch_fraction_rates, segment_rates

SHIFTED = apply_overrides(PAPER, {"wire": {"cc_slope_austenite_Pa_per_K": 7e6,
                                           "cc_slope_martensite_Pa_per_K": 7e6},
                                  "load": {"coulomb_friction_N": 2.0}})
PROFILE = ((30.0, 25000), (0.0, 3000), (18.0, 3000), (0.0, 5000))


@pytest.mark.parametrize("config", [HOMOGENEOUS, PAPER, SHIFTED], ids=["homogeneous", "paper", "shifted"])
def test_run_substeps_is_bundle_substep_bit_for_bit(config):
    packed = pack(config)
    a = rest_state(packed)
    b = rest_state(packed)
    peak = 0.0
    for volts, n in PROFILE:
        run_substeps(*a, volts, packed.groups, packed.body, 1e-4, n)
        for _ in range(n):
            bundle_substep(*b, volts, packed.groups, packed.body, 1e-4)
        for x, y in zip(a, b):
            assert np.array_equal(x, y)
        peak = max(peak, a[1].max())
    assert peak > 0.1 and a[2][0] != 0.0  # transformed (heating, reversals, cooling) and moved


def test_group_step_is_the_bundle_step_of_one_group():
    config = apply_overrides(SHIFTED, {"spread": {"groups": 1}})
    packed = pack(config)
    T, xi, mech = rest_state(packed)
    b, g = packed.body, packed.groups[0]
    mech[0] = -2e-3  # below the rest position: a stretched wire, the stress shift is on
    peak = 0.0
    for volts in (30.0,) * 25000 + (0.0,) * 3000:
        t0, x0, pos = T[0], xi[0], mech[0]
        out = group_step(t0, x0, pos, volts / b[pb.B_SERIES], g[pb.G_RESISTANCE], g[pb.G_CONDUCTANCE],
                         g[pb.G_HEAT_CAPACITY], g[pb.G_LATENT], g[pb.G_AS], g[pb.G_AF], g[pb.G_MS],
                         g[pb.G_MF], b[pb.B_AMBIENT], config.wire.cc_slope_austenite_Pa_per_K,
                         config.wire.cc_slope_martensite_Pa_per_K, b[pb.B_REST_STRAIN], b[pb.B_LENGTH],
                         b[pb.B_MAX_STRAIN], b[pb.B_AREA], b[pb.B_E_AUSTENITE], b[pb.B_E_MARTENSITE],
                         1e-4, b[pb.B_TOE_K], b[pb.B_TOE_FRACTION], b[pb.B_TAIL_K], b[pb.B_TAIL_FRACTION])
        bundle_substep(T, xi, mech, volts, packed.groups, packed.body, 1e-4)
        assert (out[0], out[1]) == (T[0], xi[0])
        peak = max(peak, xi[0])
    assert peak > 0.1  # heated into the band (then a minor loop)


def test_load_update_is_load_step():
    body = pack(SHIFTED).body
    m, dt = body[pb.B_MASS], 1e-4
    inv, dt_inv, limit, dt_mg = pb.load_constants(body, dt)
    rng = np.random.default_rng(5)
    for x, v, f in zip(rng.normal(0, 1e-3, 200), rng.normal(0, 1e-2, 200), rng.normal(m * 9.81, 3.0, 200)):
        ref = load_step(x, v, f, m, body[pb.B_GRAVITY], body[pb.B_DAMPING], body[pb.B_COULOMB], dt)
        ours = pb.load_update(x, m * v - dt_mg + dt * f, inv, dt_inv, limit)
        assert ours == pytest.approx(ref, rel=1e-12, abs=1e-18)
        if ref[1] == 0.0:  # the friction holds the load: exactly at rest
            assert ours[1] == 0.0
    # sticking, slipping up, slipping down
    assert pb.load_update(0.0, 0.5 * limit, inv, dt_inv, limit) == (0.0, 0.0)
    assert pb.load_update(0.0, 3.0 * limit, inv, dt_inv, limit)[1] == pytest.approx(2.0 * limit * inv)
    assert pb.load_update(0.0, -3.0 * limit, inv, dt_inv, limit)[1] == pytest.approx(-2.0 * limit * inv)


def test_branch_fraction_from_rates_is_the_branch():
    w = PAPER.wire
    shape = (w.branch_toe_width_K, w.branch_toe_fraction, w.branch_tail_width_K, w.branch_tail_fraction)
    for lo, hi in ((w.austenite_start_C, w.austenite_finish_C), (w.martensite_finish_C, w.martensite_start_C)):
        rates = segment_rates(lo, hi, *shape)
        for T in np.linspace(-20.0, 140.0, 641):
            assert branch_fraction_rates(T, lo, hi, *shape, *rates) == pytest.approx(
                branch_fraction(T, lo, hi, *shape), rel=1e-13, abs=1e-15)


def test_pack_reciprocals():
    packed = pack(PAPER)
    b, g = packed.body, packed.groups
    assert b[pb.B_INV_LENGTH] * PAPER.wire.length_m == pytest.approx(1.0, rel=1e-15)
    assert b[pb.B_SHAPED] == 1.0 and pack(HOMOGENEOUS).body[pb.B_SHAPED] == 0.0
    assert b[pb.B_INV_CC_AUSTENITE] == 0.0  # no shift unless a slope is given
    assert pack(SHIFTED).body[pb.B_INV_CC_MARTENSITE] == pytest.approx(1 / 7e6)
    band = (1.0 - PAPER.wire.branch_toe_fraction - PAPER.wire.branch_tail_fraction)
    np.testing.assert_allclose(g[:, pb.G_RATE_H1] * (g[:, pb.G_AF] - g[:, pb.G_AS]), band, rtol=1e-14)
    hom = pack(HOMOGENEOUS).groups[0]
    assert hom[pb.G_RATE_H0] == hom[pb.G_RATE_H2] == 0.0
    assert hom[pb.G_RATE_H1] == 1.0 / (hom[pb.G_AF] - hom[pb.G_AS])
