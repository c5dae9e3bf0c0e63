"""Heat balance, Eq. (2), in enthalpy form: energy closes, single-phase closed forms."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from smabundle.params import HOMOGENEOUS, resolve_config
from smabundle.plant import Plant, pack, rest_state, run_substeps
from smabundle.plant.bundle import (
    G_AF,
    G_AS,
    G_CONDUCTANCE,
    G_HEAT_CAPACITY,
    G_LATENT,
    G_MF,
    G_MS,
    G_RESISTANCE,
    bundle_power_W,
)
from smabundle.plant.phase import fraction_update
from smabundle.plant.thermal import enthalpy_J, thermal_step

W = HOMOGENEOUS.wire
MASS = W.mass_kg
C_S = MASS * W.specific_heat_J_per_kgK
Q_L = MASS * (W.specific_heat_transforming_J_per_kgK - W.specific_heat_J_per_kgK) * 10.0
G = HOMOGENEOUS.thermal.heat_transfer_W_per_m2K * W.surface_m2
AMB = 25.0
TEMPS = (68.0, 78.0, 52.0, 42.0)


def _run_profile(powers_W, dt_s):
    """Integrate one wire over a power profile; return the energy books."""
    T, xi = AMB, 0.0
    e0 = enthalpy_J(T, xi, C_S, Q_L)
    supplied = 0.0
    path = []
    for p in powers_W:
        T, xi = thermal_step(T, xi, p, G, C_S, Q_L, AMB, *TEMPS, dt_s)
        supplied += dt_s * (p - G * (T - AMB))  # Eq. (2) right-hand side, backward Euler
        path.append((T, xi))
    return e0, enthalpy_J(T, xi, C_S, Q_L), supplied, np.array(path)


def test_energy_closes_over_cycle_with_reversals_inside_band():
    dt = 1e-4
    # heat into the band, cool a little (reversal at xi ~0.4), heat again (reversal inside
    # the minor loop), cool further, heat past Af, then cool to ambient
    segments = [(1.2, 0.9), (0.0, 0.4), (1.2, 0.3), (0.0, 1.5), (1.7, 2.0), (0.0, 8.0)]
    powers = np.concatenate([np.full(int(round(d / dt)), p) for p, d in segments])
    e0, e1, supplied, path = _run_profile(powers, dt)
    xi = path[:, 1]
    dxi = np.diff(xi)
    # the profile does reverse inside the band
    assert np.any((dxi[:-1] > 0) & (dxi[1:] <= 0) & (xi[1:-1] > 0.05) & (xi[1:-1] < 0.95))
    assert xi.max() == 1.0
    # closes to rounding (131 000 steps): 1e-9 of the energy put in (4.8 J)
    assert abs((e1 - e0) - supplied) <= 1e-9 * np.sum(np.abs(powers)) * dt
    # the fraction never jumps and stays in [0, 1]
    assert np.all((xi >= 0) & (xi <= 1))
    assert np.max(np.abs(dxi)) < 0.01


@given(
    T0=st.floats(20.0, 120.0),
    xi0=st.floats(0.0, 1.0),
    p=st.floats(0.0, 3.0),
    dt=st.floats(1e-5, 0.5),
)
def test_one_step_closes_energy_and_follows_the_hysteresis_rule(T0, xi0, p, dt):
    # start from a state the hysteresis allows
    xi0 = fraction_update(xi0, T0, *TEMPS)
    T1, xi1 = thermal_step(T0, xi0, p, G, C_S, Q_L, AMB, *TEMPS, dt)
    lhs = enthalpy_J(T1, xi1, C_S, Q_L) - enthalpy_J(T0, xi0, C_S, Q_L)
    rhs = dt * (p - G * (T1 - AMB))
    assert lhs == pytest.approx(rhs, abs=1e-12 * (C_S * 200 + Q_L))
    assert xi1 == pytest.approx(fraction_update(xi0, T1, *TEMPS), abs=1e-12)


def test_plain_python_matches_compiled():
    args = (70.0, 0.2, 1.1, G, C_S, Q_L, AMB, *TEMPS, 1e-3)
    assert thermal_step.py_func(*args) == pytest.approx(thermal_step(*args), rel=1e-13)


def test_effective_capacity_is_2695_on_the_heating_branch():
    # adiabatic, powered, inside the band: dT/dt = P / (m c_tr), Table 1
    p, dt = 0.5, 1e-3
    T1, xi1 = thermal_step(70.0, 0.2, p, 0.0, C_S, Q_L, AMB, *TEMPS, dt)
    assert (T1 - 70.0) / dt == pytest.approx(p / (MASS * 2695.0), rel=1e-9)
    assert xi1 == pytest.approx((T1 - 68.0) / 10.0, rel=1e-12)


def test_single_phase_steady_temperature_and_time_constant():
    """Below As: T_ss = T_inf + V^2 / (R h A_total), tau = rho c V / (h A)."""
    config = HOMOGENEOUS
    V = 8.0
    R = config.bundle_resistance_ohm
    hA = config.thermal.heat_transfer_W_per_m2K * config.surface_area_total_m2
    dT_ss = V**2 / (R * hA)
    assert AMB + dT_ss < W.austenite_start_C  # stays single phase
    tau = W.density_kg_per_m3 * W.specific_heat_J_per_kgK * W.volume_m3 / (
        config.thermal.heat_transfer_W_per_m2K * W.surface_m2
    )
    packed = pack(config)
    T, xi, mech = rest_state(packed)
    dt = config.sim.substep_s
    n_tau = int(round(tau / dt))
    run_substeps(T, xi, mech, V, packed.groups, packed.body, dt, n_tau)
    # backward Euler: error O(dt / tau) ~ 2e-4 relative
    assert T[0] - AMB == pytest.approx(dT_ss * (1 - math.exp(-1.0)), rel=5e-4)
    run_substeps(T, xi, mech, V, packed.groups, packed.body, dt, 40 * n_tau)
    assert T[0] - AMB == pytest.approx(dT_ss, rel=1e-9)
    assert xi[0] == 0.0


def test_bundle_energy_closes_with_stress_shift_and_spread():
    config = resolve_config(
        base=HOMOGENEOUS, sets=[
            "spread.groups=3",
            "spread.transformation_temp_std_K=2",
            "spread.resistance_rel_std=0.05",
            "spread.heat_transfer_rel_std=0.1",
            "spread.extra_heat_capacity_fraction=0.3",
            "spread.extra_heat_capacity_rel_std=0.2",
            "wire.cc_slope_austenite_Pa_per_K=7e6",
            "wire.cc_slope_martensite_Pa_per_K=7e6",
        ]
    )
    plant = Plant(config)
    g = plant.packed.groups
    counts = g[:, 0]

    def energy():
        return float(np.sum(counts * (g[:, G_HEAT_CAPACITY] * plant.temperature_C + g[:, G_LATENT] * plant.fraction)))

    e0 = energy()
    supplied = 0.0
    dt = plant.dt_s
    for volts, seconds in ((30.0, 0.6), (0.0, 0.3), (22.0, 0.5), (0.0, 2.0)):
        for _ in range(int(round(seconds / dt))):
            plant.advance(volts, dt)
            supplied += dt * (
                bundle_power_W(volts, g, plant.packed.body)
                - float(np.sum(counts * g[:, G_CONDUCTANCE] * (plant.temperature_C - plant.packed.body[10])))
            )
    assert energy() - e0 == pytest.approx(supplied, rel=1e-10)
    assert g[0, G_RESISTANCE] != g[1, G_RESISTANCE]
    assert g[0, G_AS] - g[1, G_AS] == pytest.approx(g[0, G_MF] - g[1, G_MF])
    assert np.all(g[:, G_AF] - g[:, G_AS] == pytest.approx(10.0))
    assert np.all(g[:, G_MS] - g[:, G_MF] == pytest.approx(10.0))
