"""The bundle: ``G`` wire groups sharing one load, packed into float64 arrays.

A bundle is ``G = config.spread.groups`` wire groups (G = 1: the paper's
homogeneous bundle of 48 wires). Each group has its own per-wire resistance,
convective conductance, heat capacity, latent heat and transformation
temperatures, and a wire count (``48 // G``, the first ``48 % G`` groups one more).
All wires share the plates, hence the load displacement.

Electrical rule: the bundle voltage ``V`` is across ``sets_in_parallel`` sets of
``wires_in_series`` wires; every wire is taken to see ``V_w = V / wires_in_series``
(exact for identical wires; with a spread it is the rule that each series string
holds one wire of every kind in the same proportion). A wire of group g takes
``V_w^2 / R_g`` (Eq. 2) and ``V_w / R_g``; the bundle current is
``sum_g n_g V_w / R_g / wires_in_series`` = power / V.

:func:`pack` builds the arrays once; :func:`bundle_substep` advances one sample
by one physics step in place; the output functions are compiled too. The
scalar physics are in :mod:`~smabundle.plant.thermal`,
:mod:`~smabundle.plant.phase` and :mod:`~smabundle.plant.mechanics`.

The hot path. Every division of a physics step is either a constant of the
bundle (``1 / L0``, ``1 / C_x``, the branch slopes ``1 / (Af - As)``, ...: kept
by :func:`pack`) or a constant of a held voltage and step (``V_w^2 / R``,
``1 / (C_s + dt G)``, ``1 / (cap + Q_L rate)``, ``1 / (m + dt c)``:
:func:`group_coefficients`, :func:`load_constants`). :func:`prepare_groups`
computes the latter once per control period and :func:`run_prepared` runs the
substeps with multiplications only (:func:`group_advance`, :func:`load_update`);
:func:`bundle_substep` computes them for its one step, so that ``n`` calls of it
and one :func:`run_substeps` of ``n`` steps are the same numbers, bit for bit
(``tests/plant/test_plant_hot_path.py``). The bundle with the paper's linear
branches and no stress shift takes the plain path of :func:`group_advance`
without its switches (:func:`is_linear`), small enough for LLVM to inline and,
in the batch engine, to vectorize across samples. The results are those of the
divisions to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from ..errors import ParameterError
from ..params import Config
from .mechanics import wire_force_N, youngs_modulus_Pa
from .phase import branch_fraction, stress_shift_K
from .thermal import (latent_heat_J, segment_rates, thermal_coefficients, thermal_core,
                      thermal_core_shaped)

# ----------------------------------------------------------------- column indices
#: per-group columns of ``PackedBundle.groups`` (one row per group, values per wire)
G_COUNT = 0  # wires in the group
G_RESISTANCE = 1  # wire resistance (ohm)
G_CONDUCTANCE = 2  # h * Aa of one wire (W/K)
G_HEAT_CAPACITY = 3  # single-phase heat capacity of one wire incl. extra (J/K)
G_LATENT = 4  # latent heat of one wire's full transformation (J)
G_AS = 5  # austenite start (C), unstressed
G_AF = 6  # austenite finish (C)
G_MS = 7  # martensite start (C)
G_MF = 8  # martensite finish (C)
G_FRACTION0 = 9  # austenite fraction at rest at ambient
G_RATE_H0 = 10  # heating branch: fraction per kelvin on the toe, the band, the tail (0: absent)
G_RATE_H1 = 11  # (1 - toe_f - tail_f) / (Af - As); 1 / (Af - As) for the linear branch, Eq. (4)
G_RATE_H2 = 12
G_RATE_C0 = 13  # cooling branch, the same (Eq. 5)
G_RATE_C1 = 14
G_RATE_C2 = 15
N_GROUP_COLUMNS = 16

#: entries of ``PackedBundle.body`` (the load and the shared wire mechanics)
B_MASS = 0  # payload (kg)
B_GRAVITY = 1  # (m/s^2)
B_DAMPING = 2  # viscous damping (N s/m)
B_COULOMB = 3  # Coulomb friction (N)
B_LENGTH = 4  # L0 (m)
B_MAX_STRAIN = 5  # H
B_AREA = 6  # wire cross-section A (m^2)
B_E_AUSTENITE = 7  # (Pa)
B_E_MARTENSITE = 8  # (Pa)
B_REST_STRAIN = 9  # total wire strain at rest eps0 (Eq. 32, 35)
B_AMBIENT = 10  # T_inf (C)
B_SERIES = 11  # wires in series per set
B_WIRE_COUNT = 12  # total wires
B_CC_AUSTENITE = 13  # Clausius-Clapeyron slope (Pa/K), 0 = no shift
B_CC_MARTENSITE = 14
B_TOE_K = 15  # shaped branches (plant.phase.branch_knot): toe width below As / Mf (K), 0 = linear
B_TOE_FRACTION = 16  # fraction transformed across the toe
B_TAIL_K = 17  # tail width above Af / Ms (K)
B_TAIL_FRACTION = 18  # fraction transformed across the tail
B_INV_LENGTH = 19  # 1 / L0 (1/m)
B_INV_CC_AUSTENITE = 20  # 1 / Clausius-Clapeyron slope (K/Pa), 0 = no shift
B_INV_CC_MARTENSITE = 21
B_SHAPED = 22  # 1.0 if the branches have a toe or a tail, else 0.0
N_BODY = 23

#: per-group constants of one control period (a held voltage), filled by :func:`prepare_groups`
#: from :func:`group_coefficients`: the substeps then have no division left
K_Q = 0  # dt (Pe + G T_inf) (J)
K_INV_CAP = 1  # 1 / (C_s + dt G) (K/J)
K_INV_H0 = 2  # 1 / (cap + Q_L rate) of the three heating segments
K_INV_H1 = 3
K_INV_H2 = 4
K_INV_C0 = 5  # ... and of the three cooling segments
K_INV_C1 = 6
K_INV_C2 = 7
K_IMPULSE = 8  # dt n A (N s per Pa of wire stress, the group's wires together)
N_COEFFICIENTS = 9

#: entries of the output vector filled by :func:`bundle_outputs`
O_DISPLACEMENT = 0  # m, upward positive
O_VELOCITY = 1  # m/s
O_FORCE = 2  # N, reaction on the load cell (total wire tension)
O_TEMPERATURE = 3  # C, wire-count-weighted mean
O_FRACTION = 4  # wire-count-weighted mean austenite fraction
O_CURRENT = 5  # A
O_POWER = 6  # W
N_OUTPUTS = 7

#: entries of the mechanical state vector
M_POSITION = 0
M_VELOCITY = 1


class PackedBundle(NamedTuple):
    """Parameters of a bundle as float64 arrays, built once by :func:`pack`.

    Attributes
    ----------
    groups : ndarray, shape (G, N_GROUP_COLUMNS)
        Per-group, per-wire parameters (columns ``G_*``).
    body : ndarray, shape (N_BODY,)
        Load and shared wire mechanics (entries ``B_*``).
    """

    groups: np.ndarray
    body: np.ndarray


# ------------------------------------------------------------------------ packing


def _stratified_normal(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` standard-normal quantiles at (i + 1/2)/n in random order (0 when n = 1)."""
    from scipy.special import ndtri

    z = ndtri((np.arange(n) + 0.5) / n)
    return rng.permutation(z)


