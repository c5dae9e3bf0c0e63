"""Wire force and load dynamics, Eq. (13) and (30)-(36).

Kinematics (Eq. 10-12, 32-33): the load hangs from the bundle; ``x`` is its
displacement, upward positive, zero at rest at ambient. All wires share the
plates, so every wire has the total strain ``eps = eps0 - x / L0`` (``eps0``: the
total strain at rest, Eq. 32). The transformation strain is ``eps_t = H (1 - xi_a)``
(Eq. 12), the elastic strain ``eps_e = eps - eps_t`` (Eq. 11), and a wire pulls with

    F_w = A [E_M + xi_a (E_A - E_M)] max(eps_e, 0)                     # Eq. (13), (30)

(tension only: a slack wire carries nothing). The load obeys Eq. (31):

    m x'' = F_t - m g - F_f,   F_t = sum of wire forces,   F_f = c x' + F_c sign(x')

At rest at ambient ``F_t = m g`` (Eq. 35), which fixes ``eps0``.
The linearised load-wire mode has ``omega^2 = k / m`` with
``k = n A E(xi) / L0``: 20 Hz martensite, 33 Hz austenite for the paper's rig.

The integrator step :func:`load_step` is semi-implicit (symplectic) Euler, with
the viscous damping implicit and the Coulomb friction as a set-valued implicit
term (stick when the friction can hold the load): stable for ``omega dt < 2``
(at 10 kHz, ``omega dt`` ~ 0.02), first order. The bundle's hot loops run the
same step with its constants hoisted (:func:`smabundle.plant.bundle.load_update`).
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def youngs_modulus_Pa(fraction: float, youngs_austenite_Pa: float,
                      youngs_martensite_Pa: float) -> float:
    """``E = E_M + xi_a (E_A - E_M)``, Eq. (7), (13) (Pa)."""
    return youngs_martensite_Pa + fraction * (youngs_austenite_Pa - youngs_martensite_Pa)


@numba.njit(cache=True)
def elastic_strain(displacement_m: float, fraction: float, rest_strain: float,
                   length_m: float, max_strain: float) -> float:
    """``eps_e = eps0 - x / L0 - H (1 - xi_a)``, Eq. (11)-(12), (33)."""
    return rest_strain - displacement_m / length_m - max_strain * (1.0 - fraction)


@numba.njit(cache=True)
def wire_force_N(displacement_m: float, fraction: float, rest_strain: float, length_m: float,
                 max_strain: float, area_m2: float, youngs_austenite_Pa: float,
                 youngs_martensite_Pa: float) -> float:
    """Tension of one wire (N), Eq. (13) and (30); 0 when slack.

    Parameters
    ----------
    displacement_m : float
        Load displacement, upward positive (m).
    fraction : float
        Austenite fraction of the wire.
    rest_strain : float
        Total strain ``eps0`` at rest (Eq. 32).
    length_m, max_strain, area_m2 : float
        ``L0`` (m), ``H``, the wire cross-section ``A`` (m^2).
    youngs_austenite_Pa, youngs_martensite_Pa : float
        ``E_A``, ``E_M`` (Pa).
    """
    eps_e = elastic_strain(displacement_m, fraction, rest_strain, length_m, max_strain)
    if eps_e <= 0.0:
        return 0.0
    return area_m2 * youngs_modulus_Pa(fraction, youngs_austenite_Pa, youngs_martensite_Pa) * eps_e


@numba.njit(cache=True)
def wire_stiffness_N_per_m(fraction: float, length_m: float, area_m2: float,
                           youngs_austenite_Pa: float, youngs_martensite_Pa: float) -> float:
    """Axial stiffness ``A E(xi) / L0`` of one taut wire (N/m)."""
    return area_m2 * youngs_modulus_Pa(fraction, youngs_austenite_Pa, youngs_martensite_Pa) / length_m


@numba.njit(cache=True)
def load_acceleration(wire_force_total_N: float, velocity_m_per_s: float, mass_kg: float,
                      gravity_m_per_s2: float, damping_N_s_per_m: float,
                      coulomb_N: float) -> float:
    """Load acceleration (m/s^2) from Eq. (31), ``x'' = (F_t - m g - F_f) / m``.

    ``F_f = c x' + F_c sign(x')``; at zero velocity the Coulomb term is taken as 0
    (the explicit form; :func:`load_step` treats sticking properly).
    """
    friction = damping_N_s_per_m * velocity_m_per_s
    if velocity_m_per_s > 0.0:
        friction += coulomb_N
    elif velocity_m_per_s < 0.0:
        friction -= coulomb_N
    return (wire_force_total_N - mass_kg * gravity_m_per_s2 - friction) / mass_kg


@numba.njit(cache=True)
def load_step(displacement_m: float, velocity_m_per_s: float, wire_force_total_N: float,
              mass_kg: float, gravity_m_per_s2: float, damping_N_s_per_m: float,
              coulomb_N: float, dt_s: float):
    """One semi-implicit Euler step of the load, Eq. (31).

    ``v1 = v0 + dt (F_t(x0) - m g - c v1 - F_c s(v1)) / m`` with ``s`` the
    set-valued sign (the load sticks if the friction can hold it), then
    ``x1 = x0 + dt v1``.

    Returns
    -------
    (float, float)
        New displacement (m) and velocity (m/s).
    """
    free = mass_kg * velocity_m_per_s + dt_s * (wire_force_total_N - mass_kg * gravity_m_per_s2)
    limit = dt_s * coulomb_N
    if free > limit:
        free -= limit
    elif free < -limit:
        free += limit
    else:
        free = 0.0
    v1 = free / (mass_kg + dt_s * damping_N_s_per_m)
    return displacement_m + dt_s * v1, v1


@numba.njit(cache=True)
def rest_strain_homogeneous(load_N: float, wire_count: float, area_m2: float,
                            fraction: float, max_strain: float, youngs_austenite_Pa: float,
                            youngs_martensite_Pa: float) -> float:
    """``eps0 = eps0_e + H (1 - xi0)`` with ``m g = A' E eps0_e``, Eq. (35)."""
    e = youngs_modulus_Pa(fraction, youngs_austenite_Pa, youngs_martensite_Pa)
    return load_N / (wire_count * area_m2 * e) + max_strain * (1.0 - fraction)
