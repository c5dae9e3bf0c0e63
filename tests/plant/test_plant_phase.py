"""Hysteresis with minor loops, Eq. (4)-(5): properties (hypothesis), as documented in
smabundle.plant.phase."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from smabundle.plant.phase import (
    fraction_cooling,
    fraction_heating,
    fraction_update,
    stress_shift_K,
)

AS, AF, MS, MF = 68.0, 78.0, 52.0, 42.0  # Table 1
temps = st.floats(0.0, 150.0)
fractions = st.floats(0.0, 1.0)


def test_major_branches_are_eq4_eq5():
    assert fraction_heating(73.0, AS, AF) == pytest.approx(0.5)
    assert fraction_heating(60.0, AS, AF) == 0.0 and fraction_heating(90.0, AS, AF) == 1.0
    assert fraction_cooling(47.0, MS, MF) == pytest.approx(0.5)
    assert fraction_cooling(60.0, MS, MF) == 1.0 and fraction_cooling(30.0, MS, MF) == 0.0


@given(xi=fractions, T=temps)
def test_bounds_between_the_major_branches(xi, T):
    new = fraction_update(xi, T, AS, AF, MS, MF)
    assert 0.0 <= new <= 1.0
    assert fraction_heating(T, AS, AF) <= new <= fraction_cooling(T, MS, MF)


@given(xi=fractions, T=temps, dT=st.floats(-5.0, 5.0), dxi=st.floats(-0.2, 0.2))
def test_continuous_no_jump_at_reversals(xi, T, dT, dxi):
    """Lipschitz in T (1/band) and in the previous fraction (1): a reversal never jumps."""
    a = fraction_update(xi, T, AS, AF, MS, MF)
    b = fraction_update(xi, T + dT, AS, AF, MS, MF)
    assert abs(a - b) <= abs(dT) / 10.0 + 1e-12
    xi2 = min(max(xi + dxi, 0.0), 1.0)
    c = fraction_update(xi2, T, AS, AF, MS, MF)
    assert abs(a - c) <= abs(xi2 - xi) + 1e-12


@given(
    start=st.floats(20.0, 120.0),
    xi0=fractions,
    steps=st.lists(st.floats(0.0, 3.0), min_size=1, max_size=40),
)
def test_monotone_branches(start, xi0, steps):
    """Heating never lowers the fraction, cooling never raises it."""
    xi = fraction_update(xi0, start, AS, AF, MS, MF)
    T = start
    for d in steps:
        T += d
        new = fraction_update(xi, T, AS, AF, MS, MF)
        assert new >= xi
        xi = new
    for d in steps:
        T -= d
        new = fraction_update(xi, T, AS, AF, MS, MF)
        assert new <= xi
        xi = new


@given(T_r=st.floats(AS, AF), drop=st.floats(0.0, 45.0), rise=st.floats(0.0, 90.0))
def test_return_point_behaviour(T_r, drop, rise):
    """Heat from martensite to T_r, cool to T_back, heat to T_up (see phase.py)."""
    T_back = T_r - drop
    T_up = T_back + rise
    xi = 0.0
    for T in np.linspace(20.0, T_r, 50):
        xi = fraction_update(xi, T, AS, AF, MS, MF)
    xi_r = xi
    assert xi_r == pytest.approx(fraction_heating(T_r, AS, AF))
    t_cool_r = MF + xi_r * (MS - MF)  # the cooling branch through xi_r
    for T in np.linspace(T_r, T_back, 50):
        xi = fraction_update(xi, T, AS, AF, MS, MF)
    if T_back >= t_cool_r:
        assert xi == xi_r  # inside the minor loop the fraction stays put
    else:
        assert xi == pytest.approx(fraction_cooling(T_back, MS, MF))  # on the major cooling branch
    xi_back = xi
    for T in np.linspace(T_back, T_up, 50):
        xi = fraction_update(xi, T, AS, AF, MS, MF)
    # heating again: put until the heating branch through xi_back, then the major branch
    assert xi == pytest.approx(max(xi_back, fraction_heating(T_up, AS, AF)))
    if T_up >= T_r:
        # the major heating branch is rejoined at (T_r, xi_r) or beyond: return point
        assert xi == pytest.approx(fraction_heating(T_up, AS, AF))


def test_clausius_clapeyron_shift():
    # 58 MPa at 7 MPa/K shifts by 8.3 K; a slope of 0 means no shift (the paper)
    assert stress_shift_K(58e6, 7e6) == pytest.approx(58.0 / 7.0)
    assert stress_shift_K(58e6, 0.0) == 0.0
