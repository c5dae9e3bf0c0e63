"""The linear design model of Eq. (37)-(41) and its zero-order-hold discretization.

State ``x = T - T_inf`` (K), input ``u = command_V**2`` with the command the
amplifier input (bundle voltage / ``rig.amplifier_gain``, 0-3 V for the paper),
output ``y`` in mm:

    x' = A x + B u,   A = -h Aa / (rho c Vv),   B = g_u / (rho c Vv R)     # Eq. (37)
    y  = C x,         C = L0 H / (Af - As)                                 # Eq. (38)-(40)

``Aa``, ``Vv`` and ``R`` are the bundle's total surface, volume and resistance
(``A`` is the same per wire). ``g_u`` is the factor from ``u`` to the squared
bundle voltage: physics gives ``Ka**2`` (``V = Ka command``, ``Pe = V^2 / R``), the
default here; the paper prints ``Ka`` (docs/model.md), available as
``input_gain=config.rig.amplifier_gain``.

The offset ``T'`` (Eq. 39, 41-42) maps a desired displacement to the model
output, ``y = y_o + C T'``; the paper chose ``T' = 25`` experimentally.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .params import Config


@dataclass(frozen=True)
class LinearModel:
    """Continuous design model, Eq. (37)-(40).

    Attributes
    ----------
    A, B, C, D : ndarray, shape (1, 1)
        ``A`` (1/s), ``B`` (K/(s V^2)), ``C`` (mm/K), ``D`` (mm/V^2, zero).
    T_prime_C : float
        The offset ``T'`` of Eq. (39)-(42) (K, "25 C" in the paper).
    heat_transfer_W_per_m2K, resistance_ohm, specific_heat_J_per_kgK : float
        The ``h``, bundle ``R`` and ``c`` used.
    heat_capacity_J_per_K : float
        ``rho c Vv`` of the whole bundle (J/K).
    conductance_W_per_K : float
        ``h Aa`` of the whole bundle (W/K).
    input_gain : float
        ``g_u`` in ``B``: squared bundle voltage per unit ``u`` (``Ka**2`` by default).
    amplifier_gain : float
        ``Ka`` of the rig.
    output_gain_mm_per_K : float
        ``C`` (mm/K).
    ambient_C : float
        ``T_inf`` (C).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    T_prime_C: float
    heat_transfer_W_per_m2K: float
    resistance_ohm: float
    specific_heat_J_per_kgK: float
    heat_capacity_J_per_K: float
    conductance_W_per_K: float
    input_gain: float
    amplifier_gain: float
    output_gain_mm_per_K: float
    ambient_C: float

    @property
    def time_constant_s(self) -> float:
        """``-1 / A`` (s)."""
        return -1.0 / float(self.A[0, 0])

    @property
    def dc_gain_mm_per_V2(self) -> float:
        """Steady output per unit input, ``-C B / A`` (mm/V^2)."""
        return float(-self.C[0, 0] * self.B[0, 0] / self.A[0, 0])

    @property
    def output_offset_mm(self) -> float:
        """``C T'`` (mm), Eq. (39)-(41)."""
        return float(self.C[0, 0] * self.T_prime_C)


@dataclass(frozen=True)
class DiscreteModel:
    """Zero-order-hold model, Eq. (14): ``x[n+1] = Ad x + Bd u``, ``y = Cd x + Dd u``."""

    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    Ts_s: float


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name}={value!r} must be a number")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{name}={value!r} must be a positive, finite number")
    return v


