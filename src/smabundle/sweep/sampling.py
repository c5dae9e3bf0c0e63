"""Parameter samples of a robustness sweep: ``--vary NAME=LO:HI`` ranges, Latin-hypercube draws.

Names (aliases of configuration fields, or any ``section.field`` of
:mod:`smabundle.params` holding a number):

* ``h``: convective heat transfer coefficient, W/(m^2 K) (``thermal.heat_transfer_W_per_m2K``, Eq. 2);
* ``R``: bundle resistance, ohm (``bundle.resistance_ohm``);
* ``ambient``: ambient temperature ``T_inf``, C (``thermal.ambient_C``);
* ``mass``: payload, kg (``load.mass_kg``);
* ``wire_spread``: a multiplier of every per-wire spread of the configuration
  (``spread.resistance_rel_std``, ``heat_transfer_rel_std``,
  ``transformation_temp_std_K``, ``extra_heat_capacity_rel_std``): 0 is a
  homogeneous bundle, 1 the configured spread, 2 twice it. Needs
  ``spread.groups > 1``.

Samples are a Latin hypercube over the ranges (every range cut into ``N``
equal strata, one draw in each, seeded), so that even a small sweep covers
each range evenly; ``LO == HI`` holds a parameter fixed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params import Config, apply_overrides

#: alias -> (section, field, unit)
ALIASES = {
    "h": ("thermal", "heat_transfer_W_per_m2K", "W/(m^2 K)"),
    "R": ("bundle", "resistance_ohm", "ohm"),
    "ambient": ("thermal", "ambient_C", "C"),
    "mass": ("load", "mass_kg", "kg"),
}
WIRE_SPREAD = "wire_spread"
SPREAD_FIELDS = ("resistance_rel_std", "heat_transfer_rel_std", "transformation_temp_std_K",
                 "extra_heat_capacity_rel_std")
#: fields a sweep may not vary (they are shared by the whole batch)
_SHARED_SECTIONS = ("sim", "sensors")


@dataclass(frozen=True)
class Vary:
    """One varied parameter: its name as given, where it goes, and its range."""

    name: str
    low: float
    high: float
    section: str = ""
    field: str = ""

    @property
    def is_spread(self) -> bool:
        return self.name == WIRE_SPREAD


def _number(text: str, item: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ParameterError(f"--vary {item!r}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise ParameterError(f"--vary {item!r}: {text!r} must be finite")
    return x


def parse_vary(item: str, base: Config) -> Vary:
    """Parse ``NAME=LO:HI`` (or ``NAME=VALUE``) against the configuration ``base``.

    Raises
    ------
    ParameterError
        Malformed item, unknown name, ``LO > HI``, a shared section, or ``wire_spread``
        on a bundle with one group.
    """
    name, sep, rng = item.partition("=")
    name = name.strip()
    if not sep or not name or not rng.strip():
        raise ParameterError(f"--vary {item!r} must look like NAME=LO:HI (e.g. h=80:110)")
    lo_text, colon, hi_text = rng.partition(":")
    low = _number(lo_text.strip(), item)
    high = _number(hi_text.strip(), item) if colon else low
    if low > high:
        raise ParameterError(f"--vary {item!r}: the low end {low:g} is above the high end {high:g}")
    if name == WIRE_SPREAD:
        if base.spread.groups < 2:
            raise ParameterError(
                f"--vary {item!r}: wire_spread needs a bundle of several wire groups "
                f"(spread.groups={base.spread.groups}; e.g. --set spread.groups=8)"
            )
        if low < 0:
            raise ParameterError(f"--vary {item!r}: wire_spread is a multiplier and must be >= 0")
        return Vary(name, low, high)
    if name in ALIASES:
        section, fld, _ = ALIASES[name]
    else:
        section, dot, fld = name.partition(".")
        if not dot:
            raise ParameterError(
                f"--vary {item!r}: {name!r} is not known; expected one of "
                f"{', '.join([*ALIASES, WIRE_SPREAD])} or section.field"
            )
    if section in _SHARED_SECTIONS or (section == "spread" and fld in ("groups", "seed")):
        raise ParameterError(f"--vary {item!r}: {section}.{fld} is shared by the whole batch and cannot vary")
    sect = getattr(base, section, None)
    if sect is None or not dataclasses.is_dataclass(sect):
        raise ParameterError(f"--vary {item!r}: unknown configuration section {section!r}")
    if fld not in {f.name for f in dataclasses.fields(sect)}:
        raise ParameterError(f"--vary {item!r}: unknown field {section}.{fld}")
    current = getattr(sect, fld)
    if isinstance(current, bool) or not isinstance(current, float):
        raise ParameterError(f"--vary {item!r}: {section}.{fld} is not a real-valued parameter")
    return Vary(name, low, high, section, fld)


def latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points in ``[0, 1)^d``, one in each of ``n`` strata per axis (seeded)."""
    rng = np.random.default_rng([int(seed), 0x5EE9])
    u = np.empty((n, d))
    for j in range(d):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


def config_for(base: Config, varies, values) -> Config:
    """``base`` with the varied parameters set to ``values`` (validated)."""
    overrides: dict[str, dict[str, float]] = {}
    for v, x in zip(varies, values):
        if v.is_spread:
            for f in SPREAD_FIELDS:
                overrides.setdefault("spread", {})[f] = float(x) * getattr(base.spread, f)
        else:
            overrides.setdefault(v.section, {})[v.field] = float(x)
    return apply_overrides(base, overrides) if overrides else base


def draw_samples(base: Config, varies, n: int, seed: int) -> np.ndarray:
    """Parameter values, shape (n, len(varies)): a Latin hypercube over the ranges."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParameterError(f"samples={n!r} must be a whole number >= 1")
    u = latin_hypercube(int(n), len(varies), seed)
    low = np.array([v.low for v in varies])
    high = np.array([v.high for v in varies])
    return low + u * (high - low)