def group_counts(wire_count: int, groups: int) -> np.ndarray:
    """Wires per group: ``wire_count // groups``, the first ``wire_count % groups`` one more."""
    if groups > wire_count:
        raise ParameterError(
            f"spread.groups={groups} must not exceed bundle.wire_count={wire_count}"
        )
    base, extra = divmod(wire_count, groups)
    return np.array([base + (1 if i < extra else 0) for i in range(groups)], dtype=np.float64)


def _rest_strain(load_N: float, counts, area_m2, fractions, max_strain, e_a, e_m) -> float:
    """Total strain ``eps0`` with ``sum_g n_g F_w(eps0) = m g`` (Eq. 35).

    The total force is piecewise linear and increasing in ``eps0``; groups become
    taut at ``H (1 - xi_g)`` in increasing order, so the root is found exactly.
    """
    k = counts * area_m2 * (e_m + fractions * (e_a - e_m))  # N per unit strain
    threshold = max_strain * (1.0 - fractions)  # strain at which a group becomes taut
    order = np.argsort(threshold, kind="stable")
    k_sum = 0.0
    kt_sum = 0.0
    eps0 = float(threshold[order[0]])
    for j, g in enumerate(order):
        k_sum += k[g]
        kt_sum += k[g] * threshold[g]
        eps0 = (load_N + kt_sum) / k_sum
        if j + 1 == len(order) or eps0 <= threshold[order[j + 1]]:
            break
    return float(eps0)


