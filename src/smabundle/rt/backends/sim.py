"""The simulated rig: the nonlinear plant and its signal chain, advanced in real time.

:class:`SimRig` is the rig itself (plant of :mod:`smabundle.plant`, amplifier, position
transducer, load cell and current shunt of :mod:`smabundle.sim.sensors`): it holds the
applied voltage and, when sampled at clock time ``t``, first advances the plant to ``t``
by whole physics substeps (the fraction of a substep left over is carried to the next
sample, so no time is lost). Both the in-process :class:`SimBackend` and the serial rig
firmware (:mod:`smabundle.rt.firmware`) put a ``SimRig`` behind their interface.

The sensor readings are the raw (unfiltered) ones: the real-time loop filters them, as it
does for a real rig.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import ConfigError
from ...params import Config
from .base import Backend, Sample

#: Longest stretch a single sample advances the plant, s (a stalled host resumes from
#: here: the plant is advanced in chunks so one sample never costs more than this).
_MAX_CHUNK_S = 1.0


class SimRig:
    """Plant + amplifier + sensors with a clock-driven time base.

    Parameters
    ----------
    config : Config
        Plant, rig and sensor parameters. The physics substep is
        ``config.sim.substep_s``.
    seed : int, optional
        Sensor noise and linearity seed (default ``config.sensors.seed``).
    noise : bool
        False: noise-free sensors (the static linearity error stays).
    """

    def __init__(self, config: Config, seed: int | None = None, noise: bool = True) -> None:
        from ...plant import Plant
        from ...sim import sensors as sn

        self._sn = sn
        self.config = config
        self.plant = Plant(config)
        self.dt_s = self.plant.dt_s
        self.seed = config.sensors.seed if seed is None else int(seed)
        self.sp = sn.sensor_params(config, self.seed, noise)
        self.ap = sn.amplifier_params(config)
        self.limit_V = config.rig.voltage_limit_V
        self._rng = np.random.default_rng([self.seed, 0x5E45])
        self._z = np.zeros(3)
        # warm up: load the compiled physics and sensor functions now, not in the first tick
        self.reset(0.0)
        self.sample(10 * self.dt_s)
        self.reset(0.0)

    def reset(self, t_s: float) -> None:
        """Back to rest at 0 V; the rig's time base starts at clock time ``t_s``."""
        self.plant.reset()
        self._rng = np.random.default_rng([self.seed, 0x5E45])
        self.voltage_V = 0.0
        self._t_s = float(t_s)
        self._carry_s = 0.0
        self.samples = 0

    @property
    def time_s(self) -> float:
        """Simulated time since reset, s."""
        return self.plant.time_s

    def apply(self, request_V: float) -> float:
        """Set the voltage request (clamped to 0..voltage limit, NaN -> 0); returns the applied volts."""
        v = float(request_V)
        if not math.isfinite(v) or v <= 0.0:
            v = 0.0
        v = self._sn.amplifier_output_V(self.ap, min(v, self.limit_V))
        self.voltage_V = min(v, self.limit_V)
        return self.voltage_V

    def advance_to(self, t_s: float) -> None:
        """Advance the plant, holding the applied voltage, up to clock time ``t_s``."""
        elapsed = t_s - self._t_s + self._carry_s
        self._t_s = t_s
        # whole substeps; a hair of float rounding (1e-6 substep) does not cost a substep
        n = int(elapsed / self.dt_s + 1e-6) if elapsed > 0 else 0
        self._carry_s = max(elapsed - n * self.dt_s, 0.0) if elapsed > 0 else 0.0
        chunk = max(1, int(_MAX_CHUNK_S / self.dt_s))
        while n > 0:
            m = min(n, chunk)
            self.plant.advance(self.voltage_V, m * self.dt_s)
            n -= m

    def sample(self, t_s: float) -> tuple[float, float, float]:
        """Raw ``(position_m, force_N, current_A)`` at clock time ``t_s`` (tared position)."""
        sn = self._sn
        self.advance_to(t_s)
        out = self.plant.outputs()
        z = self._rng.standard_normal(out=self._z)
        self.samples += 1
        return (
            sn.measure_position_m(self.sp, out.displacement_m, z[0]),
            sn.measure_force_N(self.sp, out.force_N, z[1]),
            sn.measure_current_A(self.sp, out.current_A, z[2]),
        )


class SimBackend(Backend):
    """In-process simulated rig, advanced by the loop's clock.

    With :class:`~smabundle.rt.clock.MonotonicClock` the plant runs in real time; with
    :class:`~smabundle.rt.clock.FakeClock` it advances exactly one period per tick (a
    deterministic, sleep-free run for tests).

    Parameters
    ----------
    config : Config
    clock
        The loop's clock (``now()``).
    seed : int, optional
        Sensor noise seed.
    noise : bool
        Sensor noise on or off.
    faults : SensorFaults, optional
        Sensor fault injection (:class:`smabundle.rt.firmware.SensorFaults`).
    """

    name = "sim"

    def __init__(self, config: Config, clock, seed: int | None = None, noise: bool = True, faults=None) -> None:
        if clock is None or not hasattr(clock, "now"):
            raise ConfigError("the sim backend needs a clock with now()")
        self.rig = SimRig(config, seed, noise)
        self.clock = clock
        self.faults = faults
        self._open = False

    def open(self) -> None:
        self.rig.reset(self.clock.now())
        self._open = True

    def read(self) -> Sample:
        p, f, c = self.rig.sample(self.clock.now())
        if self.faults is not None:
            p, f, c = self.faults.apply(self.rig.samples - 1, p, f, c)
        return Sample(p, f, c, self.rig.voltage_V, self.rig.time_s)

    def write(self, voltage_V: float) -> None:
        self.rig.apply(voltage_V)

    def close(self) -> None:
        if self._open:
            self.rig.apply(0.0)
            self._open = False

    def describe(self) -> dict:
        return {"backend": self.name, "seed": self.rig.seed, "physics_substep_s": self.rig.dt_s}
