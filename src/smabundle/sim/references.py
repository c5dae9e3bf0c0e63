"""Reference trajectories of the paper's experiments (Section 6) and from CSV files.

A reference is sampled at the control rate into an array of displacements (m),
one per tick. Specifications (the CLI's ``--reference``):

``step:A``
    ``A`` mm from t = 0 (the paper's Fig. 3: 1 mm, 10 s by default).
``staircase`` or ``staircase:P``
    0 -> 2 -> 4 -> 2 -> 0 mm, five plateaus of ``P`` s each (default 16 s: the
    80 s axis of the paper's Fig. 5).
``square`` or ``square:F``
    Square wave of ``F`` Hz (default 0.08) between 1 and 3 mm. Our reading of
    "the time span of relaxation is 1.5 times larger than that of contraction":
    each period spends 1/2.5 of its length at 3 mm (contraction, 5 s at 0.08 Hz)
    and 1.5/2.5 at 1 mm (relaxation, 7.5 s), starting with a contraction
    plateau at 3 mm; 80 s by default, which is then six whole periods and one
    whole contraction plateau (starting at 1 mm instead would end the 80 s
    inside a relaxation plateau, cut to 5 of its 7.5 s).
``csv:FILE``
    Two columns ``time_s, position_mm`` (a header line is allowed), times
    increasing from 0; held piecewise constant (zero-order hold) between rows,
    and the last value held to the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ParameterError

STAIRCASE_LEVELS_MM = (0.0, 2.0, 4.0, 2.0, 0.0)
SQUARE_LOW_MM = 1.0
SQUARE_HIGH_MM = 3.0
SQUARE_RELAXATION_RATIO = 1.5


@dataclass(frozen=True)
class Reference:
    """A parsed reference.

    Attributes
    ----------
    kind : str
        ``"step"``, ``"staircase"``, ``"square"`` or ``"csv"``.
    spec : str
        The specification it came from.
    default_duration_s : float
    segments : tuple of (start_s, level_mm)
        Piecewise-constant description (times increasing), the last level held.
    """

    kind: str
    spec: str
    default_duration_s: float
    segments: tuple[tuple[float, float], ...]

    def sample_m(self, duration_s: float, period_s: float) -> np.ndarray:
        """The reference at ``t_k = k * period_s``, ``k = 0 .. n-1`` (m), zero-order hold."""
        n = int(round(duration_s / period_s))
        t = np.arange(n) * period_s
        starts = np.array([s for s, _ in self.segments])
        levels = np.array([v for _, v in self.segments])
        # tolerance so that an edge on a tick boundary lands on that tick
        idx = np.searchsorted(starts, t + 1e-9 * period_s, side="right") - 1
        idx = np.clip(idx, 0, len(levels) - 1)
        return levels[idx] * 1e-3

    def plateaus(self, duration_s: float) -> list[tuple[float, float, float]]:
        """``(start_s, end_s, level_mm)`` of every plateau that starts before ``duration_s``."""
        out = []
        for i, (start, level) in enumerate(self.segments):
            if start >= duration_s:
                break
            end = self.segments[i + 1][0] if i + 1 < len(self.segments) else duration_s
            out.append((start, min(end, duration_s), level))
        return out


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"reference {spec!r}: {what} {text!r} must be a number") from None
    if not math.isfinite(value):
        raise ParameterError(f"reference {spec!r}: {what} {text!r} must be finite")
    return value


def step(amplitude_mm: float = 1.0, spec: str | None = None) -> Reference:
    """A step of ``amplitude_mm`` at t = 0 (10 s by default)."""
    return Reference("step", spec or f"step:{amplitude_mm:g}", 10.0, ((0.0, float(amplitude_mm)),))


def staircase(plateau_s: float = 16.0, spec: str | None = None) -> Reference:
    """0 -> 2 -> 4 -> 2 -> 0 mm, ``plateau_s`` each."""
    segs = tuple((i * plateau_s, lvl) for i, lvl in enumerate(STAIRCASE_LEVELS_MM))
    return Reference("staircase", spec or "staircase", plateau_s * len(STAIRCASE_LEVELS_MM), segs)


def square(
    frequency_Hz: float = 0.08, duration_s: float = 80.0, spec: str | None = None, horizon_s: float = 3600.0
) -> Reference:
    """Square wave between 1 and 3 mm, relaxation 1.5x the contraction span.

    ``duration_s`` is the default run length; the wave is described up to
    ``max(duration_s, horizon_s)`` so a longer ``--duration`` keeps it going.
    """
    period = 1.0 / frequency_Hz
    contraction = period / (1.0 + SQUARE_RELAXATION_RATIO)
    segs = []
    t = 0.0
    end = max(duration_s, horizon_s)
    while t < end:
        segs.append((t, SQUARE_HIGH_MM))
        segs.append((t + contraction, SQUARE_LOW_MM))
        t += period
    return Reference("square", spec or f"square:{frequency_Hz:g}", duration_s, tuple(segs))


def from_csv(path: str | Path, spec: str | None = None) -> Reference:
    """Read ``time_s, position_mm`` rows (see the module docstring)."""
    p = Path(path)
    spec = spec or f"csv:{path}"
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ConfigError(f"reference file {str(p)!r} does not exist") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise ConfigError(f"reference file {str(p)!r} cannot be read as text: {exc}") from None
    rows: list[tuple[float, float]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        if len(cells) != 2:
            raise ConfigError(
                f"reference file {str(p)!r} line {lineno}: expected 2 columns time_s,position_mm, "
                f"found {len(cells)}"
            )
        try:
            t, y = float(cells[0]), float(cells[1])
        except ValueError:
            if not rows:
                continue  # a header line before the first row
            raise ConfigError(
                f"reference file {str(p)!r} line {lineno}: {line!r} is not two numbers"
            ) from None
        if not (math.isfinite(t) and math.isfinite(y)):
            raise ConfigError(f"reference file {str(p)!r} line {lineno}: values must be finite")
        if rows and t <= rows[-1][0]:
            raise ConfigError(
                f"reference file {str(p)!r} line {lineno}: time {t!r} s must be greater than "
                f"the previous {rows[-1][0]!r} s"
            )
        if not rows and t != 0.0:
            raise ConfigError(f"reference file {str(p)!r}: the first time must be 0 s, found {t!r}")
        rows.append((t, y))
    if not rows:
        raise ConfigError(f"reference file {str(p)!r} has no rows time_s,position_mm")
    duration = rows[-1][0] if len(rows) > 1 else 10.0
    return Reference("csv", spec, duration, tuple(rows))


def parse_reference(spec: str) -> Reference:
    """Parse ``step:A | staircase[:P] | square[:F] | csv:FILE`` (see the module docstring).

    Raises
    ------
    ParameterError
        An unknown kind or a bad number; ConfigError for a bad CSV file.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ParameterError(f"reference {spec!r} must be step:A, staircase, square or csv:FILE")
    kind, _, arg = spec.strip().partition(":")
    kind = kind.lower()
    if kind == "step":
        amp = _number(arg, "amplitude (mm)", spec) if arg else 1.0
        if amp == 0.0:
            raise ParameterError(f"reference {spec!r}: the step amplitude must not be 0 mm")
        return step(amp, spec)
    if kind == "staircase":
        plateau = _number(arg, "plateau length (s)", spec) if arg else 16.0
        if plateau <= 0:
            raise ParameterError(f"reference {spec!r}: the plateau length must be positive")
        return staircase(plateau, spec)
    if kind == "square":
        f = _number(arg, "frequency (Hz)", spec) if arg else 0.08
        if f <= 0:
            raise ParameterError(f"reference {spec!r}: the frequency must be positive")
        return square(f, 80.0, spec)
    if kind == "csv":
        if not arg:
            raise ParameterError(f"reference {spec!r}: expected csv:FILE")
        return from_csv(arg, spec)
    raise ParameterError(
        f"reference kind {kind!r} in {spec!r} is not known; expected step:A, staircase, square or csv:FILE"
    )