def pack(config: Config) -> PackedBundle:
    """Pack a configuration into the arrays of the compiled bundle physics.

    The spread of ``config.spread`` is drawn reproducibly (seeded) as a
    stratified normal sample: group g gets the normal quantile at
    ``(i + 1/2) / G`` of a per-quantity random permutation, so that ``G`` groups
    cover the distribution evenly; with zero spread every group is identical.

    * resistance ``R_g = R exp(s_R z)``, convection ``h_g = h exp(s_h z)``
      (log-normal, median the nominal value);
    * transformation temperatures all shifted by ``s_T z`` (K);
    * extra single-phase heat capacity ``f C_wire exp(s_C z)``.

    Parameters
    ----------
    config : Config
        The resolved configuration.

    Returns
    -------
    PackedBundle
    """
    w, b, sp = config.wire, config.bundle, config.spread
    G = sp.groups
    counts = group_counts(b.wire_count, G)
    rng = np.random.default_rng(sp.seed)
    z_r, z_h, z_t, z_c = (_stratified_normal(rng, G) for _ in range(4))

    if b.resistance_ohm > 0:
        r_wire = b.resistance_ohm * b.sets_in_parallel / b.wires_in_series
    else:
        r_wire = w.resistance_ohm
    c_wire = w.mass_kg * w.specific_heat_J_per_kgK
    band = w.austenite_finish_C - w.austenite_start_C

    groups = np.empty((G, N_GROUP_COLUMNS), dtype=np.float64)
    groups[:, G_COUNT] = counts
    groups[:, G_RESISTANCE] = r_wire * np.exp(sp.resistance_rel_std * z_r)
    groups[:, G_CONDUCTANCE] = (
        config.thermal.heat_transfer_W_per_m2K * w.surface_m2 * np.exp(sp.heat_transfer_rel_std * z_h)
    )
    groups[:, G_HEAT_CAPACITY] = c_wire + sp.extra_heat_capacity_fraction * c_wire * np.exp(
        sp.extra_heat_capacity_rel_std * z_c
    )
    groups[:, G_LATENT] = latent_heat_J(
        w.mass_kg, w.specific_heat_J_per_kgK, w.specific_heat_transforming_J_per_kgK, band
    )
    dt = sp.transformation_temp_std_K * z_t
    groups[:, G_AS] = w.austenite_start_C + dt
    groups[:, G_AF] = w.austenite_finish_C + dt
    groups[:, G_MS] = w.martensite_start_C + dt
    groups[:, G_MF] = w.martensite_finish_C + dt

    for i in range(G):
        groups[i, G_RATE_H0:G_RATE_H2 + 1] = segment_rates(
            groups[i, G_AS], groups[i, G_AF], w.branch_toe_width_K, w.branch_toe_fraction,
            w.branch_tail_width_K, w.branch_tail_fraction)
        groups[i, G_RATE_C0:G_RATE_C2 + 1] = segment_rates(
            groups[i, G_MF], groups[i, G_MS], w.branch_toe_width_K, w.branch_toe_fraction,
            w.branch_tail_width_K, w.branch_tail_fraction)

    load_N = config.load.mass_kg * config.load.gravity_m_per_s2
    rest_stress = load_N / (b.wire_count * w.cross_section_m2)  # homogeneous estimate
    shift_m = stress_shift_K(rest_stress, w.cc_slope_martensite_Pa_per_K)
    amb = config.thermal.ambient_C
    groups[:, G_FRACTION0] = [
        branch_fraction(amb, groups[i, G_MF] + shift_m, groups[i, G_MS] + shift_m, w.branch_toe_width_K,
                        w.branch_toe_fraction, w.branch_tail_width_K, w.branch_tail_fraction)
        for i in range(G)
    ]  # on the cooling branch at ambient (Eq. 5; 0 for the paper's linear branches)

    body = np.empty(N_BODY, dtype=np.float64)
    body[B_MASS] = config.load.mass_kg
    body[B_GRAVITY] = config.load.gravity_m_per_s2
    body[B_DAMPING] = config.load.damping_N_s_per_m
    body[B_COULOMB] = config.load.coulomb_friction_N
    body[B_LENGTH] = w.length_m
    body[B_MAX_STRAIN] = w.max_transformation_strain
    body[B_AREA] = w.cross_section_m2
    body[B_E_AUSTENITE] = w.youngs_austenite_Pa
    body[B_E_MARTENSITE] = w.youngs_martensite_Pa
    body[B_REST_STRAIN] = _rest_strain(
        load_N, counts, w.cross_section_m2, groups[:, G_FRACTION0], w.max_transformation_strain,
        w.youngs_austenite_Pa, w.youngs_martensite_Pa,
    )
    body[B_AMBIENT] = amb
    body[B_SERIES] = b.wires_in_series
    body[B_WIRE_COUNT] = b.wire_count
    body[B_CC_AUSTENITE] = w.cc_slope_austenite_Pa_per_K
    body[B_CC_MARTENSITE] = w.cc_slope_martensite_Pa_per_K
    body[B_TOE_K] = w.branch_toe_width_K
    body[B_TOE_FRACTION] = w.branch_toe_fraction
    body[B_TAIL_K] = w.branch_tail_width_K
    body[B_TAIL_FRACTION] = w.branch_tail_fraction
    body[B_INV_LENGTH] = 1.0 / w.length_m
    cca, ccm = w.cc_slope_austenite_Pa_per_K, w.cc_slope_martensite_Pa_per_K
    body[B_INV_CC_AUSTENITE] = 1.0 / cca if cca > 0.0 else 0.0
    body[B_INV_CC_MARTENSITE] = 1.0 / ccm if ccm > 0.0 else 0.0
    body[B_SHAPED] = 1.0 if (w.branch_toe_width_K > 0.0 or w.branch_tail_width_K > 0.0) else 0.0
    return PackedBundle(groups=groups, body=body)


def rest_state(packed: PackedBundle):
    """New state arrays at rest at ambient: ``(temperature_C, fraction, mech)``.

    ``temperature_C`` and ``fraction`` have one entry per group; ``mech`` is
    ``[position_m, velocity_m_per_s]`` (entries ``M_*``), both 0.
    """
    G = packed.groups.shape[0]
    temperature = np.full(G, packed.body[B_AMBIENT], dtype=np.float64)
    fraction = packed.groups[:, G_FRACTION0].copy()
    mech = np.zeros(2, dtype=np.float64)
    return temperature, fraction, mech


# ----------------------------------------------------------------- compiled physics


@numba.njit(cache=True)
def group_wire_force_N(displacement_m, fraction, body):
    """Tension of one wire with austenite fraction ``fraction`` (N), Eq. (13)."""
    return wire_force_N(
        displacement_m, fraction, body[B_REST_STRAIN], body[B_LENGTH], body[B_MAX_STRAIN],
        body[B_AREA], body[B_E_AUSTENITE], body[B_E_MARTENSITE],
    )


@numba.njit(cache=True)
def total_wire_force_N(fraction, displacement_m, groups, body):
    """Total wire tension on the load ``F_t`` (N), Eq. (30)-(31): the load-cell reading."""
    total = 0.0
    for g in range(groups.shape[0]):
        total += groups[g, G_COUNT] * group_wire_force_N(displacement_m, fraction[g], body)
    return total


