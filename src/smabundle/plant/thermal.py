"""Heat balance of one wire, Eq. (2), in enthalpy form.

The paper's Eq. (2) uses an *effective* heat capacity (235 J/(kg K) single phase,
2695 J/(kg K) while the phase changes). Used literally, switching ``c`` when the
fraction reverses inside the band would create or destroy energy. Here the same
physics is written with a latent heat: the wire's enthalpy is

    E = C_s * T + Q_L * xi_a        (J, per wire)

with ``C_s`` the single-phase heat capacity (J/K, plus any extra capacity of end
plates and crimps) and ``Q_L`` the latent heat of the full transformation
(J per unit austenite fraction). ``Q_L = m (c_tr - c) (Af - As)`` makes the
effective capacity along the heating branch exactly ``m c_tr`` (2695 J/(kg K)).
Energy flows only through the electrical power and the convection:

    dE/dt = Pe - h Aa (T - T_inf)                                      # Eq. (2)

One step is backward Euler in the convection with the fraction given by the
hysteresis rule of :mod:`smabundle.plant.phase` at the *new* temperature; the
step is solved exactly (the map is piecewise linear and monotone), so that

    E(T_new, xi_new) - E(T, xi) = dt * (Pe - h Aa (T_new - T_inf))

holds to rounding, whatever the reversals.

All functions are numba-compiled scalar functions of floats; ``.py_func`` is
the plain-Python version.
"""

from __future__ import annotations

import numba

from .phase import branch_knot


@numba.njit(cache=True)
def latent_heat_J(mass_kg: float, c_single_J_per_kgK: float, c_transforming_J_per_kgK: float,
                  band_K: float) -> float:
    """Latent heat of one wire's full transformation (J per unit fraction).

    Parameters
    ----------
    mass_kg : float
        Wire mass (kg).
    c_single_J_per_kgK, c_transforming_J_per_kgK : float
        Table 1: 235 and 2695 J/(kg K).
    band_K : float
        Width of the heating band ``Af - As`` (K).

    Returns
    -------
    float
        ``m (c_tr - c) (Af - As)`` (J): the effective capacity on the heating
        branch is then ``m c_tr``.
    """
    return mass_kg * (c_transforming_J_per_kgK - c_single_J_per_kgK) * band_K


@numba.njit(cache=True)
def enthalpy_J(temperature_C: float, fraction: float, heat_capacity_J_per_K: float,
               latent_J: float) -> float:
    """Wire enthalpy ``C_s T + Q_L xi_a`` (J, relative to 0 C martensite)."""
    return heat_capacity_J_per_K * temperature_C + latent_J * fraction


@numba.njit(cache=True)
def electrical_power_W(wire_voltage_V: float, wire_resistance_ohm: float) -> float:
    """Joule heating of one wire, ``Pe = V^2 / R`` (W), Eq. (2)."""
    return wire_voltage_V * wire_voltage_V / wire_resistance_ohm


@numba.njit(cache=True)
def convection_W(temperature_C: float, ambient_C: float, conductance_W_per_K: float) -> float:
    """Heat lost to the surroundings, ``h Aa (T - T_inf)`` (W), Eq. (2)."""
    return conductance_W_per_K * (temperature_C - ambient_C)


@numba.njit(cache=True)
def thermal_coefficients(power_W, conductance_W_per_K, heat_capacity_J_per_K, latent_J, ambient_C,
                         rate_toe_heat, rate_band_heat, rate_tail_heat,
                         rate_toe_cool, rate_band_cool, rate_tail_cool, dt_s):
    """The per-step constants of the backward-Euler solve at a held power (Eq. 2).

    Everything :func:`thermal_core` and :func:`thermal_core_shaped` need that does
    not depend on the state: they change only when the power or the step does, so a
    caller holding the voltage over many steps computes them once (the hot loops of
    :mod:`smabundle.plant.bundle` do so per control tick) and the step itself has no
    division left.

    Parameters
    ----------
    power_W, conductance_W_per_K, heat_capacity_J_per_K, latent_J, ambient_C
        As for :func:`thermal_step`.
    rate_toe_heat, rate_band_heat, rate_tail_heat, rate_toe_cool, rate_band_cool, rate_tail_cool
        Fraction per kelvin on the three segments of each branch (toe, band, tail;
        0 for an absent toe or tail): ``1 / (Af - As)`` and ``1 / (Ms - Mf)`` on
        the band of the paper's linear branches.
    dt_s : float
        Step (s).

    Returns
    -------
    tuple of 8 floats
        ``q = dt (Pe + G T_inf)`` (J), ``1 / cap`` with ``cap = C_s + dt G`` (1/(J/K)),
        and ``1 / (cap + Q_L rate)`` for the three heating then the three cooling
        segments.
    """
    cap = heat_capacity_J_per_K + dt_s * conductance_W_per_K
    q = dt_s * (power_W + conductance_W_per_K * ambient_C)
    return (q, 1.0 / cap,
            1.0 / (cap + latent_J * rate_toe_heat), 1.0 / (cap + latent_J * rate_band_heat),
            1.0 / (cap + latent_J * rate_tail_heat),
            1.0 / (cap + latent_J * rate_toe_cool), 1.0 / (cap + latent_J * rate_band_cool),
            1.0 / (cap + latent_J * rate_tail_cool))


