"""The paper's gains (Section 6) from the 'paper' calibration, and the Table 1 reading."""

import math
from dataclasses import replace

import numpy as np
import pytest

from smabundle.design import dlqr, h2, kalman
from smabundle.design.calibration import (
    PAPER_CALIBRATION,
    PUBLISHED_GAINS,
    TABLE1_CALIBRATION,
    ControllerDesign,
    closed_loop,
    controller_design,
    derive_paper_calibration,
    discrete_model,
    generalized_plant,
)
from smabundle.errors import DesignError
from smabundle.params import PAPER

# Lee & Mavroidis (2002), Section 6
K_LQR, L_LQR = 18.01356, 1.110429
K_H2, L_H2 = 18.65029, 1.109502


@pytest.fixture(scope="module")
def lqr():
    return controller_design("lqr", "paper")


@pytest.fixture(scope="module")
def h2d():
    return controller_design("h2", "paper")


def test_published_gains_table():
    assert PUBLISHED_GAINS == {"lqr": {"K": K_LQR, "L": L_LQR}, "h2": {"K": K_H2, "L": L_H2}}


def test_paper_lqr_gains(lqr):
    assert lqr.K[0, 0] == pytest.approx(K_LQR, rel=1e-6)
    assert lqr.L[0, 0] == pytest.approx(L_LQR, rel=1e-6)


def test_paper_h2_gains(h2d):
    assert h2d.K[0, 0] == pytest.approx(K_H2, rel=1e-4)
    # the printed H2 L is the predictor form of the estimator ...
    assert h2d.L_predictor[0, 0] == pytest.approx(L_H2, rel=1e-6)
    # ... and Ad times the filter-form gain that Eq. (16) uses
    assert h2d.L_predictor[0, 0] == pytest.approx(h2d.Ad[0, 0] * h2d.L[0, 0], rel=1e-12)
    printed = controller_design("h2", "paper", h2_estimator="predictor")
    assert printed.L[0, 0] == pytest.approx(L_H2, rel=1e-6)


def test_paper_gains_from_the_design_functions_directly():
    """The same numbers from dlqr / kalman / h2 on the calibration's discrete model."""
    _, dm = discrete_model("paper")
    C = dm.Cd[0, 0]
    lq = dlqr(dm.Ad, dm.Bd, 50.0 * C * C, 0.1)  # Q on y: Q_K = C' Q C (Eq. 21)
    kf = kalman(dm.Ad, dm.Cd, 50_000.0, 0.01)  # process 50 000, measurement 0.01 (swapped)
    assert lq.K[0, 0] == pytest.approx(K_LQR, rel=1e-6)
    assert kf.L_filter[0, 0] == pytest.approx(L_LQR, rel=1e-6)
    assert kf.L_predictor[0, 0] == pytest.approx(L_H2, rel=1e-6)
    plant = generalized_plant(dm.Ad, dm.Bd, dm.Cd, dm.Dd, PAPER_CALIBRATION)
    assert h2(plant, estimator="predictor").L[0, 0] == pytest.approx(L_H2, rel=1e-6)
    assert h2(plant).K[0, 0] == pytest.approx(K_H2, rel=1e-4)


def test_derivation_reproduces_the_stored_calibration():
    cal = derive_paper_calibration()
    for name in ("h_W_per_m2K", "resistance_ohm", "output_gain_mm_per_K", "h2_state_weight"):
        assert getattr(cal, name) == pytest.approx(getattr(PAPER_CALIBRATION, name), rel=1e-9), name


def test_paper_parameters_lie_in_table1_ranges():
    cal = PAPER_CALIBRATION
    assert 80.0 <= cal.h_W_per_m2K <= 110.0  # Table 1: h = 80-110 W/(m^2 K)
    assert 10.0 <= cal.resistance_ohm <= 13.0  # Section 4: bundle 10-13 ohm
    w, b = PAPER.wire, PAPER.bundle
    # the bundle resistance as a resistivity: 6 in series, 8 in parallel
    rho_e = cal.resistance_ohm * b.sets_in_parallel / b.wires_in_series * w.cross_section_m2 / w.length_m
    assert 80e-8 <= rho_e <= 89e-8  # Table 1
    assert cal.heat_capacity == "transforming"