@numba.njit(cache=True)
def bundle_power_W(voltage_V, groups, body):
    """Electrical power into the bundle (W): ``sum_g n_g V_w^2 / R_g``, ``V_w = V / n_series``."""
    vw = voltage_V / body[B_SERIES]
    total = 0.0
    for g in range(groups.shape[0]):
        total += groups[g, G_COUNT] * vw * vw / groups[g, G_RESISTANCE]
    return total


@numba.njit(cache=True)
def bundle_current_A(voltage_V, groups, body):
    """Bundle current (A): ``sum_g n_g (V_w / R_g) / n_series`` (= power / V)."""
    vw = voltage_V / body[B_SERIES]
    total = 0.0
    for g in range(groups.shape[0]):
        total += groups[g, G_COUNT] * vw / groups[g, G_RESISTANCE]
    return total / body[B_SERIES]


@numba.njit(cache=True)
def elastic_stress_Pa(displacement_m, fraction, rest_strain, inv_length_per_m, max_strain,
                      youngs_austenite_Pa, youngs_martensite_Pa):
    """Wire stress ``E(xi) max(eps_e, 0)`` (Pa), Eq. (11)-(13), with ``1 / L0`` given.

    ``eps_e = (eps0 - H (1 - xi)) - x / L0``: the part that does not depend on the
    position first, so that the position enters through one multiplication and one
    subtraction (the critical path of the substep).
    """
    eps_e = (rest_strain - max_strain * (1.0 - fraction)) - displacement_m * inv_length_per_m
    if eps_e > 0.0:
        return youngs_modulus_Pa(fraction, youngs_austenite_Pa, youngs_martensite_Pa) * eps_e
    return 0.0


@numba.njit(cache=True)
def shifted_temperatures_C(displacement_m, fraction, as_C, af_C, ms_C, mf_C, rest_strain,
                           inv_length_per_m, max_strain, youngs_austenite_Pa, youngs_martensite_Pa,
                           inv_cc_austenite, inv_cc_martensite):
    """``As, Af, Ms, Mf`` shifted by the wire stress, ``T_x + sigma / C_x`` (C), Clausius-Clapeyron."""
    stress = elastic_stress_Pa(displacement_m, fraction, rest_strain, inv_length_per_m,
                               max_strain, youngs_austenite_Pa, youngs_martensite_Pa)
    sa = stress * inv_cc_austenite
    sm = stress * inv_cc_martensite
    return as_C + sa, af_C + sa, ms_C + sm, mf_C + sm


@numba.njit(cache=True)
def group_coefficients(wire_voltage_V, resistance_ohm, conductance_W_per_K, heat_capacity_J_per_K,
                       latent_J, ambient_C, count, area_m2, rate_h0, rate_h1, rate_h2,
                       rate_c0, rate_c1, rate_c2, dt_s):
    """The constants of one wire group over a held voltage (entries ``K_*``), Eq. (2).

    ``Pe = V_w^2 / R`` and the constants of the backward-Euler solve
    (:func:`~smabundle.plant.thermal.thermal_coefficients`), and ``dt n A``, the
    impulse of the group's ``n`` wires per unit of stress. Computed once per control
    period by the hot loops; every division of the step is here.
    """
    power = wire_voltage_V * wire_voltage_V / resistance_ohm  # Eq. (2), Pe = V^2 / R
    q, inv_cap, ih0, ih1, ih2, ic0, ic1, ic2 = thermal_coefficients(
        power, conductance_W_per_K, heat_capacity_J_per_K, latent_J, ambient_C,
        rate_h0, rate_h1, rate_h2, rate_c0, rate_c1, rate_c2, dt_s)
    return q, inv_cap, ih0, ih1, ih2, ic0, ic1, ic2, dt_s * count * area_m2


@numba.njit(cache=True)
def group_advance(temperature_C, fraction, displacement_m, heat_capacity_J_per_K, latent_J,
                  as_C, af_C, ms_C, mf_C, rate_h0, rate_h1, rate_h2, rate_c0, rate_c1, rate_c2,
                  q_J, inv_cap, inv_h0, inv_h1, inv_h2, inv_c0, inv_c1, inv_c2, impulse_per_Pa,
                  rest_strain, inv_length_per_m, max_strain, youngs_austenite_Pa,
                  youngs_martensite_Pa, inv_cc_austenite, inv_cc_martensite, shaped,
                  toe_K, toe_fraction, tail_K, tail_fraction):
    """One physics step of one wire group from its per-period constants (no division).

    The stress at the start of the step shifts the transformation temperatures
    (Clausius-Clapeyron, ``sigma / C``; skipped when both slopes are off), the
    thermal step advances temperature and fraction (Eq. 2, 4-5:
    :func:`~smabundle.plant.thermal.thermal_core`, or
    :func:`~smabundle.plant.thermal.thermal_core_shaped` when ``shaped``), and the
    group's wires pull with the new fraction (Eq. 13, 30).

    Returns
    -------
    (float, float, float)
        New temperature (C), new austenite fraction, and ``dt`` times the tension of
        the group's wires (N s).
    """
    if inv_cc_austenite != 0.0 or inv_cc_martensite != 0.0:
        as_C, af_C, ms_C, mf_C = shifted_temperatures_C(
            displacement_m, fraction, as_C, af_C, ms_C, mf_C, rest_strain, inv_length_per_m, max_strain,
            youngs_austenite_Pa, youngs_martensite_Pa, inv_cc_austenite, inv_cc_martensite)
    if shaped:
        t_new, xi_new = thermal_core_shaped(
            temperature_C, fraction, heat_capacity_J_per_K, q_J, inv_cap, latent_J,
            as_C, af_C, ms_C, mf_C, toe_K, toe_fraction, tail_K, tail_fraction,
            rate_h0, rate_h1, rate_h2, inv_h0, inv_h1, inv_h2,
            rate_c0, rate_c1, rate_c2, inv_c0, inv_c1, inv_c2)
    else:
        t_new, xi_new = thermal_core(temperature_C, fraction, heat_capacity_J_per_K, q_J, inv_cap,
                                     latent_J, as_C, af_C, ms_C, mf_C, rate_h1, inv_h1, rate_c1, inv_c1)
    impulse = group_impulse(xi_new, displacement_m, impulse_per_Pa, rest_strain, inv_length_per_m,
                            max_strain, youngs_austenite_Pa, youngs_martensite_Pa)
    return t_new, xi_new, impulse


