"""Clocks for the real-time loop: the monotonic wall clock and a fake one for tests.

A clock has ``now() -> float`` (seconds, monotonic, arbitrary origin) and
``wait_until(deadline_s) -> float`` (returns ``now()`` on return, never before the
deadline). The loop is written against this pair only, so tests run it on
:class:`FakeClock` in microseconds of CPU and never sleep.
"""

from __future__ import annotations

import time
from typing import Callable, Protocol

from ..errors import ConfigError


class Clock(Protocol):
    def now(self) -> float: ...

    def wait_until(self, deadline_s: float) -> float: ...


class MonotonicClock:
    """``time.perf_counter`` (CLOCK_MONOTONIC on Linux) with a sleep-then-spin wait.

    ``wait_until`` sleeps until ``spin_s`` before the deadline (the OS wakes a sleeper
    late by tens of microseconds, more under load), then spins on the clock to the
    deadline. ``spin_s`` trades CPU for jitter; 0 sleeps only.

    Parameters
    ----------
    spin_s : float
        Length of the final busy wait, s (default 0.5 ms).
    """

    def __init__(self, spin_s: float = 5e-4) -> None:
        if not 0.0 <= spin_s <= 0.1:
            raise ConfigError(f"spin_s={spin_s!r} must be in [0, 0.1] s")
        self.spin_s = float(spin_s)
        self._sleep = time.sleep
        self._now = time.perf_counter

    def now(self) -> float:
        return self._now()

    def wait_until(self, deadline_s: float) -> float:
        now = self._now
        t = now()
        remaining = deadline_s - t - self.spin_s
        if remaining > 0.0:
            self._sleep(remaining)
        t = now()
        while t < deadline_s:
            t = now()
        return t


class FakeClock:
    """A clock that only moves when told to: ``wait_until`` jumps to the deadline.

    ``advance(dt_s)`` moves time forward (a test uses it to play compute time or
    I/O latency); ``on_wait`` is called with the deadline before every jump and may
    return an extra lateness in seconds (to inject wake-up jitter).
    """

    def __init__(self, start_s: float = 0.0, on_wait: Callable[[float], float] | None = None) -> None:
        self._t = float(start_s)
        self.on_wait = on_wait
        self.waits = 0

    def now(self) -> float:
        return self._t

    def advance(self, dt_s: float) -> None:
        if dt_s < 0:
            raise ValueError(f"dt_s={dt_s!r} must be >= 0")
        self._t += dt_s

    def wait_until(self, deadline_s: float) -> float:
        self.waits += 1
        late = self.on_wait(deadline_s) if self.on_wait is not None else 0.0
        self._t = max(self._t, deadline_s + late)
        return self._t


def set_realtime_priority(priority: int) -> str:
    """Ask the OS to run this process under ``SCHED_FIFO`` at ``priority`` (1-99; 0: leave it).

    Returns a description of the policy in force, for the log. Without the privilege
    (``CAP_SYS_NICE``), or on a system without ``SCHED_FIFO``, the process keeps its normal
    policy and the description says why; the loop still runs, with more wake-up jitter.
    """
    import os

    if not isinstance(priority, int) or not 0 <= priority <= 99:
        raise ConfigError(f"--rt-priority {priority!r} must be a whole number in 0..99")
    if priority == 0:
        return "normal (not requested)"
    if not hasattr(os, "sched_setscheduler"):
        return "normal (SCHED_FIFO not available on this system)"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return f"normal (SCHED_FIFO {priority} refused: {exc.strerror})"
    return f"SCHED_FIFO {priority}, {lock_memory()}"


def lock_memory() -> str:
    """``mlockall(MCL_CURRENT | MCL_FUTURE)``: keep every page of the process in RAM.

    A page the kernel dropped (a file-backed page of a shared library, say) costs a major
    page fault, milliseconds, when the loop touches it again. Returns a description for the
    log; without the privilege the memory stays unlocked and the description says so.
    """
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    if name is None:
        return "memory not locked (no libc)"
    libc = ctypes.CDLL(name, use_errno=True)
    if not hasattr(libc, "mlockall"):
        return "memory not locked (no mlockall)"
    MCL_CURRENT, MCL_FUTURE = 1, 2
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        import os

        return f"memory not locked ({os.strerror(ctypes.get_errno())})"
    return "memory locked"
