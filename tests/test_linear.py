"""The design model of Eq. (37)-(41) and its ZOH discretization."""

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from smabundle.errors import ParameterError
from smabundle.linear import LinearModel, design_model, discretize
from smabundle.params import HOMOGENEOUS, PAPER, resolve_config

W = PAPER.wire


def test_continuous_matrices_closed_forms():
    """Table 1 literally (h = 100 W/(m^2 K)): the closed forms of Eq. (37)-(39)."""
    m = design_model(HOMOGENEOUS)
    # A = -h Aa/(rho c Vv) = -4 h/(rho c d) for a cylinder (ends neglected)
    assert m.A[0, 0] == pytest.approx(-4 * 100.0 / (6450 * 2695 * 150e-6), rel=1e-12)
    mass_total = 6450 * 48 * math.pi * (75e-6) ** 2 * 0.305
    R = HOMOGENEOUS.bundle_resistance_ohm
    # u = command^2, bundle voltage = Ka * command: B = Ka^2 / (rho c Vv R)
    assert m.B[0, 0] == pytest.approx(10.0**2 / (mass_total * 2695 * R), rel=1e-12)
    assert m.C[0, 0] == pytest.approx(1.525, rel=1e-12)  # L0 H/(Af - As) in mm/K, Eq. (39)
    assert m.D.shape == (1, 1) and m.D[0, 0] == 0.0
    assert m.T_prime_C == 25.0  # Eq. (42)
    assert m.output_offset_mm == pytest.approx(1.525 * 25.0)
    assert m.time_constant_s == pytest.approx(6450 * 2695 * 150e-6 / 400.0, rel=1e-12)


def test_model_matches_the_plant_steady_state_single_phase():
    """Below As the homogeneous nonlinear plant (linear branches, no extra heat capacity)
    is exactly the single-phase linear model."""
    from smabundle.sim.integrate import simulate_openloop

    cfg = HOMOGENEOUS
    m = design_model(cfg, heat_capacity="single")
    command_V = 0.8  # 8 V on the bundle
    x_ss = -m.B[0, 0] * command_V**2 / m.A[0, 0]
    r = simulate_openloop(cfg, command_V * cfg.rig.amplifier_gain, 15.0)
    assert r.temperature_C[-1] - cfg.thermal.ambient_C == pytest.approx(x_ss, rel=1e-9)


def test_options_and_the_papers_printed_B():
    m = design_model(PAPER, heat_capacity="single", h_W_per_m2K=80.0, resistance_ohm=12.0,
                     output_gain_mm_per_K=1.0, T_prime_C=20.0)
    assert m.specific_heat_J_per_kgK == 235.0 and m.resistance_ohm == 12.0
    assert m.A[0, 0] == pytest.approx(-4 * 80.0 / (6450 * 235 * 150e-6), rel=1e-12)
    assert m.C[0, 0] == 1.0 and m.T_prime_C == 20.0
    printed = design_model(PAPER, input_gain=PAPER.rig.amplifier_gain)  # B = Ka/(rho c Vv R)
    assert printed.B[0, 0] == pytest.approx(design_model(PAPER).B[0, 0] / 10.0, rel=1e-12)
    cfg = resolve_config(sets=["thermal.heat_transfer_W_per_m2K=80"])
    assert design_model(cfg).heat_transfer_W_per_m2K == 80.0


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"heat_capacity": "latent"}, "heat_capacity='latent' must be 'transforming' or 'single'"),
        ({"h_W_per_m2K": 0.0}, "h_W_per_m2K=0.0 must be a positive"),
        ({"resistance_ohm": -3.0}, "resistance_ohm=-3.0"),
        ({"output_gain_mm_per_K": math.nan}, "output_gain_mm_per_K=nan"),
        ({"T_prime_C": math.inf}, "T_prime_C=inf"),
    ],
)
def test_design_model_refusals(kwargs, words):
    with pytest.raises(ParameterError) as info:
        design_model(PAPER, **kwargs)
    assert words in str(info.value)


@pytest.mark.parametrize("heat_capacity", ["transforming", "single"])
@pytest.mark.parametrize("ts", [0.005, 0.05, 1.0])
def test_zoh_against_cont2discrete_and_closed_form(heat_capacity, ts):
    m = design_model(PAPER, heat_capacity=heat_capacity)
    d = discretize(m, ts)
    Ad, Bd, Cd, Dd, dt = cont2discrete((m.A, m.B, m.C, m.D), ts, method="zoh")
    np.testing.assert_allclose(d.Ad, Ad, rtol=1e-13)
    np.testing.assert_allclose(d.Bd, Bd, rtol=1e-12)
    np.testing.assert_allclose(d.Cd, Cd, rtol=0)
    np.testing.assert_allclose(d.Dd, Dd, atol=0)
    a, b = m.A[0, 0], m.B[0, 0]
    assert d.Ad[0, 0] == pytest.approx(math.exp(a * ts), rel=1e-13)
    assert d.Bd[0, 0] == pytest.approx(b / a * (math.exp(a * ts) - 1), rel=1e-12)
    assert d.Ts_s == ts


def test_zoh_keeps_the_step_response():
    m = design_model(PAPER)
    d = discretize(m, 0.005)
    x = 0.0
    for _ in range(400):
        x = d.Ad[0, 0] * x + d.Bd[0, 0] * 1.0
    a, b = m.A[0, 0], m.B[0, 0]
    assert x == pytest.approx(-b / a * (1 - math.exp(a * 2.0)), rel=1e-11)


def test_zoh_multivariable_against_cont2discrete():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    D = np.zeros((1, 1))
    m = LinearModel(A=A, B=B, C=C, D=D, T_prime_C=0.0, heat_transfer_W_per_m2K=1.0,
                    resistance_ohm=1.0, specific_heat_J_per_kgK=1.0, heat_capacity_J_per_K=1.0,
                    conductance_W_per_K=1.0, input_gain=1.0, amplifier_gain=1.0,
                    output_gain_mm_per_K=1.0, ambient_C=0.0)
    d = discretize(m, 0.1)
    Ad, Bd, *_ = cont2discrete((A, B, C, D), 0.1, method="zoh")
    np.testing.assert_allclose(d.Ad, Ad, rtol=1e-13)
    np.testing.assert_allclose(d.Bd, Bd, rtol=1e-12)


@pytest.mark.parametrize("ts", [0.0, -0.005, math.nan, "0.005"])
def test_discretize_refuses_bad_period(ts):
    with pytest.raises(ParameterError, match="Ts_s="):
        discretize(design_model(PAPER), ts)