def test_paper_model_is_the_linear_model_of_eq37(lqr):
    """B = Ka^2 / (rho c Vv R), A = -h Aa / (rho c Vv), ZOH at 5 ms, from smabundle.linear."""
    cal = PAPER_CALIBRATION
    w = PAPER.wire
    n = PAPER.bundle.wire_count
    Vv = n * math.pi * w.diameter_m**2 / 4 * w.length_m
    Aa = n * math.pi * w.diameter_m * w.length_m
    mc = w.density_kg_per_m3 * 2695.0 * Vv
    a = -cal.h_W_per_m2K * Aa / mc
    b = 10.0**2 / (mc * cal.resistance_ohm)
    Ts = 0.005
    assert lqr.Ts_s == Ts
    assert lqr.Ad[0, 0] == pytest.approx(math.exp(a * Ts), rel=1e-13)
    assert lqr.Bd[0, 0] == pytest.approx(b * math.expm1(a * Ts) / a, rel=1e-12)
    assert lqr.Cd[0, 0] == cal.output_gain_mm_per_K
    assert lqr.Ad[0, 0] == pytest.approx(L_H2 / L_LQR, rel=1e-12)
    assert lqr.model.B[0, 0] == pytest.approx(2.14, rel=1e-3)  # B ~ 2 K/(s V^2)


def test_table1_gains_from_the_scalar_closed_form():
    """Table 1 literally: C = L0 H / (Af - As) = 1.525 mm/K, the configuration's h, R from the resistivity."""
    d = controller_design("lqr", "table1")
    w = PAPER.wire
    C = w.length_m * w.max_transformation_strain / (w.austenite_finish_C - w.austenite_start_C) * 1e3
    assert C == pytest.approx(1.525, rel=1e-12)
    n = PAPER.bundle.wire_count
    Vv = n * math.pi * w.diameter_m**2 / 4 * w.length_m
    Aa = n * math.pi * w.diameter_m * w.length_m
    mc = w.density_kg_per_m3 * 2695.0 * Vv
    R = w.resistivity_ohm_m * w.length_m / (math.pi * w.diameter_m**2 / 4) * 6 / 8
    h = PAPER.thermal.heat_transfer_W_per_m2K
    a_c = -h * Aa / mc
    ad = math.exp(a_c * 0.005)
    bd = 100.0 / (mc * R) * math.expm1(a_c * 0.005) / a_c
    q, r = 50.0 * C * C, 0.1
    c1 = r * (1 - ad**2) - q * bd**2  # scalar DARE: bd^2 X^2 + c1 X - q r = 0
    X = (-c1 + math.sqrt(c1**2 + 4 * bd**2 * q * r)) / (2 * bd**2)
    assert d.K[0, 0] == pytest.approx(ad * bd * X / (bd**2 * X + r), rel=1e-10)
    Wp, Vm = 50_000.0, 0.01
    c2 = Vm * (1 - ad**2) - Wp * C**2  # scalar filter DARE
    P = (-c2 + math.sqrt(c2**2 + 4 * C**2 * Wp * Vm)) / (2 * C**2)
    assert d.L[0, 0] == pytest.approx(P * C / (C**2 * P + Vm), rel=1e-10)
    # and it is far from the printed gains: Table 1 alone does not give them
    assert abs(d.K[0, 0] / K_LQR - 1) > 0.3 and abs(d.L[0, 0] / L_LQR - 1) > 0.3


def test_printed_covariances_give_a_tiny_L():
    """Read as printed (process 0.01, measurement 50 000) the Kalman gain is ~1e-4, not 1.11."""
    cal = replace(PAPER_CALIBRATION, process_noise=0.01, measurement_noise=50_000.0)
    d = controller_design("lqr", cal)
    assert d.L[0, 0] < 1e-3


def test_servo_feedforward_holds_the_paper_voltage(lqr):
    """Eq. (18) for a 1 mm step: the paper reports ~15 V to hold (Section 6)."""
    y_d = 1.0 + lqr.output_offset_mm  # Eq. (41): y_d = y_od + C T'
    x_ss, u_ss = lqr.servo(y_d)
    np.testing.assert_allclose(lqr.Ad @ x_ss + lqr.Bd @ u_ss, x_ss, rtol=1e-12)  # Eq. (17)
    np.testing.assert_allclose(lqr.Cd @ x_ss, [y_d], rtol=1e-12)
    volts = lqr.amplifier_gain * math.sqrt(u_ss[0])
    assert volts == pytest.approx(15.0, abs=1.0)
    assert volts < lqr.voltage_limit_V


