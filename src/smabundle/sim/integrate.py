"""Fixed-step open-loop simulation of the nonlinear bundle.

Two clocks (STYLE #3): the control period ``1 / sim.control_rate_Hz`` holds the
voltage (zero-order hold) and is split into ``sim.substeps`` physics steps of
:func:`smabundle.plant.bundle_substep`. The whole driver loop is compiled.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numba
import numpy as np

from ..errors import ParameterError
from ..params import Config
from ..plant.bundle import (
    N_OUTPUTS,
    O_CURRENT,
    O_DISPLACEMENT,
    O_FORCE,
    O_FRACTION,
    O_POWER,
    O_TEMPERATURE,
    O_VELOCITY,
    bundle_outputs,
    bundle_substep,
    check_voltage,
    pack,
    rest_state,
    whole_steps,
)


@numba.njit(cache=True)
def run_openloop(temperature_C, fraction, mech, voltages_V, groups, body, dt_s, substeps, out):
    """Compiled driver: hold ``voltages_V[k]`` over control period ``k``.

    ``out`` has shape (len(voltages_V) + 1, N_OUTPUTS): row 0 the initial
    outputs, row k+1 the outputs at the end of period k (current and power at
    the voltage of period k).
    """
    row = np.empty(out.shape[1])
    v0 = voltages_V[0] if voltages_V.shape[0] > 0 else 0.0
    bundle_outputs(temperature_C, fraction, mech, v0, groups, body, row)
    out[0, :] = row
    for k in range(voltages_V.shape[0]):
        v = voltages_V[k]
        for _ in range(substeps):
            bundle_substep(temperature_C, fraction, mech, v, groups, body, dt_s)
        bundle_outputs(temperature_C, fraction, mech, v, groups, body, row)
        out[k + 1, :] = row


@dataclass(frozen=True)
class OpenLoopResult:
    """Time series of an open-loop run at the control rate (SI).

    ``voltage_V[k]`` is the voltage held from ``time_s[k]`` to ``time_s[k+1]``
    (the last entry repeats the last period's); the other series are the
    outputs at ``time_s[k]``.
    """

    time_s: np.ndarray
    voltage_V: np.ndarray
    displacement_m: np.ndarray
    velocity_m_per_s: np.ndarray
    force_N: np.ndarray
    temperature_C: np.ndarray
    austenite_fraction: np.ndarray
    current_A: np.ndarray
    power_W: np.ndarray
    gravity_m_per_s2: float
    group_temperature_C: np.ndarray  # per-group temperatures at the end (C)
    group_fraction: np.ndarray  # per-group austenite fractions at the end

    _COLUMNS = (
        ("time_s", 1.0),
        ("voltage_V", 1.0),
        ("displacement_mm", 1e3),
        ("velocity_mm_per_s", 1e3),
        ("force_N", 1.0),
        ("temperature_C", 1.0),
        ("austenite_fraction", 1.0),
        ("current_A", 1.0),
        ("power_W", 1.0),
    )

    @property
    def force_kg(self) -> np.ndarray:
        """The reaction force as the paper plots it, ``F / g`` (kg)."""
        return self.force_N / self.gravity_m_per_s2

    def final(self) -> dict[str, float]:
        """Final values with the CLI's JSON keys (mm, kg for display)."""
        return {
            "time_s": float(self.time_s[-1]),
            "temperature_C": float(self.temperature_C[-1]),
            "austenite_fraction": float(self.austenite_fraction[-1]),
            "displacement_mm": float(self.displacement_m[-1] * 1e3),
            "force_kg": float(self.force_kg[-1]),
            "current_A": float(self.current_A[-1]),
            "power_W": float(self.power_W[-1]),
        }

    def to_csv(self, path: str | Path) -> Path:
        """Write the series as CSV (mm for displacement and velocity, SI otherwise)."""
        p = Path(path)
        series = {
            "time_s": self.time_s,
            "voltage_V": self.voltage_V,
            "displacement_mm": self.displacement_m,
            "velocity_mm_per_s": self.velocity_m_per_s,
            "force_N": self.force_N,
            "temperature_C": self.temperature_C,
            "austenite_fraction": self.austenite_fraction,
            "current_A": self.current_A,
            "power_W": self.power_W,
        }
        with p.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow([name for name, _ in self._COLUMNS])
            cols = [series[name] * scale for name, scale in self._COLUMNS]
            for row in zip(*cols):
                writer.writerow([repr(float(v)) for v in row])
        return p


def _voltage_schedule(config: Config, voltage_V, n_periods: int) -> np.ndarray:
    limit = config.rig.voltage_limit_V
    tc = config.sim.control_period_s
    if callable(voltage_V):
        volts = np.empty(n_periods)
        for k in range(n_periods):
            t = k * tc
            volts[k] = check_voltage(voltage_V(t), limit, name=f"voltage_V(t={t:g} s)")
        return volts
    return np.full(n_periods, check_voltage(voltage_V, limit))


def simulate_openloop(
    config: Config, voltage_V: float | Callable[[float], float], duration_s: float
) -> OpenLoopResult:
    """Drive the bundle from rest at ambient with a voltage, open loop.

    Parameters
    ----------
    config : Config
        Resolved configuration (rates from ``config.sim``).
    voltage_V : float or callable
        Bundle voltage (V), constant, or a function of time ``t`` (s) sampled at
        the start of every control period and held over it.
    duration_s : float
        Length of the run (s): a positive whole number of control periods.

    Returns
    -------
    OpenLoopResult

    Raises
    ------
    ParameterError
        A voltage outside 0..``rig.voltage_limit_V`` or NaN; a duration that is
        not positive or not a whole number of control periods.

    Examples
    --------
    >>> from smabundle.params import PAPER
    >>> r = simulate_openloop(PAPER, 0.0, 0.05)
    >>> r.time_s.shape
    (11,)
    """
    tc = config.sim.control_period_s
    n_periods = whole_steps(duration_s, tc, what="control periods")
    volts = _voltage_schedule(config, voltage_V, n_periods)
    packed = pack(config)
    temperature, fraction, mech = rest_state(packed)
    out = np.empty((n_periods + 1, N_OUTPUTS))
    run_openloop(temperature, fraction, mech, volts, packed.groups, packed.body,
                 config.sim.substep_s, config.sim.substeps, out)
    if not np.all(np.isfinite(out)):  # pragma: no cover - guards a numerical blow-up
        raise ParameterError("the simulation diverged; check sim.substeps and the moduli")
    return OpenLoopResult(
        time_s=np.arange(n_periods + 1) * tc,
        voltage_V=np.append(volts, volts[-1]),
        displacement_m=out[:, O_DISPLACEMENT].copy(),
        velocity_m_per_s=out[:, O_VELOCITY].copy(),
        force_N=out[:, O_FORCE].copy(),
        temperature_C=out[:, O_TEMPERATURE].copy(),
        austenite_fraction=out[:, O_FRACTION].copy(),
        current_A=out[:, O_CURRENT].copy(),
        power_W=out[:, O_POWER].copy(),
        gravity_m_per_s2=config.load.gravity_m_per_s2,
        group_temperature_C=temperature,
        group_fraction=fraction,
    )


__all__ = ["OpenLoopResult", "run_openloop", "simulate_openloop"]
