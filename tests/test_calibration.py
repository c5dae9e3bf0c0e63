"""The rise-time calibration (smabundle.experiments.calibrate): the data fit, the stored
values being what the procedure returns, and the calibrated PAPER against the published
figures of Section 6 (Lee & Mavroidis 2002) as set by issue 4."""

import dataclasses

import pytest

from smabundle.experiments import calibrate as cb
from smabundle.params import HOMOGENEOUS, PAPER

PUBLISHED_RISE_S = 0.53  # Section 6, both controllers


@pytest.fixture(scope="module")
def fits():
    return cb.fit_all()


def test_branch_fit_to_the_flexinol_cycles(fits):
    for f in fits.values():
        # the steep part of the measured cycle is 8-10 K wide, like Table 1's 10 K bands
        assert 7.0 < f.af_C - f.as_C < 11.0 and 7.0 < f.ms_C - f.mf_C < 11.0
        # a toe of ~20 % over ~30 K and a tail of ~14 % over 35-45 K; the fit is good
        assert 0.15 < f.toe_fraction < 0.3 and 20.0 < f.toe_K < 40.0
        assert 0.1 < f.tail_fraction < 0.2 and 25.0 < f.tail_K < 50.0
        assert f.rms < 0.025
    # Clausius-Clapeyron: 8 MPa/K, within the 5-10 MPa/K of Ni-Ti
    cc = cb.fit_clausius_clapeyron(fits)
    assert cc["austenite_Pa_per_K"] == pytest.approx(8.1e6, rel=0.05)
    assert cc["martensite_Pa_per_K"] == pytest.approx(7.9e6, rel=0.05)


def test_stored_shape_is_the_fit(fits):
    shape = {k: cb._round_sig(v) for k, v in cb.fitted_shape(fits).items()}
    assert shape == {k: getattr(PAPER.wire, k) for k in shape}


def test_paper_is_homogeneous_plus_the_calibration(fits):
    over = {"wire": {k: cb._round_sig(v) for k, v in cb.fitted_shape(fits).items()},
            "spread": {**cb.CALIBRATION_SPREAD,
                       "extra_heat_capacity_fraction": PAPER.spread.extra_heat_capacity_fraction},
            **cb.CALIBRATION_POWER_BUDGET}
    assert cb.apply_overrides(HOMOGENEOUS, over) == PAPER
    # the stored values lie in their stated plausible ranges
    assert 80.0 <= PAPER.thermal.heat_transfer_W_per_m2K <= 110.0  # Table 1
    assert 20.0 <= PAPER.thermal.ambient_C <= 30.0  # Section 4
    assert 10.0 <= PAPER.bundle_resistance_ohm <= 13.0  # Section 4
    assert PAPER.spread.resistance_rel_std <= 0.10 and PAPER.spread.transformation_temp_std_K <= 5.0
    assert 8 <= PAPER.spread.groups <= 16  # reproduce stays fast


def test_homogeneous_bundle_is_the_rise_time_problem():
    """The paper's homogeneous bundle rises an order of magnitude too fast (issue 4)."""
    m = cb.step_metrics(HOMOGENEOUS)
    assert m["rise_time_s"] < PUBLISHED_RISE_S / 10
    assert m["force_min_kg"] < 4.9 or m["force_max_kg"] > 5.5  # the load-wire mode rings


@pytest.mark.parametrize("controller, sse_pct", [("lqr", 10.0), ("h2", 4.0)])
def test_calibrated_step_meets_the_published_figures(controller, sse_pct):
    m = cb.step_metrics(PAPER, controller)  # noise on, seed 0
    assert m["rise_time_s"] == pytest.approx(PUBLISHED_RISE_S, rel=0.2)
    assert 4.9 <= m["force_min_kg"] and m["force_max_kg"] <= 5.5  # Fig. 4: 5.0-5.4 kg
    assert m["peak_voltage_V"] == pytest.approx(30.0)  # saturated at motion start
    assert 12.0 <= m["hold_voltage_V"] <= 18.0  # "around 15 V"
    assert abs(m["steady_state_error_pct"]) <= sse_pct
    assert m["estimation_error_std_mm"] < 1e-4


def test_bisection_reproduces_the_stored_extra_capacity(fits):
    base = cb.calibration_base({k: cb._round_sig(v) for k, v in cb.fitted_shape(fits).items()})
    f, m = cb.calibrate_extra_heat_capacity(base, tol=0.02)
    assert f == pytest.approx(PAPER.spread.extra_heat_capacity_fraction, abs=0.03)
    assert m["rise_time_s"] == pytest.approx(PUBLISHED_RISE_S, rel=0.02)


def test_bisection_refuses_an_unbracketed_target():
    from smabundle.errors import ParameterError

    with pytest.raises(ParameterError, match="not bracketed"):
        cb.calibrate_extra_heat_capacity(HOMOGENEOUS, target_s=5.0, hi=0.5)


def test_candidates_name_their_source():
    assert all(c.source for c in cb.CANDIDATES)
    names = [c.name for c in cb.CANDIDATES]
    assert len(set(names)) == len(names)
    assert dataclasses.is_dataclass(cb.CANDIDATES[0])


@pytest.mark.parametrize("spread_seed", [1, 2, 3])
def test_rise_time_holds_for_other_spread_draws(spread_seed):
    """The step figures do not hang on the stored draw of the spread (spread.seed = 0)."""
    m = cb.step_metrics(cb.apply_overrides(PAPER, {"spread": {"seed": spread_seed}}))
    assert m["rise_time_s"] == pytest.approx(PUBLISHED_RISE_S, rel=0.2)
    assert 4.9 <= m["force_min_kg"] and m["force_max_kg"] <= 5.5
    assert 12.0 <= m["hold_voltage_V"] <= 18.0
