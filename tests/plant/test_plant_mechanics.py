"""Mechanics, Eq. (13), (30)-(36): rest equilibrium Eq. (35), stroke, load mode, integrator."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smabundle.params import HOMOGENEOUS, resolve_config
from smabundle.plant import Plant, bundle_substep, pack
from smabundle.plant.bundle import B_REST_STRAIN
from smabundle.plant.mechanics import load_step, wire_force_N

W = HOMOGENEOUS.wire
A1 = W.cross_section_m2
A_PRIME = 48 * A1  # Eq. (35)
MG = HOMOGENEOUS.load.mass_kg * HOMOGENEOUS.load.gravity_m_per_s2


def test_rest_equilibrium_eq35():
    packed = pack(HOMOGENEOUS)
    eps0_e = packed.body[B_REST_STRAIN] - W.max_transformation_strain  # martensite at 25 C
    assert eps0_e == pytest.approx(MG / (A_PRIME * W.youngs_martensite_Pa), rel=1e-12)
    plant = Plant(HOMOGENEOUS)
    o = plant.outputs()
    assert o.displacement_m == 0.0
    assert o.force_N == pytest.approx(MG, rel=1e-13)
    plant.advance(0.0, 2.0)
    o = plant.outputs()
    assert abs(o.displacement_m) < 1e-12
    assert o.force_N == pytest.approx(MG, rel=1e-12)


def test_full_transformation_stroke():
    """dx = L0 H + L0 m g / A' (1/E_M - 1/E_A), Eq. (33) with Eq. (35) at both ends."""
    plant = Plant(HOMOGENEOUS)
    plant.advance(30.0, 5.0)
    o = plant.outputs()
    assert o.austenite_fraction == 1.0
    L0, H = W.length_m, W.max_transformation_strain
    expected = L0 * H + L0 * MG / A_PRIME * (1 / W.youngs_martensite_Pa - 1 / W.youngs_austenite_Pa)
    assert o.displacement_m == pytest.approx(expected, rel=1e-7)
    assert expected * 1e3 == pytest.approx(15.644, abs=1e-3)


def _oscillation_frequency(fraction):
    """Free vibration (no damping) about the equilibrium at a fixed fraction."""
    body = pack(resolve_config(base=HOMOGENEOUS, sets=["load.damping_N_s_per_m=0"])).body
    L0, H = W.length_m, W.max_transformation_strain
    e = W.youngs_martensite_Pa + fraction * (W.youngs_austenite_Pa - W.youngs_martensite_Pa)
    x_eq = L0 * (body[B_REST_STRAIN] - H * (1 - fraction) - MG / (A_PRIME * e))
    x, v, dt = x_eq + 1e-5, 0.0, 1e-4
    crossings = []
    for k in range(20000):
        f = 48 * wire_force_N(x, fraction, body[B_REST_STRAIN], L0, H, A1,
                              W.youngs_austenite_Pa, W.youngs_martensite_Pa)
        x_new, v = load_step(x, v, f, HOMOGENEOUS.load.mass_kg, 9.81, 0.0, 0.0, dt)
        if (x - x_eq) < 0 <= (x_new - x_eq):
            crossings.append(k + (x_eq - x) / (x_new - x))
        x = x_new
    return (len(crossings) - 1) / ((crossings[-1] - crossings[0]) * dt)


@pytest.mark.parametrize("fraction", [0.0, 1.0])
def test_load_mode_frequency_sqrt_k_over_m(fraction):
    e = W.youngs_martensite_Pa + fraction * (W.youngs_austenite_Pa - W.youngs_martensite_Pa)
    k = A_PRIME * e / W.length_m
    f_expected = math.sqrt(k / HOMOGENEOUS.load.mass_kg) / (2 * math.pi)
    assert 19.0 < f_expected < 35.0  # the 20-35 Hz load-wire mode
    # symplectic Euler shifts the frequency by O((w dt)^2) ~ 1e-4
    assert _oscillation_frequency(fraction) == pytest.approx(f_expected, rel=5e-4)