@numba.njit(cache=True)
def group_impulse(fraction, displacement_m, impulse_per_Pa, rest_strain, inv_length_per_m,
                  max_strain, youngs_austenite_Pa, youngs_martensite_Pa):
    """``dt`` times the tension of a group's wires (N s), Eq. (13), (30): ``dt n A E(xi) max(eps_e, 0)``."""
    eps_e = (rest_strain - max_strain * (1.0 - fraction)) - displacement_m * inv_length_per_m
    if eps_e > 0.0:  # tension only, Eq. (30)
        return impulse_per_Pa * youngs_modulus_Pa(fraction, youngs_austenite_Pa,
                                                  youngs_martensite_Pa) * eps_e  # Eq. (13)
    return 0.0


@numba.njit(cache=True)
def load_update(displacement_m, momentum_free, inv_mass_damped, dt_inv_mass_damped, limit_N_s):
    """The load's semi-implicit Euler step (Eq. 31) from ``m v0 + dt (F_t - m g)``.

    :func:`~smabundle.plant.mechanics.load_step` with the constants of the step
    hoisted: ``inv_mass_damped = 1 / (m + dt c)``, ``dt_inv_mass_damped = dt /
    (m + dt c)``, ``limit_N_s = dt F_c``. The Coulomb friction as a clamp (the
    load sticks while ``|free| <= limit``): ``free - clip(free, -limit, limit)``,
    the same numbers as the three-way branch of ``load_step``, without a branch on
    the sign of the velocity.

    Returns
    -------
    (float, float)
        New displacement (m) and velocity (m/s).
    """
    if limit_N_s > 0.0:
        momentum_free = momentum_free - min(max(momentum_free, -limit_N_s), limit_N_s)
    return displacement_m + dt_inv_mass_damped * momentum_free, inv_mass_damped * momentum_free


@numba.njit(cache=True)
def load_constants(body, dt_s):
    """``(1 / (m + dt c), dt / (m + dt c), dt F_c, dt m g)`` of :func:`load_update` (Eq. 31)."""
    inv = 1.0 / (body[B_MASS] + dt_s * body[B_DAMPING])
    return inv, dt_s * inv, dt_s * body[B_COULOMB], dt_s * (body[B_MASS] * body[B_GRAVITY])


@numba.njit(cache=True)
def group_step(temperature_C, fraction, displacement_m, wire_voltage_V, resistance_ohm,
               conductance_W_per_K, heat_capacity_J_per_K, latent_J, as_C, af_C, ms_C, mf_C,
               ambient_C, cc_austenite_Pa_per_K, cc_martensite_Pa_per_K, rest_strain, length_m,
               max_strain, area_m2, youngs_austenite_Pa, youngs_martensite_Pa, dt_s,
               toe_K, toe_fraction, tail_K, tail_fraction):
    """One physics step of one wire group at a fixed load position (scalars only).

    The step of :func:`bundle_substep` for one group, from the raw parameters:
    the constants (:func:`group_coefficients`, the reciprocals of ``pack``) are
    computed here, then :func:`group_advance` (the same numbers as the bundle's
    hot loops). The stress at the start of the step shifts the transformation
    temperatures (Clausius-Clapeyron), the wire takes ``V_w^2 / R`` (Eq. 2), the
    thermal step advances temperature and fraction (Eq. 2, 4-5), and the wire
    tension is evaluated with the new fraction (Eq. 13). The last four, ``toe_K,
    toe_fraction, tail_K, tail_fraction``, shape the branches
    (:func:`smabundle.plant.phase.branch_knot`); 0 is the paper's linear branches.

    Returns
    -------
    (float, float, float)
        New temperature (C), new austenite fraction, tension of one wire (N).
    """
    rh0, rh1, rh2 = segment_rates(as_C, af_C, toe_K, toe_fraction, tail_K, tail_fraction)
    rc0, rc1, rc2 = segment_rates(mf_C, ms_C, toe_K, toe_fraction, tail_K, tail_fraction)
    q, inv_cap, ih0, ih1, ih2, ic0, ic1, ic2, _ = group_coefficients(
        wire_voltage_V, resistance_ohm, conductance_W_per_K, heat_capacity_J_per_K, latent_J,
        ambient_C, 1.0, area_m2, rh0, rh1, rh2, rc0, rc1, rc2, dt_s)
    icca = 1.0 / cc_austenite_Pa_per_K if cc_austenite_Pa_per_K > 0.0 else 0.0
    iccm = 1.0 / cc_martensite_Pa_per_K if cc_martensite_Pa_per_K > 0.0 else 0.0
    shaped = toe_K > 0.0 or tail_K > 0.0
    t_new, xi_new, _ = group_advance(
        temperature_C, fraction, displacement_m, heat_capacity_J_per_K, latent_J,
        as_C, af_C, ms_C, mf_C, rh0, rh1, rh2, rc0, rc1, rc2,
        q, inv_cap, ih0, ih1, ih2, ic0, ic1, ic2, 0.0,
        rest_strain, 1.0 / length_m, max_strain, youngs_austenite_Pa, youngs_martensite_Pa,
        icca, iccm, shaped, toe_K, toe_fraction, tail_K, tail_fraction)
    force = wire_force_N(displacement_m, xi_new, rest_strain, length_m, max_strain, area_m2,
                         youngs_austenite_Pa, youngs_martensite_Pa)  # Eq. (13)
    return t_new, xi_new, force


