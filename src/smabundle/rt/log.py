"""Append-only, crash-safe tick log of a real-time run, and its reader.

Format (text, one line per record, ``docs/rig-protocol.md`` "Log format")::

    # smabundle-run-log v1
    # META {"rate_hz": 200.0, "backend": "sim", ...}
    tick,t_s,reference_m,position_raw_m,...          <- column header
    0,0,0.001,1.2e-06,...                             <- one row per tick
    ...
    # FAULT {"kind": "timeout", "tick": 812, ...}     <- only if the run faulted
    # END {"ticks": 813, "overruns": 0, "timing": {...}}

Crash bound: every ``flush_every`` ticks (default 1, every tick) the buffered rows are
handed to the OS with ``flush()``. A ``kill -9`` of the process therefore loses at most the
last ``flush_every - 1`` complete rows (none at the default) plus one partially written line,
which the reader drops. (A power cut may lose more unless ``fsync_every`` is set: the page
cache is not on disk yet.) Faults and the end record are flushed and fsynced at once.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError

MAGIC = "# smabundle-run-log v1"

#: Columns of every row, in order (SI units in the names).
COLUMNS = (
    "tick",
    "t_s",
    "reference_m",
    "position_raw_m",
    "force_raw_N",
    "current_raw_A",
    "position_filt_m",
    "force_filt_N",
    "current_filt_A",
    "estimate_m",
    "requested_V",
    "command_V",
    "period_error_s",
    "compute_s",
    "busy_s",
    "overrun",
    "stale",
)
_INT_COLUMNS = ("tick", "overrun", "stale")


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return str(obj)


def _dumps(obj) -> str:
    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return repr(o)  # JSON has no NaN/inf; keep them readable
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o

    return json.dumps(clean(obj), default=_json_default, sort_keys=True)


class TickLog:
    """Writer of one run log. Rows go through :meth:`append` (one tick each).

    Parameters
    ----------
    path : str or Path
        File to create (an existing file is replaced).
    meta : dict
        Run metadata written in the header (JSON-serializable).
    flush_every : int
        Flush to the OS every this many rows (1: every tick). Crash bound: at most
        ``flush_every - 1`` complete rows lost to ``kill -9``.
    fsync_every : int
        Also ``os.fsync`` every this many rows (0: never; only fault and end records).
    """

    def __init__(self, path, meta: dict | None = None, flush_every: int = 1, fsync_every: int = 0) -> None:
        if not isinstance(flush_every, int) or flush_every < 1:
            raise ConfigError(f"flush_every={flush_every!r} must be a whole number >= 1")
        if not isinstance(fsync_every, int) or fsync_every < 0:
            raise ConfigError(f"fsync_every={fsync_every!r} must be a whole number >= 0")
        self.path = Path(path)
        try:
            self._fh = open(self.path, "w", encoding="ascii", buffering=1 << 16)
        except OSError as exc:
            raise ConfigError(f"cannot create log file {str(self.path)!r}: {exc.strerror}") from None
        self.flush_every = flush_every
        self.fsync_every = fsync_every
        self.rows = 0
        self._pending = 0
        fmt = []
        for c in COLUMNS:
            fmt.append("%d" if c in _INT_COLUMNS else "%.9g")
        self._fmt = ",".join(fmt) + "\n"
        self._fh.write(MAGIC + "\n")
        self._fh.write("# META " + _dumps(meta or {}) + "\n")
        self._fh.write(",".join(COLUMNS) + "\n")
        self._sync()

    def append(self, row: tuple) -> None:
        """Append one tick (values in :data:`COLUMNS` order)."""
        self._fh.write(self._fmt % row)
        self.rows += 1
        self._pending += 1
        if self._pending >= self.flush_every:
            self._fh.flush()
            self._pending = 0
            if self.fsync_every and self.rows % self.fsync_every == 0:
                os.fsync(self._fh.fileno())

    def _record(self, tag: str, payload: dict) -> None:
        self._fh.write(f"# {tag} {_dumps(payload)}\n")
        self._sync()

    def fault(self, fault) -> None:
        """The fault record (a :class:`~smabundle.rt.safety.Fault`), flushed and fsynced."""
        self._record("FAULT", fault.to_dict())

    def end(self, summary: dict) -> None:
        self._record("END", summary)

    def _sync(self) -> None:
        self._fh.flush()
        self._pending = 0
        try:
            os.fsync(self._fh.fileno())
        except OSError:  # pragma: no cover - pipes, some file systems
            pass

    def close(self) -> None:
        if not self._fh.closed:
            self._sync()
            self._fh.close()

    def __enter__(self) -> "TickLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class RunLog:
    """A run log read back: metadata, columns as float arrays, fault and end records."""

    meta: dict
    data: dict[str, np.ndarray]
    fault: dict | None = None
    end: dict | None = None
    truncated: bool = False
    notes: list[str] = field(default_factory=list)

    @property
    def ticks(self) -> int:
        return int(self.data["tick"].size)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[column]


def _loads(text: str) -> dict:
    def fix(o):
        if isinstance(o, str) and o in ("nan", "inf", "-inf"):
            return float(o)
        if isinstance(o, dict):
            return {k: fix(v) for k, v in o.items()}
        if isinstance(o, list):
            return [fix(v) for v in o]
        return o

    return fix(json.loads(text))


def read_log(path) -> RunLog:
    """Read a run log; a partial last line (crash mid-write) is dropped and flagged.

    Raises :class:`~smabundle.errors.ConfigError` for a file that is not a run log.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read log {str(p)!r}: {exc.strerror}") from None
    text = raw.decode("ascii", "replace")
    lines = text.split("\n")
    truncated = False
    if lines and lines[-1] != "":
        truncated = True  # no newline at the end: a row was cut by a crash
    lines = lines[:-1]
    if not lines or lines[0] != MAGIC:
        raise ConfigError(f"{str(p)!r} is not a smabundle run log (first line must be {MAGIC!r})")
    meta: dict = {}
    fault = end = None
    header: list[str] | None = None
    rows: list[list[str]] = []
    for line in lines[1:]:
        if line.startswith("# META "):
            meta = _loads(line[7:])
        elif line.startswith("# FAULT "):
            fault = _loads(line[8:])
        elif line.startswith("# END "):
            end = _loads(line[6:])
        elif line.startswith("#") or not line:
            continue
        elif header is None:
            header = line.split(",")
        else:
            rows.append(line.split(","))
    if header is None:
        header = list(COLUMNS)
    width = len(header)
    good = [r for r in rows if len(r) == width]
    notes = []
    if len(good) != len(rows):
        notes.append(f"{len(rows) - len(good)} malformed rows dropped")
    table = np.array(good, dtype=float).reshape(len(good), width) if good else np.zeros((0, width))
    data = {name: table[:, i] for i, name in enumerate(header)}
    return RunLog(meta=meta, data=data, fault=fault, end=end, truncated=truncated, notes=notes)