def design_model(
    config: Config,
    *,
    heat_capacity: str = "transforming",
    output_gain_mm_per_K: float | None = None,
    T_prime_C: float = 25.0,
    h_W_per_m2K: float | None = None,
    resistance_ohm: float | None = None,
    input_gain: float | None = None,
) -> LinearModel:
    """The design model of Eq. (37)-(41) from the parameters.

    Parameters
    ----------
    config : Config
        Resolved configuration.
    heat_capacity : {"transforming", "single"}
        ``c`` in Eq. (37): 2695 J/(kg K) (inside the band, default) or 235.
    output_gain_mm_per_K : float, optional
        ``C`` (mm/K); default ``L0 H / (Af - As)`` = 1.525 mm/K (Eq. 39).
    T_prime_C : float
        ``T'`` of Eq. (42), 25 by default (the paper's experimental choice).
    h_W_per_m2K, resistance_ohm : float, optional
        Override ``h`` and the bundle resistance (default: the configuration's).
    input_gain : float, optional
        Squared bundle voltage per unit ``u``; default ``rig.amplifier_gain**2``.

    Returns
    -------
    LinearModel

    Examples
    --------
    >>> from smabundle.params import PAPER
    >>> round(float(design_model(PAPER).C[0, 0]), 3)
    1.525
    """
    w = config.wire
    if heat_capacity == "transforming":
        c = w.specific_heat_transforming_J_per_kgK
    elif heat_capacity == "single":
        c = w.specific_heat_J_per_kgK
    else:
        raise ParameterError(
            f"heat_capacity={heat_capacity!r} must be 'transforming' or 'single'"
        )
    h = config.thermal.heat_transfer_W_per_m2K if h_W_per_m2K is None else _positive(
        "h_W_per_m2K", h_W_per_m2K
    )
    r = config.bundle_resistance_ohm if resistance_ohm is None else _positive(
        "resistance_ohm", resistance_ohm
    )
    ka = config.rig.amplifier_gain
    gu = ka * ka if input_gain is None else _positive("input_gain", input_gain)
    if output_gain_mm_per_K is None:
        cy = w.length_m * w.max_transformation_strain / (w.austenite_finish_C - w.austenite_start_C) * 1e3
    else:
        cy = _positive("output_gain_mm_per_K", output_gain_mm_per_K)
    if isinstance(T_prime_C, bool) or not isinstance(T_prime_C, (int, float)) or not math.isfinite(T_prime_C):
        raise ParameterError(f"T_prime_C={T_prime_C!r} must be a finite number")
    capacity = w.density_kg_per_m3 * config.volume_total_m3 * c  # rho c Vv (J/K)
    conductance = h * config.surface_area_total_m2  # h Aa (W/K)
    A = np.array([[-conductance / capacity]])  # Eq. (37)
    B = np.array([[gu / (capacity * r)]])  # Eq. (37)
    C = np.array([[cy]])  # Eq. (39)
    D = np.zeros((1, 1))
    return LinearModel(
        A=A, B=B, C=C, D=D, T_prime_C=float(T_prime_C), heat_transfer_W_per_m2K=float(h),
        resistance_ohm=float(r), specific_heat_J_per_kgK=float(c), heat_capacity_J_per_K=capacity,
        conductance_W_per_K=conductance, input_gain=float(gu), amplifier_gain=float(ka),
        output_gain_mm_per_K=float(cy), ambient_C=config.thermal.ambient_C,
    )


def discretize(model: LinearModel, Ts_s: float) -> DiscreteModel:
    """Exact zero-order-hold discretization at the period ``Ts_s`` (Eq. 14).

    ``[[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] Ts)``, ``Cd = C``, ``Dd = D``.

    Parameters
    ----------
    model : LinearModel
        Continuous model (any ``A`` (n, n), ``B`` (n, m), ``C`` (p, n), ``D`` (p, m)).
    Ts_s : float
        Sample period (s), 0.005 for the paper's 200 Hz.
    """
    from scipy.linalg import expm

    ts = _positive("Ts_s", Ts_s)
    A = np.atleast_2d(np.asarray(model.A, dtype=float))
    B = np.atleast_2d(np.asarray(model.B, dtype=float))
    n, m = A.shape[0], B.shape[1]
    if A.shape != (n, n) or B.shape[0] != n:
        raise ParameterError(f"A {A.shape} must be square and B {B.shape} must have {n} rows")
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * ts)
    return DiscreteModel(
        Ad=E[:n, :n].copy(), Bd=E[:n, n:].copy(),
        Cd=np.array(model.C, dtype=float, copy=True), Dd=np.array(model.D, dtype=float, copy=True),
        Ts_s=ts,
    )
