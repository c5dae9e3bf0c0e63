"""The observer-based servo of Lee & Mavroidis (2002), Eq. (15)-(19), as a runtime object.

Example
-------
>>> from smabundle.control import make_controller      # doctest: +SKIP
>>> servo = make_controller("lqr")                       # doctest: +SKIP
>>> servo.reset(); volts = servo.step(0.0, 1e-3)         # doctest: +SKIP
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DesignError
from . import kernels


def _as_vector(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.size != n:
        raise DesignError(f"design.{name} has {arr.size} entries, expected {n} for an {n}-state design")
    flat = arr.reshape(n)
    if not np.all(np.isfinite(flat)):
        raise DesignError(f"design.{name}={flat.tolist()} must be finite")
    return flat.copy()


def servo_params(design) -> np.ndarray:
    """Pack a ControllerDesign into the flat ``params`` array of :func:`kernels.servo_step`.

    Parameters
    ----------
    design
        Any object with ``Ad, Bd, Cd, Dd, K, L, T_prime_C, Ts_s, amplifier_gain,
        voltage_limit_V`` and ``servo(y_d_mm) -> (x_ss, u_ss)`` (Eq. 18), such as
        :class:`smabundle.design.calibration.ControllerDesign`.

    Raises
    ------
    DesignError
        Inconsistent shapes, ``Dd != 0`` (the current estimator of Eq. 16 would
        need ``u[n+1]`` before it is computed), a non-linear servo map, or a
        first-order offset ``C T'`` that cannot be formed.
    """
    Ad = np.atleast_2d(np.asarray(design.Ad, dtype=np.float64))
    n = Ad.shape[0]
    if Ad.shape != (n, n):
        raise DesignError(f"design.Ad has shape {Ad.shape}, expected a square matrix")
    Bd = _as_vector("Bd", design.Bd, n)
    Cd = _as_vector("Cd", design.Cd, n)
    K = _as_vector("K", design.K, n)
    L = _as_vector("L", design.L, n)
    Dd = float(np.asarray(design.Dd, dtype=np.float64).reshape(-1)[0])
    if Dd != 0.0:
        raise DesignError(f"design.Dd={Dd!r}: the runtime servo needs a strictly proper model (Dd = 0)")
    if n != 1:
        raise DesignError(
            f"design has {n} states; the offset C T' of Eq. (40)-(42) is defined for the "
            "first-order model of Eq. (37) only"
        )
    x1, u1 = design.servo(1.0)
    x2, u2 = design.servo(2.0)
    Nx = _as_vector("servo(1)[0]", x1, n)
    Nu = float(np.asarray(u1, dtype=np.float64).reshape(-1)[0])
    if not (
        np.allclose(_as_vector("servo(2)[0]", x2, n), 2 * Nx, rtol=1e-9, atol=0)
        and math.isclose(float(np.asarray(u2).reshape(-1)[0]), 2 * Nu, rel_tol=1e-9)
    ):
        raise DesignError("design.servo(y_d) is not linear in y_d, as Eq. (18) requires")
    gain = float(design.amplifier_gain)
    limit = float(design.voltage_limit_V)
    if not (gain > 0 and limit > 0):
        raise DesignError(f"design.amplifier_gain={gain!r} and voltage_limit_V={limit!r} must be positive")
    y_offset_mm = float(Cd[0] * float(design.T_prime_C))  # Eq. (40): C T'
    p = np.empty(kernels.servo_param_size(n))
    ad, bd, cd, k, el, nx, sc = kernels.servo_offsets(n)
    p[0] = n
    p[ad:bd] = Ad.reshape(-1)
    p[bd:cd] = Bd
    p[cd:k] = Cd
    p[k:el] = K
    p[el:nx] = L
    p[nx:sc] = Nx
    p[sc] = Nu
    p[sc + 1] = y_offset_mm
    p[sc + 2] = limit / gain  # command_max_V (3 V for the paper)
    p[sc + 3] = gain
    return p


class ObserverServo:
    """Observer-based servo: Eq. (15)-(19) with the offset T' of Eq. (41)-(42).

    Each :meth:`step` runs the current estimator of Eq. (16) fed with the input
    actually applied at the previous tick (after the one-way limit and the
    saturation), the feed-forward ``x_ss, u_ss`` of Eq. (18) and the state
    feedback of Eq. (15) on the deviations of Eq. (19). The input of the design
    model is ``u = command**2`` (Eq. 37) with ``command = V / amplifier_gain``
    clipped to ``[0, voltage_limit_V / amplifier_gain]``.

    Parameters
    ----------
    design
        A ControllerDesign (see :func:`servo_params`).
    name : str
        Label (``"lqr"``, ``"h2"``).

    Attributes
    ----------
    params, state : numpy.ndarray
        The flat float64 arrays the numba kernel updates (layout in
        :mod:`smabundle.control.kernels`); ``kind`` is ``kernels.KIND_SERVO``.
    Ts_s : float
        The sample period the design was discretized at; call :meth:`step` at it.
    """

    kind = kernels.KIND_SERVO

    def __init__(self, design, name: str = "servo") -> None:
        self.name = name
        self.design = design
        self.Ts_s = float(design.Ts_s)
        self.params = servo_params(design)
        self.n = int(self.params[0])
        self.state = np.zeros(kernels.servo_state_size(self.n))
        self.reset()

    def reset(self) -> None:
        """Estimator at ambient (``xhat = 0``); nothing applied yet."""
        kernels.servo_reset(self.params, self.state)

    def step(self, position_m: float, reference_m: float) -> float:
        """One control period: measured displacement and reference (m) -> bundle voltage (V)."""
        return kernels.servo_step(self.params, self.state, float(position_m), float(reference_m))

    # read-outs of the last tick (no allocation)
    @property
    def x_hat(self) -> float:
        """Estimated state ``T - T_inf`` (K), first entry."""
        return float(self.state[0])

    @property
    def estimation_error_mm(self) -> float:
        """Measured minus estimated output of the last tick, mm (the paper's Fig. 4)."""
        return float(self.state[2 * self.n + kernels.SERVO_S_EST_ERROR])

    @property
    def estimate_m(self) -> float:
        """Estimated displacement of the last tick, m: ``Cd xhat - C T'`` (Eq. 39)."""
        return float(self.state[2 * self.n + kernels.SERVO_S_Y_HAT]) * 1e-3

    @property
    def u_applied(self) -> float:
        """The design input actually applied at the last tick, ``command**2`` (V^2)."""
        return float(self.state[2 * self.n + kernels.SERVO_S_U_APPLIED])

    @property
    def y_offset_mm(self) -> float:
        """The offset ``C T'`` of Eq. (40)-(41), mm."""
        _, _, _, _, _, _, sc = kernels.servo_offsets(self.n)
        return float(self.params[sc + 1])

    def __repr__(self) -> str:
        return f"ObserverServo(name={self.name!r}, K={self.design.K!r}, L={self.design.L!r})"
