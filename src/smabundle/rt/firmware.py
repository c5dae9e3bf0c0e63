"""The simulated rig firmware: the serial protocol over a pseudo-terminal, a SimRig behind it.

It behaves as the firmware of a microcontroller rig would (``docs/rig-protocol.md``):

* ``P`` (ping) -> ``I`` (ident: protocol version, name); the simulated bundle restarts from
  rest at ambient (a new host session), unless ``keep_state``;
* ``S`` (sample request, seq k) -> the plant is advanced to now at the held voltage, the
  sensors are sampled, ``M`` (seq k) is sent back with the applied voltage and the
  sequence number of the last command applied;
* ``C`` (command, seq k, volts) -> the plant is advanced to now, then the new voltage
  (clamped to 0..voltage limit by the firmware too) is held;
* watchdog: no command for ``watchdog_s`` -> the output goes to 0 V and the status bit
  ``WATCHDOG`` is set in every measurement until the next command. A host that dies, hangs
  or unplugs therefore leaves the bundle unpowered within ``watchdog_s``.

Fault injection (``--fault KIND@N[:ARG]`` on the command line, :meth:`RigFirmware.inject`
from Python), counted in sample requests ``N`` from the start:

``drop@N:K``        do not answer K sample requests from request N on (default K=1)
``corrupt@N:K``     send K measurement frames with a wrong CRC
``stall@N:S``       stop processing for S seconds (default 1), then resume
``disconnect@N``    close the port (the host sees the device vanish) and exit
``stuck@N:CH``      sensor CH (position, force, current) repeats its value from then on
``nan@N:CH``        sensor CH reads NaN from then on
``overcurrent@N``   the current channel reads 4 A from then on
"""

from __future__ import annotations

import gc
import math
import os
import select
import threading
import time
import tty
from dataclasses import dataclass

from ..errors import ConfigError
from . import protocol as pr
from .backends.sim import SimRig

CHANNELS = ("position", "force", "current")
LINK_FAULTS = ("drop", "corrupt", "stall", "disconnect")
SENSOR_FAULTS = ("stuck", "nan", "overcurrent")


@dataclass(frozen=True)
class FaultSpec:
    """One scheduled fault: ``kind`` from sample request ``at`` on, with its argument."""

    kind: str
    at: int
    arg: str = ""

    @classmethod
    def parse(cls, text: str) -> "FaultSpec":
        kind, sep, rest = text.partition("@")
        kind = kind.strip().lower()
        if kind not in LINK_FAULTS + SENSOR_FAULTS or not sep:
            raise ConfigError(
                f"--fault {text!r} must look like KIND@N[:ARG] with KIND one of "
                f"{', '.join(LINK_FAULTS + SENSOR_FAULTS)}"
            )
        at_text, _, arg = rest.partition(":")
        try:
            at = int(at_text)
        except ValueError:
            raise ConfigError(f"--fault {text!r}: N={at_text!r} must be a whole number of sample requests") from None
        if at < 0:
            raise ConfigError(f"--fault {text!r}: N={at} must be >= 0")
        spec = cls(kind, at, arg.strip())
        spec._check(text)
        return spec

    def _check(self, text: str) -> None:
        if self.kind in ("stuck", "nan") and self.arg not in CHANNELS:
            raise ConfigError(f"--fault {text!r}: the channel must be one of {', '.join(CHANNELS)}")
        if self.kind in ("drop", "corrupt"):
            if self.arg and (not self.arg.isdigit() or int(self.arg) < 1):
                raise ConfigError(f"--fault {text!r}: the count must be a whole number >= 1")
        if self.kind == "stall" and self.arg:
            try:
                ok = math.isfinite(float(self.arg)) and float(self.arg) > 0
            except ValueError:
                ok = False
            if not ok:
                raise ConfigError(f"--fault {text!r}: the stall must be a positive number of seconds")

    @property
    def count(self) -> int:
        return int(self.arg) if self.arg else 1

    @property
    def seconds(self) -> float:
        return float(self.arg) if self.arg else 1.0


class SensorFaults:
    """Sensor faults applied to raw readings: stuck, NaN or overcurrent from sample N on."""

    def __init__(self, specs=()) -> None:
        self.specs = [s for s in specs if s.kind in SENSOR_FAULTS]
        self._held: dict[int, float] = {}

    def add(self, spec: FaultSpec) -> None:
        if spec.kind in SENSOR_FAULTS:
            self.specs.append(spec)

    @property
    def active(self) -> bool:
        return bool(self.specs)

    def apply(self, n: int, p: float, f: float, c: float) -> tuple[float, float, float]:
        values = [p, f, c]
        for s in self.specs:
            if n < s.at:
                continue
            if s.kind == "overcurrent":
                values[2] = 4.0
                continue
            ch = CHANNELS.index(s.arg)
            if s.kind == "nan":
                values[ch] = math.nan
            else:  # stuck
                values[ch] = self._held.setdefault(ch, values[ch])
        return values[0], values[1], values[2]