@numba.njit(cache=True)
def _group_coefficients_row(wire_voltage_V, groups, body, g, dt_s):
    return group_coefficients(
        wire_voltage_V, groups[g, G_RESISTANCE], groups[g, G_CONDUCTANCE], groups[g, G_HEAT_CAPACITY],
        groups[g, G_LATENT], body[B_AMBIENT], groups[g, G_COUNT], body[B_AREA],
        groups[g, G_RATE_H0], groups[g, G_RATE_H1], groups[g, G_RATE_H2],
        groups[g, G_RATE_C0], groups[g, G_RATE_C1], groups[g, G_RATE_C2], dt_s)


@numba.njit(cache=True)
def prepare_groups(voltage_V, groups, body, dt_s, coefficients):
    """Fill ``coefficients[g, K_*]`` for every group at bundle voltage ``voltage_V`` and step ``dt_s``."""
    vw = voltage_V / body[B_SERIES]
    for g in range(groups.shape[0]):
        c = _group_coefficients_row(vw, groups, body, g, dt_s)
        for j in range(N_COEFFICIENTS):
            coefficients[g, j] = c[j]


@numba.njit(cache=True)
def _advance_row(t, xi, x, groups, body, g, c0, c1, c2, c3, c4, c5, c6, c7, c8):
    """:func:`group_advance` of group ``g`` of a packed bundle: the same composition, the
    parameters read here (a call with few arguments, inlined)."""
    as_C = groups[g, G_AS]
    af_C = groups[g, G_AF]
    ms_C = groups[g, G_MS]
    mf_C = groups[g, G_MF]
    icca = body[B_INV_CC_AUSTENITE]
    iccm = body[B_INV_CC_MARTENSITE]
    if icca != 0.0 or iccm != 0.0:
        as_C, af_C, ms_C, mf_C = shifted_temperatures_C(
            x, xi, as_C, af_C, ms_C, mf_C, body[B_REST_STRAIN], body[B_INV_LENGTH], body[B_MAX_STRAIN],
            body[B_E_AUSTENITE], body[B_E_MARTENSITE], icca, iccm)
    if body[B_SHAPED] != 0.0:
        t_new, xi_new = thermal_core_shaped(
            t, xi, groups[g, G_HEAT_CAPACITY], c0, c1, groups[g, G_LATENT], as_C, af_C, ms_C, mf_C,
            body[B_TOE_K], body[B_TOE_FRACTION], body[B_TAIL_K], body[B_TAIL_FRACTION],
            groups[g, G_RATE_H0], groups[g, G_RATE_H1], groups[g, G_RATE_H2], c2, c3, c4,
            groups[g, G_RATE_C0], groups[g, G_RATE_C1], groups[g, G_RATE_C2], c5, c6, c7)
    else:
        t_new, xi_new = thermal_core(t, xi, groups[g, G_HEAT_CAPACITY], c0, c1, groups[g, G_LATENT],
                                     as_C, af_C, ms_C, mf_C, groups[g, G_RATE_H1], c3,
                                     groups[g, G_RATE_C1], c6)
    impulse = group_impulse(xi_new, x, c8, body[B_REST_STRAIN], body[B_INV_LENGTH],
                            body[B_MAX_STRAIN], body[B_E_AUSTENITE], body[B_E_MARTENSITE])
    return t_new, xi_new, impulse


