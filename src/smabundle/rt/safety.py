"""Safety interlocks of the real-time runner, whatever the controller asks.

Policy (``docs/rig-protocol.md``, "Safety policy"):

* the command is clamped to ``[0, rig.voltage_limit_V]`` (0-30 V, Section 4); a NaN command is
  a fault (``controller``);
* the raw bundle current must stay within ``rig.max_current_per_wire_A`` x
  ``bundle.sets_in_parallel`` (400 mA x 8 = 3.2 A) (``overcurrent``);
* the raw (tared) position must stay inside the transducer's range (0-38.1 mm, rest at
  2 mm) less a margin, so a reading pegged at an end of the transducer faults
  (``position_range``);
* every sensor must be finite (``sensor_nan``), inside its physical range (``sensor_range``)
  and not stuck: bit-identical raw values for ``stuck_ticks`` ticks in a row (``sensor_stuck``);
* the backend raises :class:`FaultError` for link faults: ``timeout``, ``checksum`` (a burst of
  bad frames), ``disconnect``;
* any other exception inside a tick (a bug in a backend, say) is an ``internal`` fault, its
  traceback kept in the fault record;
* the loop raises ``overrun`` after N overruns in a row, and turns SIGINT into ``interrupt``
  (exit 130) and SIGTERM into ``terminate`` (exit 143).

Every fault sets the command to 0 V in the tick it is detected, is written to the log as a
fault record, and ends the run with a one-line reason.
"""

from __future__ import annotations

import math
import signal
import threading
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from typing import Any

from ..errors import ConfigError, RigFault

#: Exit status of ``smabundle run`` per fault kind (anything else: EXIT_FAULT).
EXIT_OK = 0
EXIT_FAULT = 3
EXIT_INTERRUPT = 130  # 128 + SIGINT
EXIT_TERMINATE = 143  # 128 + SIGTERM

FAULT_KINDS = (
    "overcurrent",
    "position_range",
    "sensor_nan",
    "sensor_range",
    "sensor_stuck",
    "timeout",
    "checksum",
    "disconnect",
    "protocol",
    "overrun",
    "controller",
    "internal",
    "interrupt",
    "terminate",
)


class FaultError(RigFault):
    """A fault raised by a backend or a check; ``kind`` is one of :data:`FAULT_KINDS`."""

    def __init__(self, kind: str, message: str, **values: Any) -> None:
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind {kind!r} is not one of {', '.join(FAULT_KINDS)}")
        super().__init__(message)
        self.kind = kind
        self.message = message
        self.values = values


@dataclass(frozen=True)
class Fault:
    """The fault record written to the log: what, when, and the values that tripped it."""

    kind: str
    message: str
    tick: int
    t_s: float
    wall_time_utc: str
    values: dict = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        if self.kind == "interrupt":
            return EXIT_INTERRUPT
        if self.kind == "terminate":
            return EXIT_TERMINATE
        return EXIT_FAULT

    def one_line(self) -> str:
        return f"{self.kind} at tick {self.tick} (t = {self.t_s:.3f} s): {self.message}; command set to 0 V"

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def make(cls, kind: str, message: str, tick: int, t_s: float, **values: Any) -> "Fault":
        clean = {k: (float(v) if isinstance(v, float) else v) for k, v in values.items()}
        return cls(kind, message, int(tick), float(t_s), datetime.now(timezone.utc).isoformat(), clean)


