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

from .phase import branch_knot, branch_temperature_C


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
    and otherwise moves along the branch that was met.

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
    cap = heat_capacity_J_per_K + dt_s * conductance_W_per_K
    rhs = heat_capacity_J_per_K * temperature_C + dt_s * (power_W + conductance_W_per_K * ambient_C)
    # trial: the fraction stays put
    t_trial = rhs / cap
    # the temperatures at which the branches pass through the current fraction
    if fraction < 1.0:
        t_heat = as_C + fraction * (af_C - as_C)  # Eq. (4) inverted
        if t_trial > t_heat:
            # heating branch: xi = (T - As)/(Af - As), Eq. (4)
            slope = latent_J / (af_C - as_C)
            t_new = (rhs + latent_J * fraction + slope * as_C) / (cap + slope)
            if t_new < af_C:
                return t_new, (t_new - as_C) / (af_C - as_C)
            # transformation completes within the step
            return (rhs - latent_J * (1.0 - fraction)) / cap, 1.0
    if fraction > 0.0:
        t_cool = mf_C + fraction * (ms_C - mf_C)  # Eq. (5) inverted
        if t_trial < t_cool:
            # cooling branch: xi = (T - Mf)/(Ms - Mf), Eq. (5)
            slope = latent_J / (ms_C - mf_C)
            t_new = (rhs + latent_J * fraction + slope * mf_C) / (cap + slope)
            if t_new > mf_C:
                return t_new, (t_new - mf_C) / (ms_C - mf_C)
            return (rhs + latent_J * fraction) / cap, 0.0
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
    """
    if toe_K <= 0.0 and tail_K <= 0.0:
        return thermal_step(temperature_C, fraction, power_W, conductance_W_per_K,
                            heat_capacity_J_per_K, latent_J, ambient_C, as_C, af_C, ms_C, mf_C, dt_s)
    cap = heat_capacity_J_per_K + dt_s * conductance_W_per_K
    rhs = heat_capacity_J_per_K * temperature_C + dt_s * (power_W + conductance_W_per_K * ambient_C)
    t_trial = rhs / cap
    if fraction < 1.0:
        t_heat = branch_temperature_C(fraction, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if t_trial > t_heat:
            # walk up the heating branch from the segment holding the current fraction
            ta, xa = branch_knot(0, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
            for k in range(1, 4):
                tb, xb = branch_knot(k, as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
                if xb > fraction and xb > xa:
                    slope = latent_J * (xb - xa) / (tb - ta)
                    t_new = (rhs - latent_J * (xa - fraction) + slope * ta) / (cap + slope)
                    if t_new < tb:
                        return t_new, xa + (t_new - ta) * (xb - xa) / (tb - ta)
                ta, xa = tb, xb
            return (rhs - latent_J * (1.0 - fraction)) / cap, 1.0
    if fraction > 0.0:
        t_cool = branch_temperature_C(fraction, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
        # the cooling branch through the fraction: the highest temperature with that fraction
        tb, xb = branch_knot(3, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
        if t_trial < t_cool:
            for k in range(2, -1, -1):
                ta, xa = branch_knot(k, mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
                if xa < fraction and xb > xa:
                    slope = latent_J * (xb - xa) / (tb - ta)
                    t_new = (rhs - latent_J * (xa - fraction) + slope * ta) / (cap + slope)
                    if t_new > ta:
                        return t_new, xa + (t_new - ta) * (xb - xa) / (tb - ta)
                tb, xb = ta, xa
            return (rhs + latent_J * fraction) / cap, 0.0
    return t_trial, fraction