def _reference_heating(config, t_end, T0, xi0, x0, v0, V):
    """solve_ivp on the smooth stretch: heating branch inside the band, wires taut."""
    w = config.wire
    body = pack(config).body
    m, c = config.load.mass_kg, config.load.damping_N_s_per_m
    hA = config.thermal.heat_transfer_W_per_m2K * w.surface_m2
    cs = w.mass_kg * w.specific_heat_J_per_kgK
    cap = w.mass_kg * w.specific_heat_transforming_J_per_kgK  # effective, heating branch
    p = (V / 6) ** 2 / w.resistance_ohm
    amb = config.thermal.ambient_C
    assert cs < cap

    def rhs(t, y):
        T, x, v = y
        xi = (T - w.austenite_start_C) / (w.austenite_finish_C - w.austenite_start_C)
        e = w.youngs_martensite_Pa + xi * (w.youngs_austenite_Pa - w.youngs_martensite_Pa)
        eps_e = body[B_REST_STRAIN] - x / w.length_m - w.max_transformation_strain * (1 - xi)
        force = 48 * w.cross_section_m2 * e * eps_e
        return [(p - hA * (T - amb)) / cap, v, (force - m * 9.81 - c * v) / m]

    sol = solve_ivp(rhs, (0, t_end), [T0, x0, v0], method="DOP853", rtol=1e-12, atol=1e-15)
    return sol.y[:, -1]


def _ours(config, t_end, dt, T0, xi0, x0, v0, V):
    packed = pack(config)
    T = np.array([T0])
    xi = np.array([xi0])
    mech = np.array([x0, v0])
    for _ in range(int(round(t_end / dt))):
        bundle_substep(T, xi, mech, V, packed.groups, packed.body, dt)
    return np.array([T[0], mech[0], mech[1]])


def test_integrator_against_solve_ivp_and_first_order_convergence():
    config = resolve_config(base=HOMOGENEOUS, sets=["load.damping_N_s_per_m=200"])
    T0, xi0, V, t_end = 70.0, 0.2, 24.0, 0.2
    # start on the heating branch at the static equilibrium of xi0
    body = pack(config).body
    e0 = W.youngs_martensite_Pa + xi0 * (W.youngs_austenite_Pa - W.youngs_martensite_Pa)
    x0 = W.length_m * (body[B_REST_STRAIN] - W.max_transformation_strain * (1 - xi0) - MG / (A_PRIME * e0))
    ref = _reference_heating(config, t_end, T0, xi0, x0, 0.0, V)
    assert ref[0] < W.austenite_finish_C  # still inside the band: the stretch is smooth
    errors = []
    for dt in (4e-4, 2e-4, 1e-4):
        ours = _ours(config, t_end, dt, T0, xi0, x0, 0.0, V)
        errors.append(np.abs(ours - ref) / np.array([1.0, 1e-3, 1e-2]))
    errors = np.array(errors)
    # at the 10 kHz substep: within 0.01 K, 1 um
    assert errors[-1, 0] < 1e-2 and errors[-1, 1] < 1e-3
    order = np.log2(errors[:-1, :2] / errors[1:, :2])
    assert np.all((order > 0.85) & (order < 1.2)), order


def test_tension_only():
    body = pack(HOMOGENEOUS).body
    slack = body[B_REST_STRAIN] * W.length_m + 1e-3  # load lifted above the wire length
    assert wire_force_N(slack, 0.0, body[B_REST_STRAIN], W.length_m, 0.05, A1, 75e9, 28e9) == 0.0


def test_coulomb_friction_sticks_and_slips():
    # net force 3 N below 5 N friction: the load sticks; above it, it slips with F - Fc
    m, dt = 4.99, 1e-4
    x, v = load_step(0.0, 0.0, m * 9.81 + 3.0, m, 9.81, 0.0, 5.0, dt)
    assert (x, v) == (0.0, 0.0)
    x, v = load_step(0.0, 0.0, m * 9.81 + 8.0, m, 9.81, 0.0, 5.0, dt)
    assert v == pytest.approx(dt * 3.0 / m, rel=1e-9)
    x, v = load_step(0.0, 0.0, m * 9.81 - 8.0, m, 9.81, 10.0, 5.0, dt)
    assert v == pytest.approx(-dt * 3.0 / (m + 10.0 * dt), rel=1e-9)
    plant = Plant(resolve_config(base=HOMOGENEOUS, sets=["load.coulomb_friction_N=2"]))
    plant.advance(30.0, 4.0)
    assert plant.outputs().displacement_m == pytest.approx(0.015644, abs=1e-4)
