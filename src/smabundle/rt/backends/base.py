"""The one small interface every rig backend implements: open, read, write, close.

A backend owns the connection to a rig (a simulation, a serial microcontroller, a DAQ card).
The real-time loop calls, once per tick, ``read()`` then ``write(voltage_V)``; it calls
``open()`` before the first tick and ``close()`` after the last, also after a fault.
Link faults (timeout, checksum burst, disconnect) are raised as
:class:`~smabundle.rt.safety.FaultError`; sensor values are checked by the loop.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass


@dataclass(slots=True)
class Sample:
    """Raw sensor readings of one tick (SI units).

    ``stale`` is true when the backend could not get a fresh sample this tick and repeats
    the previous one (e.g. one lost serial frame); ``applied_V`` is the voltage the rig
    reports applying (NaN if it does not report it).
    """

    position_m: float
    force_N: float
    current_A: float
    applied_V: float = math.nan
    rig_time_s: float = math.nan
    stale: bool = False


class Backend(ABC):
    """Base class of rig backends."""

    #: Registry name (``sim``, ``serial``, ...).
    name: str = "backend"

    @abstractmethod
    def open(self) -> None:
        """Connect to the rig and leave its output at 0 V."""

    @abstractmethod
    def read(self) -> Sample:
        """The raw sensors now (blocks at most the backend's timeout)."""

    @abstractmethod
    def write(self, voltage_V: float) -> None:
        """Command the bundle voltage, V (already clamped by the loop)."""

    @abstractmethod
    def close(self) -> None:
        """Set 0 V if the link still works, and disconnect. Safe to call twice."""

    def describe(self) -> dict:
        """Metadata for the run log header."""
        return {"backend": self.name}

    def __enter__(self) -> "Backend":
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()