@numba.njit(cache=True)
def thermal_core(temperature_C, fraction, heat_capacity_J_per_K, q_J, inv_cap, latent_J,
                 as_C, af_C, ms_C, mf_C, rate_heat, inv_heat, rate_cool, inv_cool):
    """The exact step of :func:`thermal_step` from precomputed constants (linear branches).

    ``q_J, inv_cap`` and ``inv_heat = 1 / (cap + Q_L rate_heat)``, ``inv_cool`` come
    from :func:`thermal_coefficients`; ``rate_heat = 1 / (Af - As)`` and ``rate_cool
    = 1 / (Ms - Mf)`` are the branch slopes of Eq. (4)-(5) (fraction per kelvin,
    those of the unshifted temperatures: a stress shift moves a branch without
    changing its slope). Multiplications only: the same solve as
    :func:`thermal_step`, with the divisions hoisted.

    Returns
    -------
    (float, float)
        New temperature (C) and austenite fraction.
    """
    rhs = heat_capacity_J_per_K * temperature_C + q_J
    # trial: the fraction stays put
    t_trial = rhs * inv_cap
    if fraction < 1.0:
        t_heat = as_C + fraction * (af_C - as_C)  # Eq. (4) inverted
        if t_trial > t_heat:
            # heating branch: xi = (T - As)/(Af - As), Eq. (4)
            t_new = (rhs + latent_J * fraction + latent_J * rate_heat * as_C) * inv_heat
            if t_new < af_C:
                return t_new, (t_new - as_C) * rate_heat
            # transformation completes within the step
            return (rhs - latent_J * (1.0 - fraction)) * inv_cap, 1.0
    if fraction > 0.0:
        t_cool = mf_C + fraction * (ms_C - mf_C)  # Eq. (5) inverted
        if t_trial < t_cool:
            # cooling branch: xi = (T - Mf)/(Ms - Mf), Eq. (5)
            t_new = (rhs + latent_J * fraction + latent_J * rate_cool * mf_C) * inv_cool
            if t_new > mf_C:
                return t_new, (t_new - mf_C) * rate_cool
            return (rhs + latent_J * fraction) * inv_cap, 0.0
    return t_trial, fraction


@numba.njit(cache=True)
def thermal_step(temperature_C: float, fraction: float, power_W: float,
                 conductance_W_per_K: float, heat_capacity_J_per_K: float, latent_J: float,
                 ambient_C: float, as_C: float, af_C: float, ms_C: float, mf_C: float,
                 dt_s: float):
    """Advance one wire's temperature and austenite fraction by one step, Eq. (2), (4)-(5).

    Solves exactly, for ``T1`` and ``xi1 = phase(xi0, T1)``,

        C_s (T1 - T0) + Q_L (xi1 - xi0) = dt (Pe - G (T1 - T_inf))

    where ``phase`` is the minor-loop rule of
    :func:`smabundle.plant.phase.fraction_update`: the fraction stays put while
    ``T1`` lies between the cooling branch and the heating branch through it,
    and otherwise moves along the branch that was met. (The constants of the solve
    by :func:`thermal_coefficients`, the solve by :func:`thermal_core`.)

    Parameters
    ----------
    temperature_C, fraction : float
        State at the start of the step (C, austenite fraction in [0, 1]).
    power_W : float
        Electrical power into the wire during the step (W).
    conductance_W_per_K : float
        ``h Aa`` of the wire (W/K).
    heat_capacity_J_per_K : float
        Single-phase heat capacity ``C_s`` of the wire (J/K).
    latent_J : float
        Latent heat ``Q_L`` of the full transformation (J per unit fraction).
    ambient_C : float
        ``T_inf`` (C).
    as_C, af_C, ms_C, mf_C : float
        Transformation temperatures in force during the step (C), already
        shifted by stress if so modelled.
    dt_s : float
        Step (s).

    Returns
    -------
    (float, float)
        New temperature (C) and austenite fraction.
    """
    rate_heat = 1.0 / (af_C - as_C)
    rate_cool = 1.0 / (ms_C - mf_C)
    q, inv_cap, _, inv_heat, _, _, inv_cool, _ = thermal_coefficients(
        power_W, conductance_W_per_K, heat_capacity_J_per_K, latent_J, ambient_C,
        0.0, rate_heat, 0.0, 0.0, rate_cool, 0.0, dt_s)
    return thermal_core(temperature_C, fraction, heat_capacity_J_per_K, q, inv_cap, latent_J,
                        as_C, af_C, ms_C, mf_C, rate_heat, inv_heat, rate_cool, inv_cool)