def to_result(run: RunLog):
    """A run log as a :class:`~smabundle.sim.result.SimResult`, for the simulation's metrics
    and figures (``smabundle report``).

    A rig measures what the simulation traces only partly: ``position_m`` and ``force_N``
    (true values in a simulation) are the raw readings, the temperature and the austenite
    fraction are NaN, the power is the command voltage times the current read at the next
    tick (the current that voltage drove), and the
    estimation error is the fed position minus the controller's output estimate. The
    plateaus of the reference are cut at the last logged tick (a run that faulted is
    reported up to the fault).
    """
    from ..sim.result import COLUMNS as SIM_COLUMNS
    from ..sim.result import SimResult

    d = run.data
    n = run.ticks
    if n < 2:
        raise ConfigError(f"the log has {n} tick(s); a report needs at least 2")
    period = float(run.meta.get("period_s") or (d["t_s"][1] - d["t_s"][0]))
    fed = d["position_raw_m"] if run.meta.get("feedback") == "raw" else d["position_filt_m"]
    # the current a command drives is read at the next tick
    current_next = np.append(d["current_raw_A"][1:], d["current_raw_A"][-1])
    cols = {
        "reference_m": d["reference_m"],
        "position_m": d["position_raw_m"],
        "position_measured_m": d["position_filt_m"],
        "force_N": d["force_raw_N"],
        "force_measured_N": d["force_filt_N"],
        "current_measured_A": d["current_filt_A"],
        "voltage_request_V": d["requested_V"],
        "voltage_V": d["command_V"],
        "temperature_C": np.full(n, np.nan),
        "austenite_fraction": np.full(n, np.nan),
        "estimation_error_mm": (fed - d["estimate_m"]) * 1e3,
        "power_W": d["command_V"] * current_next,
    }
    traces = np.column_stack([cols[c] for c in SIM_COLUMNS])
    end_s = float(d["t_s"][-1]) + period
    plateaus = []
    for start, stop, level in run.meta.get("plateaus", []):
        if start < end_s:
            plateaus.append([float(start), float(min(stop, end_s)), float(level)])
    if not plateaus:
        plateaus = [[0.0, end_s, float(d["reference_m"][0] * 1e3)]]
    meta = {
        "controller": run.meta.get("controller", "?"),
        "reference": run.meta.get("reference", "?"),
        "reference_kind": run.meta.get("reference_kind", "?"),
        "plateaus": plateaus,
        "duration_s": end_s,
        "period_s": period,
        "source": "rig log",
    }
    return SimResult(time_s=np.asarray(d["t_s"], dtype=float), traces=traces, meta=meta)