@dataclass(frozen=True)
class SafetyLimits:
    """Interlock thresholds (SI). Build from a configuration with :meth:`from_config`.

    Parameters
    ----------
    voltage_limit_V : float
        Upper clamp of the bundle voltage command, V (0 is the lower clamp).
    max_current_A : float
        Largest allowed raw bundle current, A.
    position_min_m, position_max_m : float
        Window of the (tared) position reading, m. The transducer reads 0-38.1 mm with
        rest at ``sensors.position_rest_reading_m`` (2 mm, tared to 0), so the window of
        the paper's rig is ``[-2 mm + margin, 36.1 mm - margin]``; a reading pegged at
        either end of the transducer is outside it.
    force_range_N : float
        Load cell full scale; ``|force| > force_range_N`` faults, N.
    current_min_A : float
        A raw current below this is a broken shunt channel, A.
    stuck_ticks : int
        Bit-identical raw readings in a row that mean a stuck sensor; 0 disables.
    """

    voltage_limit_V: float = 30.0
    max_current_A: float = 3.2
    position_min_m: float = -0.0018
    position_max_m: float = 0.0359
    force_range_N: float = 445.0
    current_min_A: float = -0.1
    stuck_ticks: int = 100

    def __post_init__(self) -> None:
        for name in ("voltage_limit_V", "max_current_A", "force_range_N"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"safety {name}={v!r} must be a positive number")
        if not (math.isfinite(self.position_min_m) and math.isfinite(self.position_max_m)
                and self.position_min_m < self.position_max_m):
            raise ConfigError(
                f"safety position window [{self.position_min_m!r}, {self.position_max_m!r}] m "
                "must be finite and non-empty"
            )
        if not isinstance(self.stuck_ticks, int) or self.stuck_ticks < 0:
            raise ConfigError(f"safety stuck_ticks={self.stuck_ticks!r} must be a whole number >= 0")

    @classmethod
    def from_config(cls, config, rate_hz: float, stuck_s: float = 0.5) -> "SafetyLimits":
        """Limits of the paper's rig (Section 4) from a :class:`~smabundle.params.Config`.

        ``stuck_s`` (s) is converted to ticks at ``rate_hz``; 0 disables stuck detection.
        The position window keeps a margin of 0.5 % of full scale inside the transducer's
        ends (more than its +-0.361 % linearity error plus 4 sigma of noise), so that a
        reading clipped at either end faults.
        """
        s = config.sensors
        fs = s.position_range_m
        margin = max(0.005 * fs, 1.1 * s.position_linearity_fraction * fs + 4 * s.position_noise_m)
        if not (math.isfinite(stuck_s) and stuck_s >= 0):
            raise ConfigError(f"stuck_s={stuck_s!r} must be >= 0 s")
        return cls(
            voltage_limit_V=config.rig.voltage_limit_V,
            max_current_A=config.rig.max_current_per_wire_A * config.bundle.sets_in_parallel,
            position_min_m=-s.position_rest_reading_m + margin,
            position_max_m=fs - s.position_rest_reading_m - margin,
            force_range_N=s.load_cell_range_N,
            stuck_ticks=int(round(stuck_s * rate_hz)),
        )


class SafetyMonitor:
    """Checks every raw sample and clamps every command; keeps the stuck-sensor counters.

    ``check(position_m, force_N, current_A)`` returns ``None`` or ``(kind, message, values)``;
    ``clamp(voltage_V)`` returns the command to send (NaN: ``None``).
    """

    CHANNELS = ("position_m", "force_N", "current_A")

    def __init__(self, limits: SafetyLimits) -> None:
        self.limits = limits
        self.clamped = 0
        self.reset()

    def reset(self) -> None:
        self._last = [math.nan, math.nan, math.nan]
        self._same = [0, 0, 0]

    def clamp(self, voltage_V: float) -> float | None:
        v = float(voltage_V)
        if v != v:
            return None
        hi = self.limits.voltage_limit_V
        if v > hi:
            self.clamped += 1
            return hi
        if v < 0.0:
            self.clamped += 1
            return 0.0
        return v

    def check(self, position_m: float, force_N: float, current_A: float):
        lim = self.limits
        values = (position_m, force_N, current_A)
        for name, v in zip(self.CHANNELS, values):
            if not math.isfinite(v):
                return "sensor_nan", f"{name} reads {v!r}", {name: v}
        if current_A > lim.max_current_A:
            return (
                "overcurrent",
                f"bundle current {current_A:.3f} A exceeds {lim.max_current_A:.3f} A",
                {"current_A": current_A},
            )
        if current_A < lim.current_min_A:
            return (
                "sensor_range",
                f"current_A reads {current_A:.3f} A, below {lim.current_min_A:.3f} A",
                {"current_A": current_A},
            )
        if not lim.position_min_m <= position_m <= lim.position_max_m:
            return (
                "position_range",
                f"position {position_m * 1e3:.3f} mm outside the transducer window "
                f"{lim.position_min_m * 1e3:.2f}..{lim.position_max_m * 1e3:.2f} mm",
                {"position_m": position_m},
            )
        if abs(force_N) > lim.force_range_N:
            return (
                "sensor_range",
                f"force_N reads {force_N:.1f} N, beyond the load cell range {lim.force_range_N:.0f} N",
                {"force_N": force_N},
            )
        n = lim.stuck_ticks
        if n:
            last, same = self._last, self._same
            for i, v in enumerate(values):
                if v == last[i]:
                    same[i] += 1
                    if same[i] + 1 >= n:
                        return (
                            "sensor_stuck",
                            f"{self.CHANNELS[i]} stuck at {v!r} for {same[i] + 1} ticks",
                            {self.CHANNELS[i]: v},
                        )
                else:
                    same[i] = 0
                    last[i] = v
        return None


class SignalGuard:
    """Catch SIGINT and SIGTERM for the duration of a run (main thread only).

    The handler only records the signal; the loop sees it at the latest after the current
    wait, i.e. within one tick, sets 0 V and ends the run. Outside the main thread (tests
    that run the loop in a worker) the guard does nothing.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def _handler(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum

    def __enter__(self) -> "SignalGuard":
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old.clear()