def open_pty() -> tuple[int, int, str]:
    """A raw pseudo-terminal pair: ``(master_fd, slave_fd, slave_path)``.

    The slave is put in raw mode (no echo, no line editing) so the bytes pass unchanged even
    before the host opens it; pyserial opens ``slave_path`` like any serial port.
    """
    master, slave = os.openpty()
    tty.setraw(slave)
    tty.setraw(master)
    return master, slave, os.ttyname(slave)


class RigFirmware:
    """The firmware main loop on one file descriptor (a pty master or a serial device).

    Parameters
    ----------
    fd : int
        Open, raw, read-write descriptor; the firmware owns it (closes it on exit).
    config : Config
        The rig behind the firmware (plant, sensors, voltage limit).
    clock : callable, optional
        ``clock() -> s`` (default ``time.perf_counter``): the plant runs on this time base.
    lockstep_s : float, optional
        Instead of wall-clock time, advance the plant exactly ``lockstep_s`` per sample
        request (a deterministic rig for tests; ``None``: real time).
    watchdog_s : float
        No command for this long -> 0 V, s.
    faults : iterable of FaultSpec
        Scheduled fault injection.
    keep_fds : iterable of int
        Other descriptors to close on exit (e.g. the pty slave kept open by the creator).
    keep_state : bool
        False (default): a ping (a new host session) restarts the simulated bundle from rest
        at ambient, so every run starts like the simulation; True: the state carries over
        from one session to the next, as on a real rig (wait for it to cool).
    """

    def __init__(
        self,
        fd: int,
        config,
        *,
        clock=time.perf_counter,
        lockstep_s: float | None = None,
        watchdog_s: float = 0.05,
        faults=(),
        seed: int | None = None,
        noise: bool = True,
        keep_fds=(),
        name: str = "smabundle-rig-sim",
        keep_state: bool = False,
    ) -> None:
        if not (math.isfinite(watchdog_s) and watchdog_s > 0):
            raise ConfigError(f"watchdog_s={watchdog_s!r} must be a positive number of seconds")
        if lockstep_s is not None and not (math.isfinite(lockstep_s) and lockstep_s > 0):
            raise ConfigError(f"lockstep_s={lockstep_s!r} must be a positive number of seconds")
        self.fd = fd
        self.rig = SimRig(config, seed, noise)
        self.clock = clock
        self.lockstep_s = lockstep_s
        self.watchdog_s = float(watchdog_s)
        self.name = name
        self.keep_fds = list(keep_fds)
        self.keep_state = bool(keep_state)
        self.sensor_faults = SensorFaults()
        self.link_faults: list[FaultSpec] = []
        self._lock = threading.Lock()
        for s in faults:
            self.inject(s)
        self.decoder = pr.FrameDecoder()
        self._stop = threading.Event()
        self.requests = 0  # sample requests seen
        self.commands = 0
        self.replies = 0
        self.last_command_seq = 0
        self.status = pr.Status.NO_COMMAND_YET
        self.watchdog_trips = 0
        self.closed = False
        self.applied_log: list[tuple[float, float]] = []  # (rig time, volts) of every change
        self.command_log: list[tuple[int, float]] = []  # (seq, volts) of every command received
        self._t0 = clock()
        self._last_cmd_t = None
        self._drop_left = 0
        self._corrupt_left = 0

    # ------------------------------------------------------------------ control
    def inject(self, spec: FaultSpec | str) -> None:
        """Schedule a fault (thread-safe); ``spec`` as :class:`FaultSpec` or ``KIND@N[:ARG]``."""
        if isinstance(spec, str):
            spec = FaultSpec.parse(spec)
        with self._lock:
            if spec.kind in SENSOR_FAULTS:
                self.sensor_faults.add(spec)
            else:
                self.link_faults.append(spec)

    def stop(self) -> None:
        self._stop.set()

    def _now(self) -> float:
        if self.lockstep_s is not None:
            return self.requests * self.lockstep_s
        return self.clock() - self._t0

    # ------------------------------------------------------------------ main loop
    def serve(self, idle_timeout_s: float | None = None) -> int:
        """Run until :meth:`stop`, a disconnect fault, or ``idle_timeout_s`` without input.

        Returns the number of sample requests served.
        """
        self.rig.reset(self._now())
        last_input = time.monotonic()
        # nothing cyclic is made per frame: no collector pauses (a full collection of a heap
        # with numba and scipy loaded takes milliseconds, longer than a 1 kHz period)
        gc_was_enabled = gc.isenabled()
        if threading.current_thread() is threading.main_thread():
            gc.collect()
            gc.freeze()
            gc.disable()
        try:
            while not self._stop.is_set():
                try:
                    ready, _, _ = select.select([self.fd], [], [], 0.005)
                except (OSError, ValueError):
                    break
                if ready:
                    try:
                        data = os.read(self.fd, 4096)
                    except OSError:
                        break  # the other end is gone for good
                    if not data:
                        break
                    last_input = time.monotonic()
                    for frame in self.decoder.feed(data):
                        if not self._handle(frame):
                            return self.requests
                elif idle_timeout_s is not None and time.monotonic() - last_input > idle_timeout_s:
                    break
                self._watchdog()
        finally:
            self.close()
            if threading.current_thread() is threading.main_thread():
                gc.unfreeze()
            if gc_was_enabled:
                gc.enable()
        return self.requests

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.rig.apply(0.0)
        for fd in [self.fd, *self.keep_fds]:
            try:
                os.close(fd)
            except OSError:
                pass

    def _watchdog(self) -> None:
        if self.lockstep_s is not None or self._last_cmd_t is None:
            return
        t = self._now()
        if self.rig.voltage_V > 0.0 and t - self._last_cmd_t > self.watchdog_s:
            self.rig.advance_to(t)
            self._set_voltage(t, 0.0)
            self.status |= pr.Status.WATCHDOG
            self.watchdog_trips += 1

    def _set_voltage(self, t: float, v: float) -> None:
        before = self.rig.voltage_V
        after = self.rig.apply(v)
        if after != before:
            self.applied_log.append((t, after))

    def _write(self, data: bytes) -> bool:
        try:
            os.write(self.fd, data)
            return True
        except OSError:
            return False

    def _link_fault_now(self, n: int) -> str | None:
        """The link fault starting at request ``n``, if any (one per request)."""
        with self._lock:
            for s in self.link_faults:
                if s.at == n:
                    self.link_faults.remove(s)
                    return s
        return None

    def _handle(self, frame: pr.Frame) -> bool:
        t = frame.type
        if t == pr.FrameType.PING:
            if not self.keep_state:  # a new host session: the simulated bundle starts from rest
                self.rig.reset(self._now())
                self.status |= pr.Status.NO_COMMAND_YET
                self._last_cmd_t = None
            self._write(pr.encode_ident(frame.seq, self.name))
        elif t == pr.FrameType.COMMAND:
            v = pr.decode_command(frame)
            now = self._now()
            self.rig.advance_to(now)
            self._set_voltage(now, v)
            self.commands += 1
            self.command_log.append((frame.seq, v))
            self.last_command_seq = frame.seq
            self._last_cmd_t = now
            self.status &= ~(pr.Status.WATCHDOG | pr.Status.NO_COMMAND_YET)
        elif t == pr.FrameType.SAMPLE:
            n = self.requests
            self.requests += 1
            spec = self._link_fault_now(n)
            if spec is not None:
                if spec.kind == "disconnect":
                    self.close()
                    return False
                if spec.kind == "stall":
                    time.sleep(spec.seconds)
                elif spec.kind == "drop":
                    self._drop_left = spec.count
                elif spec.kind == "corrupt":
                    self._corrupt_left = spec.count
            now = self._now()
            p, f, c = self.rig.sample(now)
            if self.sensor_faults.active:
                p, f, c = self.sensor_faults.apply(n, p, f, c)
            if self._drop_left:
                self._drop_left -= 1
                return True
            status = self.status | (pr.Status.FAULT_INJECTED if self.sensor_faults.active and
                                    any(n >= s.at for s in self.sensor_faults.specs) else 0)
            raw = pr.encode_measurement(
                frame.seq, int(now * 1e6), p, f, c, self.rig.voltage_V, self.last_command_seq, status
            )
            if self._corrupt_left:
                self._corrupt_left -= 1
                raw = raw[:-1] + bytes((raw[-1] ^ 0x5A,))
            if self._write(raw):
                self.replies += 1
        return True


def start_firmware_thread(config, **kwargs) -> tuple[RigFirmware, threading.Thread, str]:
    """A firmware on a fresh pty in a daemon thread (tests, benchmarks): ``(fw, thread, port)``."""
    master, slave, path = open_pty()
    fw = RigFirmware(master, config, keep_fds=[slave], **kwargs)
    th = threading.Thread(target=fw.serve, name="rig-sim", daemon=True)
    th.start()
    return fw, th, path
