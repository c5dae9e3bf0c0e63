"""PID baseline with anti-windup, the paper's comparison for the LQR and H2 servos.

The law is :func:`smabundle.control.kernels.pid_step`: ``V = kp e + I + kd d`` on
the position error in mm, derivative on the measurement, output clipped to the
one-way range ``[0, voltage_limit_V]`` and conditional-integration anti-windup.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from . import kernels


@dataclass(frozen=True)
class PIDGains:
    """PID gains on the position error (mm) giving the bundle voltage (V).

    Attributes
    ----------
    kp_V_per_mm, ki_V_per_mm_s, kd_V_s_per_mm : float
        Proportional, integral and derivative gains.
    derivative_tau_s : float
        Time constant of the first-order filter on the derivative.
    """

    kp_V_per_mm: float
    ki_V_per_mm_s: float
    kd_V_s_per_mm: float = 0.0
    derivative_tau_s: float = 0.02

    def __post_init__(self) -> None:
        for name in ("kp_V_per_mm", "ki_V_per_mm_s", "kd_V_s_per_mm", "derivative_tau_s"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ParameterError(f"pid.{name}={value!r} must be a finite number >= 0")


#: Gains tuned on the simulated 1 mm step of the ``paper`` configuration by
#: :func:`smabundle.experiments.tuning.tune_pid`: a 21 x 21 logarithmic grid,
#: kp 1-300 V/mm, ki 1-3000 V/(mm s), kd = 0, keeping the smallest ITAE of the
#: 10 s step (noise on) with overshoot <= 10 % and steady-state error <= 2 %.
#: Found on 2026-12-13 on the calibrated ``paper`` bundle (12 wire groups, shaped
#: branches, see docs/reproduction.md): kp = 300, ki = 1347 -> ITAE 0.820 mm s^2,
#: overshoot 0.36 %, sse +0.09 %, rise 0.439 s (68 of 441 grid points admissible;
#: kp sits at the top of the grid: a stiffer PID is limited by the 30 V saturation,
#: not by stability). Re-run ``python -m smabundle.experiments.tuning`` after a
#: change of the plant model and update these numbers.
TUNED_PAPER_GAINS = PIDGains(kp_V_per_mm=300.0, ki_V_per_mm_s=1347.0, kd_V_s_per_mm=0.0)


class PID:
    """Runtime PID: ``reset()``, ``step(position_m, reference_m) -> bundle_voltage_V``.

    Parameters
    ----------
    gains : PIDGains
    Ts_s : float
        Control period, s.
    voltage_limit_V : float
        Upper output limit (30 V for the paper); the lower one is 0 V (one-way).
    """

    kind = kernels.KIND_PID

    def __init__(self, gains: PIDGains, Ts_s: float, voltage_limit_V: float, name: str = "pid") -> None:
        if not (isinstance(Ts_s, (int, float)) and math.isfinite(Ts_s) and Ts_s > 0):
            raise ParameterError(f"pid Ts_s={Ts_s!r} must be a positive number of seconds")
        if not (isinstance(voltage_limit_V, (int, float)) and math.isfinite(voltage_limit_V) and voltage_limit_V > 0):
            raise ParameterError(f"pid voltage_limit_V={voltage_limit_V!r} must be positive")
        self.name = name
        self.gains = gains
        self.Ts_s = float(Ts_s)
        p = np.empty(kernels.PID_PARAM_SIZE)
        p[kernels.PID_P_KP] = gains.kp_V_per_mm
        p[kernels.PID_P_KI] = gains.ki_V_per_mm_s
        p[kernels.PID_P_KD] = gains.kd_V_s_per_mm
        p[kernels.PID_P_TS] = self.Ts_s
        p[kernels.PID_P_TAU] = gains.derivative_tau_s
        p[kernels.PID_P_VMAX] = float(voltage_limit_V)
        self.params = p
        self.state = np.zeros(kernels.PID_STATE_SIZE)

    def reset(self) -> None:
        """Zero the integral and the derivative filter."""
        kernels.pid_reset(self.params, self.state)

    def step(self, position_m: float, reference_m: float) -> float:
        """One control period: measured displacement and reference (m) -> bundle voltage (V)."""
        return kernels.pid_step(self.params, self.state, float(position_m), float(reference_m))

    @property
    def integral_V(self) -> float:
        return float(self.state[kernels.PID_S_INTEGRAL])

    def __repr__(self) -> str:
        return f"PID({self.gains!r}, Ts_s={self.Ts_s!r})"