@numba.njit(cache=True)
def bundle_substep(temperature_C, fraction, mech, voltage_V, groups, body, dt_s):
    """Advance one sample of the bundle by one physics step, in place.

    Thermal and phase first (Eq. 2, 4-5; transformation temperatures shifted by
    the wire stress at the start of the step), then the load (Eq. 13, 30-31)
    with the new fractions; see :func:`group_advance` and :func:`load_update`.
    Bit for bit one step of :func:`run_substeps` (which computes the constants of
    the step once for all its steps).

    Parameters
    ----------
    temperature_C, fraction : ndarray, shape (G,)
        Per-group wire temperature (C) and austenite fraction; updated.
    mech : ndarray, shape (2,)
        ``[position_m, velocity_m_per_s]`` of the load; updated.
    voltage_V : float
        Bundle voltage during the step (V).
    groups, body : ndarray
        From :func:`pack`.
    dt_s : float
        Physics step (s).
    """
    x = mech[M_POSITION]
    inv_m, dt_inv_m, limit, dt_mg = load_constants(body, dt_s)
    vw = voltage_V / body[B_SERIES]
    free = body[B_MASS] * mech[M_VELOCITY] - dt_mg  # m v0 + dt (F_t - m g), Eq. (31)
    for g in range(groups.shape[0]):
        c0, c1, c2, c3, c4, c5, c6, c7, c8 = _group_coefficients_row(vw, groups, body, g, dt_s)
        t_new, xi_new, impulse = _advance_row(temperature_C[g], fraction[g], x, groups, body, g,
                                              c0, c1, c2, c3, c4, c5, c6, c7, c8)
        temperature_C[g] = t_new
        fraction[g] = xi_new
        free += impulse  # Eq. (30)
    x1, v1 = load_update(x, free, inv_m, dt_inv_m, limit)  # Eq. (31)
    mech[M_POSITION] = x1
    mech[M_VELOCITY] = v1


@numba.njit(cache=True)
def _advance_linear_row(t, xi, x, groups, body, g, q, inv_cap, inv_h1, inv_c1, impulse_per_Pa):
    """:func:`_advance_row` of a bundle with the linear branches and no stress shift: the path
    :func:`group_advance` takes then, without its switches (small enough to be inlined)."""
    t_new, xi_new = thermal_core(t, xi, groups[g, G_HEAT_CAPACITY], q, inv_cap, groups[g, G_LATENT],
                                 groups[g, G_AS], groups[g, G_AF], groups[g, G_MS], groups[g, G_MF],
                                 groups[g, G_RATE_H1], inv_h1, groups[g, G_RATE_C1], inv_c1)
    impulse = group_impulse(xi_new, x, impulse_per_Pa, body[B_REST_STRAIN], body[B_INV_LENGTH],
                            body[B_MAX_STRAIN], body[B_E_AUSTENITE], body[B_E_MARTENSITE])
    return t_new, xi_new, impulse


@numba.njit(cache=True)
def is_linear(body):
    """True when the bundle has the paper's linear branches and no stress shift (the plain path)."""
    return body[B_SHAPED] == 0.0 and body[B_INV_CC_AUSTENITE] == 0.0 and body[B_INV_CC_MARTENSITE] == 0.0


@numba.njit(cache=True)
def run_prepared(temperature_C, fraction, mech, groups, body, coefficients, dt_s, n):
    """``n`` steps of :func:`bundle_substep` with the constants of :func:`prepare_groups`.

    The hot loop: no division; with one group the state stays in registers, and the
    linear-branch, unshifted bundle takes the plain path of :func:`group_advance`
    (the same numbers, without its switches).
    """
    G = groups.shape[0]
    m = body[B_MASS]
    inv_m, dt_inv_m, limit, dt_mg = load_constants(body, dt_s)
    x = mech[M_POSITION]
    v = mech[M_VELOCITY]
    linear = is_linear(body)
    if G == 1:
        c = coefficients
        t = temperature_C[0]
        xi = fraction[0]
        if linear:
            q, inv_cap, inv_h1, inv_c1, imp = c[0, K_Q], c[0, K_INV_CAP], c[0, K_INV_H1], c[0, K_INV_C1], c[0, K_IMPULSE]
            for _ in range(n):
                t, xi, impulse = _advance_linear_row(t, xi, x, groups, body, 0, q, inv_cap, inv_h1, inv_c1, imp)
                x, v = load_update(x, (m * v - dt_mg) + impulse, inv_m, dt_inv_m, limit)
        else:
            for _ in range(n):
                t, xi, impulse = _advance_row(t, xi, x, groups, body, 0, c[0, 0], c[0, 1], c[0, 2],
                                              c[0, 3], c[0, 4], c[0, 5], c[0, 6], c[0, 7], c[0, 8])
                x, v = load_update(x, (m * v - dt_mg) + impulse, inv_m, dt_inv_m, limit)
        temperature_C[0] = t
        fraction[0] = xi
    else:
        for _ in range(n):
            free = m * v - dt_mg
            for g in range(G):
                c = coefficients[g]
                if linear:
                    t_new, xi_new, impulse = _advance_linear_row(
                        temperature_C[g], fraction[g], x, groups, body, g, c[K_Q], c[K_INV_CAP],
                        c[K_INV_H1], c[K_INV_C1], c[K_IMPULSE])
                else:
                    t_new, xi_new, impulse = _advance_row(temperature_C[g], fraction[g], x, groups, body, g,
                                                          c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
                temperature_C[g] = t_new
                fraction[g] = xi_new
                free += impulse
            x, v = load_update(x, free, inv_m, dt_inv_m, limit)
    mech[M_POSITION] = x
    mech[M_VELOCITY] = v


@numba.njit(cache=True)
def run_substeps(temperature_C, fraction, mech, voltage_V, groups, body, dt_s, n):
    """``n`` calls of :func:`bundle_substep` at constant voltage (bit for bit; the constants once)."""
    coefficients = np.empty((groups.shape[0], N_COEFFICIENTS))
    prepare_groups(voltage_V, groups, body, dt_s, coefficients)
    run_prepared(temperature_C, fraction, mech, groups, body, coefficients, dt_s, n)


@numba.njit(cache=True)
def bundle_outputs(temperature_C, fraction, mech, voltage_V, groups, body, out):
    """Fill ``out`` (entries ``O_*``) with the measurable outputs of one sample.

    Displacement (m, upward positive, 0 at rest), velocity (m/s), reaction force
    on the load cell (N, the total wire tension), wire-count-weighted mean
    temperature (C) and austenite fraction, current (A) and power (W) at
    ``voltage_V``.
    """
    x = mech[M_POSITION]
    n_total = 0.0
    t_sum = 0.0
    xi_sum = 0.0
    for g in range(groups.shape[0]):
        n = groups[g, G_COUNT]
        n_total += n
        t_sum += n * temperature_C[g]
        xi_sum += n * fraction[g]
    out[O_DISPLACEMENT] = x
    out[O_VELOCITY] = mech[M_VELOCITY]
    out[O_FORCE] = total_wire_force_N(fraction, x, groups, body)
    out[O_TEMPERATURE] = t_sum / n_total
    out[O_FRACTION] = xi_sum / n_total
    out[O_CURRENT] = bundle_current_A(voltage_V, groups, body)
    out[O_POWER] = bundle_power_W(voltage_V, groups, body)


# ------------------------------------------------------------------------- checks


def check_voltage(voltage_V: float, limit_V: float, name: str = "voltage_V") -> float:
    """Refuse a bundle voltage that is not a finite number in ``[0, limit_V]``."""
    if isinstance(voltage_V, bool) or not isinstance(voltage_V, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name}={voltage_V!r} must be a number of volts")
    v = float(voltage_V)
    if not math.isfinite(v) or v < 0.0 or v > limit_V:
        raise ParameterError(
            f"{name}={voltage_V!r} must be within the rig's command range 0..{limit_V:g} V "
            f"(rig.voltage_limit_V)"
        )
    return v


def whole_steps(duration_s: float, step_s: float, name: str = "duration_s",
                what: str = "physics substeps") -> int:
    """The number of steps in ``duration_s``; refuse a non-positive or fractional count."""
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name}={duration_s!r} must be a number of seconds")
    d = float(duration_s)
    if not math.isfinite(d) or d <= 0.0:
        raise ParameterError(f"{name}={duration_s!r} must be a positive, finite number of seconds")
    n = round(d / step_s)
    if n < 1 or abs(n * step_s - d) > 1e-9 * max(d, step_s):
        raise ParameterError(
            f"{name}={duration_s!r} must be a whole number of {what} ({step_s:.6g} s each)"
        )
    return int(n)