@numba.njit(cache=True)
def segment_rates(low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction):
    """Fraction per kelvin on the toe, band and tail of a shaped branch (0 where absent).

    ``low_C, high_C`` are ``As, Af`` (heating) or ``Mf, Ms`` (cooling); see
    :func:`smabundle.plant.phase.branch_knot`.
    """
    toe = toe_fraction / toe_K if toe_K > 0.0 and toe_fraction > 0.0 else 0.0
    tail = tail_fraction / tail_K if tail_K > 0.0 and tail_fraction > 0.0 else 0.0
    return toe, (1.0 - tail_fraction - toe_fraction) / (high_C - low_C), tail


@numba.njit(cache=True)
def _pick(k, a0, a1, a2):
    if k == 0:
        return a0
    if k == 1:
        return a1
    return a2


@numba.njit(cache=True)
def branch_fraction_rates(temperature_C, low_C, high_C, toe_K, toe_fraction, tail_K, tail_fraction,
                          rate0, rate1, rate2):
    """Fraction on a shaped branch at ``T`` from the segment rates (no division).

    :func:`smabundle.plant.phase.branch_fraction` with ``(x1 - x0) / (t1 - t0)``
    replaced by the precomputed rate of the segment.
    """
    if temperature_C <= low_C - toe_K:
        return 0.0
    if temperature_C < low_C:
        return (temperature_C - (low_C - toe_K)) * rate0
    if temperature_C < high_C:
        return toe_fraction + (temperature_C - low_C) * rate1
    if temperature_C < high_C + tail_K:
        return (1.0 - tail_fraction) + (temperature_C - high_C) * rate2
    return 1.0


