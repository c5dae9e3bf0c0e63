"""The data object a closed-loop simulation returns; plotting lives in :mod:`smabundle.report`."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError

#: trace columns, SI (the ``traces`` array of the compiled loop, in this order)
COLUMNS = (
    "reference_m",
    "position_m",  # true displacement of the load, upward positive
    "position_measured_m",  # filtered transducer reading the controller sees
    "force_N",  # true reaction force on the load cell
    "force_measured_N",  # filtered load-cell reading
    "current_measured_A",  # filtered shunt reading
    "voltage_request_V",  # controller output
    "voltage_V",  # amplifier output applied to the bundle over the next period
    "temperature_C",  # wire-count-weighted mean wire temperature
    "austenite_fraction",  # wire-count-weighted mean
    "estimation_error_mm",  # measured minus estimated output (servo; NaN for PID)
    "power_W",  # electrical power into the bundle over the next period
)
COL = {name: i for i, name in enumerate(COLUMNS)}


@dataclass
class SimResult:
    """One closed-loop run: traces sampled at the control rate, and what produced them.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        ``k * Ts``; each row holds the samples taken at that tick and the voltage
        applied from that tick to the next.
    traces : ndarray, shape (n, len(COLUMNS))
        Columns :data:`COLUMNS` (SI).
    meta : dict
        Controller, reference, seed, noise, plant model, configuration.
    """

    time_s: np.ndarray
    traces: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.traces[:, COL[name]]
        except KeyError:
            raise KeyError(f"{name!r} is not a trace; expected one of {', '.join(COLUMNS)}") from None

    @property
    def period_s(self) -> float:
        return float(self.meta.get("period_s", self.time_s[1] - self.time_s[0]))

    @property
    def energy_J(self) -> float:
        """Electrical energy into the bundle, J: ``sum P_k Ts``."""
        return float(np.sum(self["power_W"]) * self.period_s)

    def to_frame(self) -> dict[str, np.ndarray]:
        """Columns as a dict of arrays (``pandas.DataFrame(result.to_frame())`` works)."""
        out = {"time_s": self.time_s}
        for name in COLUMNS:
            out[name] = self[name]
        return out

    def save(self, directory: str | Path, stem: str = "traces") -> tuple[Path, Path]:
        """Write ``<stem>.csv`` (all traces) and ``<stem>.json`` (meta) into ``directory``."""
        d = Path(directory)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"output directory {str(d)!r} cannot be created: {exc}") from None
        frame = self.to_frame()
        csv_path = d / f"{stem}.csv"
        np.savetxt(csv_path, np.column_stack(list(frame.values())), fmt="%.9g", delimiter=",",
                   header=",".join(frame), comments="")
        json_path = d / f"{stem}.json"
        json_path.write_text(json.dumps(self.meta, indent=2, sort_keys=True, default=str) + "\n")
        return csv_path, json_path