# -------------------------------------------------------------------------- Plant


@dataclass(frozen=True)
class PlantOutputs:
    """What the sensors of the rig would see (SI)."""

    displacement_m: float
    force_N: float
    temperature_C: float
    austenite_fraction: float
    current_A: float
    power_W: float
    velocity_m_per_s: float


class Plant:
    """The nonlinear bundle as a small stateful object (the simulated rig's plant).

    Parameters
    ----------
    config : Config
        The resolved configuration; packed once here.

    Examples
    --------
    >>> from smabundle.params import PAPER
    >>> plant = Plant(PAPER)
    >>> plant.advance(0.0, PAPER.sim.control_period_s)
    >>> round(plant.outputs().force_N / PAPER.load.gravity_m_per_s2, 2)
    4.99
    """

    def __init__(self, config: Config) -> None:
        self.config = config
        self.packed = pack(config)
        self.dt_s = config.sim.substep_s
        self._limit_V = config.rig.voltage_limit_V
        self.temperature_C, self.fraction, self.mech = rest_state(self.packed)
        self._rest = rest_state(self.packed)
        self._out = np.zeros(N_OUTPUTS, dtype=np.float64)
        self.voltage_V = 0.0
        self.time_s = 0.0
        self._steps = 0

    def reset(self) -> None:
        """Back to rest at ambient, 0 V, t = 0."""
        self.temperature_C[:] = self._rest[0]
        self.fraction[:] = self._rest[1]
        self.mech[:] = self._rest[2]
        self.voltage_V = 0.0
        self._steps = 0
        self.time_s = 0.0

    def advance(self, voltage_V: float, duration_s: float) -> None:
        """Hold ``voltage_V`` for ``duration_s`` (a whole number of physics substeps).

        Raises
        ------
        ParameterError
            A voltage outside 0..``rig.voltage_limit_V`` or NaN; a duration that is
            not a positive whole number of substeps.
        """
        v = check_voltage(voltage_V, self._limit_V)
        n = whole_steps(duration_s, self.dt_s)
        run_substeps(self.temperature_C, self.fraction, self.mech, v, self.packed.groups,
                     self.packed.body, self.dt_s, n)
        self.voltage_V = v
        self._steps += n
        self.time_s = self._steps * self.dt_s

    def outputs(self) -> PlantOutputs:
        """Outputs now (current and power at the last applied voltage)."""
        bundle_outputs(self.temperature_C, self.fraction, self.mech, self.voltage_V,
                       self.packed.groups, self.packed.body, self._out)
        o = self._out
        return PlantOutputs(
            displacement_m=float(o[O_DISPLACEMENT]),
            force_N=float(o[O_FORCE]),
            temperature_C=float(o[O_TEMPERATURE]),
            austenite_fraction=float(o[O_FRACTION]),
            current_A=float(o[O_CURRENT]),
            power_W=float(o[O_POWER]),
            velocity_m_per_s=float(o[O_VELOCITY]),
        )
