"""Austenite fraction with hysteresis and minor loops, Eq. (4)-(5).

The paper gives the two major branches, linear in temperature:

    heating  xi_h(T) = clip((T - As)/(Af - As), 0, 1)            # Eq. (4)
    cooling  xi_c(T) = clip((T - Mf)/(Ms - Mf), 0, 1)            # Eq. (5)

Minor-loop rule (our choice; the paper is silent): the fraction stays put until
the temperature meets a major branch through the current state, then moves
along it:

    xi_new = max(xi_h(T), min(xi_old, xi_c(T)))

so that, for Mf <= As and Ms <= Af (the cooling branch left of the heating
branch, checked in :class:`~smabundle.params.WireParams`), ``xi_h(T) <= xi_new
<= xi_c(T)``. Consequences, tested in ``tests/plant/test_phase.py``:

* the fraction stays in [0, 1] and never jumps: it is a continuous function of
  (xi_old, T), so it is continuous at every heating/cooling reversal;
* it is monotone along a branch: non-decreasing in T on heating, non-increasing
  on cooling; between the branches (inside a minor loop) it is constant;
* return-point behaviour: after a reversal at (T_r, xi_r) inside the band, the
  fraction is unchanged while T goes back and forth between the two branch
  temperatures through xi_r, and resumes on the *major* branch where that branch
  reaches xi_r. The memory is the fraction alone (no stack of reversal points,
  no Preisach memory): a minor loop is a horizontal segment between the major
  branches, and the trajectory rejoins the major branch exactly where it left it
  (return-point memory of the last reversal only).

Stress shifts the transformation temperatures (Clausius-Clapeyron): ``T_x(sigma)
= T_x + sigma / C_x`` with ``C_A``, ``C_M`` in Pa/K (``wire.cc_slope_*``). A slope of
0 means *no shift* (the paper); real Ni-Ti has 6-10 MPa/K, i.e. several kelvin at
the paper's 58 MPa wire stress.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def fraction_heating(temperature_C: float, as_C: float, af_C: float) -> float:
    """Major heating branch, Eq. (4): austenite fraction at ``T`` (0..1)."""
    if temperature_C <= as_C:
        return 0.0
    if temperature_C >= af_C:
        return 1.0
    return (temperature_C - as_C) / (af_C - as_C)


@numba.njit(cache=True)
def fraction_cooling(temperature_C: float, ms_C: float, mf_C: float) -> float:
    """Major cooling branch, Eq. (5): austenite fraction at ``T`` (0..1)."""
    if temperature_C >= ms_C:
        return 1.0
    if temperature_C <= mf_C:
        return 0.0
    return (temperature_C - mf_C) / (ms_C - mf_C)


@numba.njit(cache=True)
def fraction_update(fraction: float, temperature_C: float, as_C: float, af_C: float,
                    ms_C: float, mf_C: float) -> float:
    """The minor-loop rule: ``max(xi_h(T), min(xi_old, xi_c(T)))``, Eq. (4)-(5).

    Parameters
    ----------
    fraction : float
        Austenite fraction before the update.
    temperature_C : float
        Wire temperature now (C).
    as_C, af_C, ms_C, mf_C : float
        Transformation temperatures (C), possibly shifted by stress.

    Returns
    -------
    float
        The new austenite fraction in [0, 1].
    """
    upper = fraction_cooling(temperature_C, ms_C, mf_C)
    lower = fraction_heating(temperature_C, as_C, af_C)
    x = fraction if fraction < upper else upper
    return x if x > lower else lower


@numba.njit(cache=True)
def stress_shift_K(stress_Pa: float, cc_slope_Pa_per_K: float) -> float:
    """Clausius-Clapeyron shift ``sigma / C`` (K); a slope of 0 means no shift."""
    if cc_slope_Pa_per_K <= 0.0:
        return 0.0
    return stress_Pa / cc_slope_Pa_per_K


@numba.njit(cache=True)
def initial_fraction(temperature_C: float, ms_C: float, mf_C: float) -> float:
    """Fraction at rest after cooling to ``T`` from above Af (the cooling branch)."""
    return fraction_cooling(temperature_C, ms_C, mf_C)


# ----------------------------------------------------------------- shaped branches
#
# The paper's branches are linear over the 10 K bands of Table 1. A real Flexinol
# wire transforms over a much wider range: the isobaric cycles in
# ``../shared/data/flexinol-isobaric`` recover their first 6 % of strain over ~28 K
# below the steep part (a "toe") and their last 10 % over ~30 K above it (a "tail").
# Along one wire the material is loaded in *series* (every cross-section carries the
# same stress), so such a distribution of local transformation temperatures is not
# evened out by load sharing, unlike a spread between parallel wires.
#
# A shaped branch is piecewise linear through four knots (temperature, fraction):
#
#     heating  (As - toe_K, 0), (As, toe_f), (Af, 1 - tail_f), (Af + tail_K, 1)
#     cooling  (Mf - toe_K, 0), (Mf, toe_f), (Ms, 1 - tail_f), (Ms + tail_K, 1)
#
# toe_K = tail_K = 0 (and toe_f = tail_f = 0) is the paper's linear branch exactly.
# The cooling knots lie left of the heating knots (Mf <= As, Ms <= Af), so the
# minor-loop rule keeps the fraction between the branches as before.


@numba.njit(cache=True)
def branch_knot(k, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction):
    """Knot ``k`` (0..3) of a shaped branch: ``(temperature_C, fraction)``.

    ``low_C, high_C`` are ``As, Af`` (heating) or ``Mf, Ms`` (cooling).
    """
    if k == 0:
        return low_C - toe_K, 0.0
    if k == 1:
        return low_C, toe_fraction
    if k == 2:
        return high_C, 1.0 - tail_fraction
    return high_C + tail_K, 1.0


@numba.njit(cache=True)
def branch_fraction(temperature_C, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction):
    """Fraction on a shaped branch at ``T`` (0..1): piecewise linear through the knots."""
    t0, x0 = branch_knot(0, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction)
    if temperature_C <= t0:
        return 0.0
    for k in range(1, 4):
        t1, x1 = branch_knot(k, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if temperature_C < t1:
            return x0 + (temperature_C - t0) * (x1 - x0) / (t1 - t0)
        t0, x0 = t1, x1
    return 1.0


@numba.njit(cache=True)
def branch_temperature_C(fraction, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction):
    """Lowest temperature at which a shaped branch reaches ``fraction`` (its inverse, C)."""
    t0, x0 = branch_knot(0, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction)
    if fraction <= 0.0:
        return t0
    for k in range(1, 4):
        t1, x1 = branch_knot(k, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if fraction <= x1 and x1 > x0:
            return t0 + (fraction - x0) * (t1 - t0) / (x1 - x0)
        t0, x0 = t1, x1
    return t0


@numba.njit(cache=True)
def fraction_update_shaped(fraction, temperature_C, as_C, af_C, ms_C, mf_C, toe_K,
                           toe_fraction, tail_K, tail_fraction):
    """The minor-loop rule of :func:`fraction_update` on shaped branches."""
    upper = branch_fraction(temperature_C, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
    lower = branch_fraction(temperature_C, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
    x = fraction if fraction < upper else upper
    return x if x > lower else lower