def test_controller_design_object(lqr, h2d):
    for d in (lqr, h2d):
        assert isinstance(d, ControllerDesign)
        for name in ("Ad", "Bd", "Cd", "Dd", "K", "L", "x_ss_per_mm", "u_ss_per_mm"):
            arr = getattr(d, name)
            assert arr.ndim == 2 and not arr.flags.writeable, name
        assert d.K.shape == (1, 1) and d.L.shape == (1, 1)
        assert d.T_prime_C == 25.0 and d.amplifier_gain == 10.0 and d.voltage_limit_V == 30.0
        assert np.all(np.abs(d.controller_poles) < 1) and np.all(np.abs(d.estimator_poles) < 1)
        np.testing.assert_allclose(d.controller_poles, np.linalg.eigvals(d.Ad - d.Bd @ d.K))
        x1, u1 = d.servo(1.0)
        np.testing.assert_allclose(x1, d.x_ss_per_mm[:, 0])
        np.testing.assert_allclose(u1, d.u_ss_per_mm[:, 0])
    assert h2d.weights["h2_state_weight"] == PAPER_CALIBRATION.h2_state_weight


def test_h2_design_is_optimal_in_its_own_plant(lqr, h2d):
    """In the H2 plant (with the x' weight) the LQR gain gives a larger closed-loop norm."""
    plant = generalized_plant(h2d.Ad, h2d.Bd, h2d.Cd, h2d.Dd, PAPER_CALIBRATION)
    from smabundle.design import h2_norm

    assert h2_norm(*closed_loop(plant, lqr.K, lqr.L, "improved")) > h2d.h2_norm


def test_table1_calibration_uses_the_configuration():
    assert TABLE1_CALIBRATION.h_W_per_m2K is None and TABLE1_CALIBRATION.output_gain_mm_per_K is None
    from smabundle.params import resolve_config

    cfg = resolve_config(sets=["thermal.heat_transfer_W_per_m2K=90"])
    assert controller_design("lqr", "table1", cfg).model.heat_transfer_W_per_m2K == 90.0


def test_named_errors():
    with pytest.raises(DesignError, match="method='pid' must be one of 'lqr', 'h2'"):
        controller_design("pid")
    with pytest.raises(DesignError, match="calibration='matlab' must be one of 'paper', 'table1'"):
        controller_design("lqr", "matlab")
    with pytest.raises(DesignError, match="h2_estimator='x' must be 'improved' or 'predictor'"):
        controller_design("h2", h2_estimator="x")
    d = controller_design("lqr")
    with pytest.raises(DesignError, match=r"y_d_mm=\[1.0, 2.0\] must be 1 finite value"):
        d.servo([1.0, 2.0])


def test_the_rejected_readings_of_docs_reproduction():
    """docs/reproduction.md, readings 1-3: the alternatives miss the gains or leave Table 1."""
    from scipy.optimize import brentq

    from smabundle.design import dlqr_output
    from smabundle.linear import design_model, discretize

    cal = PAPER_CALIBRATION

    def K_of(R, input_gain):
        m = design_model(PAPER, output_gain_mm_per_K=cal.output_gain_mm_per_K,
                         h_W_per_m2K=cal.h_W_per_m2K, resistance_ohm=R, input_gain=input_gain)
        dm = discretize(m, 0.005)
        return dlqr_output(dm.Ad, dm.Bd, dm.Cd, dm.Dd, 50.0, 0.1).K[0, 0] - K_LQR

    # 1. B with Ka (not Ka^2): the printed K needs R = 1.04 or 28.9 ohm, outside 10-13
    lo, hi = brentq(K_of, 0.5, 5.0, args=(10.0,)), brentq(K_of, 13.0, 100.0, args=(10.0,))
    assert lo == pytest.approx(1.039, abs=1e-3) and hi == pytest.approx(28.88, abs=1e-2)
    # ... while with Ka^2 the in-range root is the stored R
    assert brentq(K_of, 5.0, 30.0, args=(100.0,)) == pytest.approx(cal.resistance_ohm, rel=1e-9)
    # 2. c = 235: the same Ad needs h = 108.9 * 235 / 2695 = 9.5, below Table 1's 80
    assert cal.h_W_per_m2K * 235.0 / 2695.0 == pytest.approx(9.494, abs=1e-3)
    # 3. Q = 50 on the state instead of the output
    _, dm = discrete_model("paper")
    assert dlqr(dm.Ad, dm.Bd, 50.0, 0.1).K[0, 0] == pytest.approx(19.775, abs=1e-3)


def test_calibration_validation():
    with pytest.raises(DesignError, match="calibration 'x': input_weight=0.0 must be a positive number"):
        replace(PAPER_CALIBRATION, name="x", input_weight=0.0)
    with pytest.raises(DesignError, match="resistance_ohm=-1.0 must be a positive number or None"):
        replace(PAPER_CALIBRATION, resistance_ohm=-1.0)
    with pytest.raises(DesignError, match="heat_capacity='latent' must be 'transforming' or 'single'"):
        replace(PAPER_CALIBRATION, heat_capacity="latent")