@numba.njit(cache=True)
def _walk_heating(rhs, fraction, inv_cap, latent_J, as_C, af_C, toe_K, toe_fraction, tail_K,
                  tail_fraction, rate_h0, rate_h1, rate_h2, inv_h0, inv_h1, inv_h2):
    """Up the heating branch from the segment holding ``fraction``: the exact solve per segment."""
    ta, xa = branch_knot(0, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
    for k in range(1, 4):
        tb, xb = branch_knot(k, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if xb > fraction and xb > xa:
            rate = _pick(k - 1, rate_h0, rate_h1, rate_h2)
            t_new = (rhs - latent_J * (xa - fraction) + latent_J * rate * ta) * _pick(
                k - 1, inv_h0, inv_h1, inv_h2)
            if t_new < tb:
                return t_new, xa + (t_new - ta) * rate
        ta, xa = tb, xb
    return (rhs - latent_J * (1.0 - fraction)) * inv_cap, 1.0


@numba.njit(cache=True)
def _walk_cooling(rhs, fraction, inv_cap, latent_J, ms_C, mf_C, toe_K, toe_fraction, tail_K,
                  tail_fraction, rate_c0, rate_c1, rate_c2, inv_c0, inv_c1, inv_c2):
    """Down the cooling branch from the segment holding ``fraction``: the exact solve per segment."""
    tb, xb = branch_knot(3, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
    for k in range(2, -1, -1):
        ta, xa = branch_knot(k, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if xa < fraction and xb > xa:
            rate = _pick(k, rate_c0, rate_c1, rate_c2)
            t_new = (rhs - latent_J * (xa - fraction) + latent_J * rate * ta) * _pick(
                k, inv_c0, inv_c1, inv_c2)
            if t_new > ta:
                return t_new, xa + (t_new - ta) * rate
        tb, xb = ta, xa
    return (rhs + latent_J * fraction) * inv_cap, 0.0


@numba.njit(cache=True, inline="always")
def thermal_core_shaped(temperature_C, fraction, heat_capacity_J_per_K, q_J, inv_cap, latent_J,
                        as_C, af_C, ms_C, mf_C, toe_K, toe_fraction, tail_K, tail_fraction,
                        rate_h0, rate_h1, rate_h2, inv_h0, inv_h1, inv_h2,
                        rate_c0, rate_c1, rate_c2, inv_c0, inv_c1, inv_c2):
    """The exact step of :func:`thermal_step_shaped` from precomputed constants.

    Rates (fraction per kelvin) of the toe, band and tail segments from
    :func:`segment_rates`, ``q_J, inv_cap`` and the segment inverses
    ``1 / (cap + Q_L rate)`` from :func:`thermal_coefficients`. The trial
    temperature (fraction frozen) meets the heating branch through the fraction
    when the heating branch's fraction at the trial exceeds the current one, the
    cooling branch when the cooling branch's fraction there is below it (the
    minor-loop rule of :func:`smabundle.plant.phase.fraction_update_shaped`,
    compared in fraction, so without inverting a branch); outside the windows
    ``(As - toe, ...)`` and ``(..., Ms + tail)`` neither can happen and nothing is
    looked up. Only then is a branch walked (:func:`_walk_heating`,
    :func:`_walk_cooling`, kept out of line).
    """
    rhs = heat_capacity_J_per_K * temperature_C + q_J
    t_trial = rhs * inv_cap
    if fraction < 1.0 and t_trial > as_C - toe_K:
        if branch_fraction_rates(t_trial, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction,
                                 rate_h0, rate_h1, rate_h2) > fraction:
            return _walk_heating(rhs, fraction, inv_cap, latent_J, as_C, af_C, toe_K, toe_fraction,
                                 tail_K, tail_fraction, rate_h0, rate_h1, rate_h2, inv_h0, inv_h1, inv_h2)
    if fraction > 0.0 and t_trial < ms_C + tail_K:
        if branch_fraction_rates(t_trial, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction,
                                 rate_c0, rate_c1, rate_c2) < fraction:
            return _walk_cooling(rhs, fraction, inv_cap, latent_J, ms_C, mf_C, toe_K, toe_fraction,
                                 tail_K, tail_fraction, rate_c0, rate_c1, rate_c2, inv_c0, inv_c1, inv_c2)
    return t_trial, fraction


@numba.njit(cache=True)
def thermal_step_shaped(temperature_C, fraction, power_W, conductance_W_per_K,
                        heat_capacity_J_per_K, latent_J, ambient_C, as_C, af_C, ms_C, mf_C, dt_s,
                        toe_K, toe_fraction, tail_K, tail_fraction):
    """:func:`thermal_step` on the piecewise-linear shaped branches (Eq. 2, 4-5).

    ``toe_K, toe_fraction, tail_K, tail_fraction`` shape the branches
    (:func:`smabundle.plant.phase.branch_knot`); with ``toe_K = tail_K = 0`` this
    is :func:`thermal_step` exactly (the paper's linear branches, bit for bit).

    Solves ``C_s (T1 - T0) + Q_L (xi1 - xi0) = dt (Pe - G (T1 - T_inf))`` with
    ``xi1`` the minor-loop rule on the shaped branches
    (:func:`smabundle.plant.phase.fraction_update_shaped`): a trial with the
    fraction frozen, then, if the branch through the current fraction is
    crossed, segment by segment along that branch (the map is linear on every
    segment and increasing in ``T1``), so the energy books close to rounding.
    (Constants by :func:`segment_rates` and :func:`thermal_coefficients`, the solve
    by :func:`thermal_core_shaped`.)
    """
    if toe_K <= 0.0 and tail_K <= 0.0:
        return thermal_step(temperature_C, fraction, power_W, conductance_W_per_K,
                            heat_capacity_J_per_K, latent_J, ambient_C, as_C, af_C, ms_C, mf_C, dt_s)
    rh0, rh1, rh2 = segment_rates(as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
    rc0, rc1, rc2 = segment_rates(mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
    q, inv_cap, ih0, ih1, ih2, ic0, ic1, ic2 = thermal_coefficients(
        power_W, conductance_W_per_K, heat_capacity_J_per_K, latent_J, ambient_C,
        rh0, rh1, rh2, rc0, rc1, rc2, dt_s)
    return thermal_core_shaped(temperature_C, fraction, heat_capacity_J_per_K, q, inv_cap, latent_J,
                               as_C, af_C, ms_C, mf_C, toe_K, toe_fraction, tail_K, tail_fraction,
                               rh0, rh1, rh2, ih0, ih1, ih2, rc0, rc1, rc2, ic0, ic1, ic2)
