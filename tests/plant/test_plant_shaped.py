"""Shaped transformation branches (toe and tail): knots, minor-loop rule, the exact
enthalpy step, and the linear limit (docs/model.md, section 3)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from smabundle.params import HOMOGENEOUS, PAPER
from smabundle.plant.phase import (
    branch_fraction,
    branch_temperature_C,
    fraction_cooling,
    fraction_heating,
    fraction_update,
    fraction_update_shaped,
)
from smabundle.plant.thermal import enthalpy_J, thermal_step, thermal_step_shaped

W = HOMOGENEOUS.wire
C_S = W.mass_kg * W.specific_heat_J_per_kgK
Q_L = W.mass_kg * (W.specific_heat_transforming_J_per_kgK - W.specific_heat_J_per_kgK) * 10.0
G = HOMOGENEOUS.thermal.heat_transfer_W_per_m2K * W.surface_m2
AMB = 20.0
AS, AF, MS, MF = 68.0, 78.0, 52.0, 42.0
SHAPE = (29.0, 0.218, 38.3, 0.143)  # PAPER's fitted toe/tail (K, fraction, K, fraction)


def test_paper_stores_the_fitted_shape():
    w = PAPER.wire
    assert (w.branch_toe_width_K, w.branch_toe_fraction, w.branch_tail_width_K,
            w.branch_tail_fraction) == SHAPE


def test_knots_and_inverse():
    # heating: (As - toe, 0), (As, toe_f), (Af, 1 - tail_f), (Af + tail, 1)
    assert branch_fraction(AS - 29.0, AS, AF, *SHAPE) == 0.0
    assert branch_fraction(AS, AS, AF, *SHAPE) == pytest.approx(0.218)
    assert branch_fraction(AS - 14.5, AS, AF, *SHAPE) == pytest.approx(0.109)
    assert branch_fraction(AF, AS, AF, *SHAPE) == pytest.approx(0.857)
    assert branch_fraction(AF + 38.3, AS, AF, *SHAPE) == 1.0
    for xi in np.linspace(0.0, 1.0, 41):
        T = branch_temperature_C(xi, AS, AF, *SHAPE)
        assert branch_fraction(T, AS, AF, *SHAPE) == pytest.approx(xi, abs=1e-12)


@given(T=st.floats(0.0, 160.0))
def test_zero_shape_is_the_linear_branch(T):
    z = (0.0, 0.0, 0.0, 0.0)
    assert branch_fraction(T, AS, AF, *z) == fraction_heating(T, AS, AF)
    assert branch_fraction(T, MF, MS, *z) == fraction_cooling(T, MS, MF)


@given(xi=st.floats(0.0, 1.0), T=st.floats(0.0, 160.0))
def test_minor_loop_rule_stays_between_the_shaped_branches(xi, T):
    new = fraction_update_shaped(xi, T, AS, AF, MS, MF, *SHAPE)
    assert branch_fraction(T, AS, AF, *SHAPE) <= new <= branch_fraction(T, MF, MS, *SHAPE)


@given(T=st.floats(15.0, 140.0), xi=st.floats(0.0, 1.0), P=st.floats(0.0, 3.0))
def test_zero_shape_step_is_bit_identical(T, xi, P):
    xi = fraction_update(xi, T, AS, AF, MS, MF)  # a consistent state
    a = thermal_step(T, xi, P, G, C_S, Q_L, AMB, AS, AF, MS, MF, 1e-4)
    b = thermal_step_shaped(T, xi, P, G, C_S, Q_L, AMB, AS, AF, MS, MF, 1e-4, 0.0, 0.0, 0.0, 0.0)
    assert a == b


@given(T=st.floats(15.0, 140.0), xi=st.floats(0.0, 1.0), P=st.floats(0.0, 3.0),
       dt=st.sampled_from([1e-4, 1e-3, 0.05]))
def test_shaped_step_is_exact(T, xi, P, dt):
    """One step: the enthalpy balance of Eq. (2) closes to rounding and the new fraction is
    the minor-loop rule at the new temperature (the piecewise-linear map solved exactly)."""
    xi = fraction_update_shaped(xi, T, AS, AF, MS, MF, *SHAPE)
    T1, xi1 = thermal_step_shaped(T, xi, P, G, C_S, Q_L, AMB, AS, AF, MS, MF, dt, *SHAPE)
    de = enthalpy_J(T1, xi1, C_S, Q_L) - enthalpy_J(T, xi, C_S, Q_L)
    assert de == pytest.approx(dt * (P - G * (T1 - AMB)), abs=1e-12)
    assert xi1 == pytest.approx(fraction_update_shaped(xi, T1, AS, AF, MS, MF, *SHAPE), abs=1e-9)


def test_toe_effective_capacity_closed_form():
    """On the toe segment the wire is a first-order system with capacity
    C_s + Q_L toe_f / toe_K: backward Euler gives T_n - T_ss = (T_0 - T_ss) r**n,
    r = C / (C + dt G), exactly (closed form of the linear recursion)."""
    toe_K, toe_f = SHAPE[0], SHAPE[1]
    cap = C_S + Q_L * toe_f / toe_K
    P, dt, n = 0.45, 1e-3, 300
    T_ss = AMB + P / G
    T0 = AS - toe_K + 2.0
    xi0 = branch_fraction(T0, AS, AF, *SHAPE)
    T, xi = T0, xi0
    for _ in range(n):
        T, xi = thermal_step_shaped(T, xi, P, G, C_S, Q_L, AMB, AS, AF, MS, MF, dt, *SHAPE)
    assert T < AS  # still on the toe
    r = cap / (cap + dt * G)
    assert T - T_ss == pytest.approx((T0 - T_ss) * r**n, rel=1e-10)


def test_energy_closes_over_a_cycle_with_reversals():
    dt = 1e-4
    segments = [(1.2, 1.5), (0.0, 0.5), (1.2, 0.6), (0.0, 2.0), (2.0, 3.0), (0.0, 10.0)]
    T, xi = AMB, branch_fraction(AMB, MF, MS, *SHAPE)
    e0, supplied = enthalpy_J(T, xi, C_S, Q_L), 0.0
    xs = []
    for p, d in segments:
        for _ in range(int(round(d / dt))):
            T, xi = thermal_step_shaped(T, xi, p, G, C_S, Q_L, AMB, AS, AF, MS, MF, dt, *SHAPE)
            supplied += dt * (p - G * (T - AMB))
            xs.append(xi)
    assert max(xs) > 0.9 and min(xs[len(xs) // 2:]) < 0.1  # through the tail and back to the toe
    assert enthalpy_J(T, xi, C_S, Q_L) - e0 == pytest.approx(supplied, abs=1e-9)
