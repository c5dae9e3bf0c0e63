"""Frozen, validated parameter sets of the SMA bundle actuator and its rig.

Units are in every field name and SI is used inside (temperatures in degrees C
because the paper's Table 1 gives them so; differences of temperature are K).
Each section is a frozen dataclass checked at construction; a bad value raises
:class:`~smabundle.errors.ParameterError` naming the field, the value and what
was expected.

The built-in configuration :data:`PAPER` is Table 1 and Section 4 of
Lee & Mavroidis (2002), with the choices where the paper is silent stated in
``docs/model.md``.

Overrides: :func:`resolve_config` applies a TOML file (``[section] field = value``)
and ``section.field=value`` strings on top of :data:`PAPER`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Iterable, Mapping

from .errors import ConfigError, ParameterError

# --------------------------------------------------------------------------- helpers


def _check_finite(section: str, name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ParameterError(f"{section}.{name}={value!r} must be a number")
    if not math.isfinite(value):
        raise ParameterError(f"{section}.{name}={value!r} must be finite")


def _check_positive(section: str, name: str, value: float) -> None:
    _check_finite(section, name, value)
    if value <= 0:
        raise ParameterError(f"{section}.{name}={value!r} must be positive")


def _check_nonnegative(section: str, name: str, value: float) -> None:
    _check_finite(section, name, value)
    if value < 0:
        raise ParameterError(f"{section}.{name}={value!r} must be >= 0")


def _check_int(section: str, name: str, value: int, minimum: int = 1) -> None:
    if not isinstance(value, int) or isinstance(value, bool):
        raise ParameterError(f"{section}.{name}={value!r} must be a whole number")
    if value < minimum:
        raise ParameterError(f"{section}.{name}={value!r} must be >= {minimum}")


def _check_fraction(section: str, name: str, value: float, *, open_low: bool = False) -> None:
    _check_finite(section, name, value)
    if value < 0 or value > 1 or (open_low and value == 0):
        lo = "(0" if open_low else "[0"
        raise ParameterError(f"{section}.{name}={value!r} must be in {lo}, 1]")


# --------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class WireParams:
    """One Ni-Ti Flexinol wire: Table 1 of the paper, plus the moduli it leaves out.

    The Young's moduli are typical Flexinol values (Dynalloy technical data:
    austenite ~75 GPa, martensite ~28 GPa); the paper gives none.
    The Clausius-Clapeyron slopes (stress shift of the transformation
    temperatures, Pa/K) default to 0 as in the paper.
    """

    diameter_m: float = 150e-6
    length_m: float = 0.305
    resistivity_ohm_m: float = 85e-8  # Table 1: 80-89 x 1e-8 ohm m
    density_kg_per_m3: float = 6450.0
    specific_heat_J_per_kgK: float = 235.0  # single phase
    specific_heat_transforming_J_per_kgK: float = 2695.0  # inside the transformation band
    austenite_start_C: float = 68.0
    austenite_finish_C: float = 78.0
    martensite_start_C: float = 52.0
    martensite_finish_C: float = 42.0
    max_transformation_strain: float = 0.05  # H, Eq. (9)-(12)
    youngs_austenite_Pa: float = 75e9
    youngs_martensite_Pa: float = 28e9
    cc_slope_austenite_Pa_per_K: float = 0.0  # 0 = no stress shift (the paper)
    cc_slope_martensite_Pa_per_K: float = 0.0
    # shaped branches (plant.phase.branch_knot): a toe below As / Mf and a tail above
    # Af / Ms over which the given fractions transform; 0 = the paper's linear branches.
    # Calibrated: least-squares fit to the Flexinol isobaric cycles (100/200 MPa,
    # ../shared/data/flexinol-isobaric) by smabundle.experiments.calibrate (step 1);
    # the fitted steep part is 8-10 K wide, as Table 1's bands.
    branch_toe_width_K: float = 29.0
    branch_toe_fraction: float = 0.218
    branch_tail_width_K: float = 38.3
    branch_tail_fraction: float = 0.143

    def __post_init__(self) -> None:
        s = "wire"
        for name in (
            "diameter_m",
            "length_m",
            "resistivity_ohm_m",
            "density_kg_per_m3",
            "specific_heat_J_per_kgK",
            "specific_heat_transforming_J_per_kgK",
            "youngs_austenite_Pa",
            "youngs_martensite_Pa",
        ):
            _check_positive(s, name, getattr(self, name))
        for name in (
            "austenite_start_C",
            "austenite_finish_C",
            "martensite_start_C",
            "martensite_finish_C",
        ):
            _check_finite(s, name, getattr(self, name))
        _check_fraction(s, "max_transformation_strain", self.max_transformation_strain, open_low=True)
        _check_nonnegative(s, "cc_slope_austenite_Pa_per_K", self.cc_slope_austenite_Pa_per_K)
        _check_nonnegative(s, "cc_slope_martensite_Pa_per_K", self.cc_slope_martensite_Pa_per_K)
        for part in ("toe", "tail"):
            width = getattr(self, f"branch_{part}_width_K")
            frac = getattr(self, f"branch_{part}_fraction")
            _check_nonnegative(s, f"branch_{part}_width_K", width)
            _check_fraction(s, f"branch_{part}_fraction", frac)
            if (width > 0) != (frac > 0):
                raise ParameterError(
                    f"wire.branch_{part}_width_K={width!r} and wire.branch_{part}_fraction={frac!r} "
                    f"must be both zero or both positive"
                )
        if self.branch_toe_fraction + self.branch_tail_fraction >= 1.0:
            raise ParameterError(
                f"wire.branch_toe_fraction={self.branch_toe_fraction!r} + wire.branch_tail_fraction="
                f"{self.branch_tail_fraction!r} must be below 1 (the linear part between As and Af)"
            )
        if self.austenite_start_C >= self.austenite_finish_C:
            raise ParameterError(
                f"wire.austenite_start_C={self.austenite_start_C!r} must be below "
                f"wire.austenite_finish_C={self.austenite_finish_C!r}"
            )
        if self.martensite_finish_C >= self.martensite_start_C:
            raise ParameterError(
                f"wire.martensite_finish_C={self.martensite_finish_C!r} must be below "
                f"wire.martensite_start_C={self.martensite_start_C!r}"
            )
        if self.martensite_finish_C > self.austenite_start_C:
            raise ParameterError(
                f"wire.martensite_finish_C={self.martensite_finish_C!r} must not exceed "
                f"wire.austenite_start_C={self.austenite_start_C!r} (the cooling branch must "
                f"lie left of the heating branch)"
            )
        if self.martensite_start_C > self.austenite_finish_C:
            raise ParameterError(
                f"wire.martensite_start_C={self.martensite_start_C!r} must not exceed "
                f"wire.austenite_finish_C={self.austenite_finish_C!r}"
            )

    # derived, per wire
    @property
    def cross_section_m2(self) -> float:
        return math.pi * self.diameter_m**2 / 4.0

    @property
    def surface_m2(self) -> float:
        return math.pi * self.diameter_m * self.length_m

    @property
    def volume_m3(self) -> float:
        return self.cross_section_m2 * self.length_m

    @property
    def mass_kg(self) -> float:
        return self.density_kg_per_m3 * self.volume_m3

    @property
    def resistance_ohm(self) -> float:
        return self.resistivity_ohm_m * self.length_m / self.cross_section_m2


@dataclass(frozen=True)
class BundleParams:
    """The bundle: wires mechanically in parallel; electrically sets in parallel of
    wires in series (Section 4: 8 sets in parallel, so 6 wires in series each).

    ``resistance_ohm = 0`` (the default) derives the bundle resistance from the
    wire resistivity and geometry; a positive value is taken as measured.
    """

    wire_count: int = 48
    sets_in_parallel: int = 8
    wires_in_series: int = 6
    resistance_ohm: float = 0.0  # 0 = derive from wire resistivity and geometry

    def __post_init__(self) -> None:
        s = "bundle"
        _check_int(s, "wire_count", self.wire_count)
        _check_int(s, "sets_in_parallel", self.sets_in_parallel)
        _check_int(s, "wires_in_series", self.wires_in_series)
        _check_nonnegative(s, "resistance_ohm", self.resistance_ohm)
        if self.sets_in_parallel * self.wires_in_series != self.wire_count:
            raise ParameterError(
                f"bundle.sets_in_parallel={self.sets_in_parallel} x bundle.wires_in_series="
                f"{self.wires_in_series} = {self.sets_in_parallel * self.wires_in_series} "
                f"must equal bundle.wire_count={self.wire_count}"
            )


@dataclass(frozen=True)
class ThermalParams:
    """Convection to the surroundings, Eq. (2): Table 1 gives h = 80-110 W/(m^2 K),
    ambient 20-30 C (Section 4).

    Calibrated (``smabundle.experiments.calibrate``, CALIBRATION_POWER_BUDGET): the
    ends of both ranges that cool fastest, so that the paper's square wave returns
    within its relaxation span (the nominal values were 100 and 25 C).
    """

    heat_transfer_W_per_m2K: float = 110.0
    ambient_C: float = 20.0

    def __post_init__(self) -> None:
        _check_positive("thermal", "heat_transfer_W_per_m2K", self.heat_transfer_W_per_m2K)
        _check_finite("thermal", "ambient_C", self.ambient_C)
        if not -50.0 <= self.ambient_C <= 60.0:
            raise ParameterError(
                f"thermal.ambient_C={self.ambient_C!r} must be in [-50, 60] C (room conditions)"
            )


@dataclass(frozen=True)
class LoadParams:
    """The payload hanging from the bundle, Eq. (31): 4.99 kg (11 lb) in Section 6.

    The paper names a friction/disturbance force F_f without a value: a viscous
    damping and a Coulomb friction force are offered, both chosen in docs/model.md.
    """

    mass_kg: float = 4.99
    damping_N_s_per_m: float = 50.0
    coulomb_friction_N: float = 0.0
    gravity_m_per_s2: float = 9.81

    def __post_init__(self) -> None:
        _check_positive("load", "mass_kg", self.mass_kg)
        _check_nonnegative("load", "damping_N_s_per_m", self.damping_N_s_per_m)
        _check_nonnegative("load", "coulomb_friction_N", self.coulomb_friction_N)
        _check_positive("load", "gravity_m_per_s2", self.gravity_m_per_s2)


@dataclass(frozen=True)
class RigParams:
    """The drive electronics, Section 4: a 10x power op-amp on a 0-3 V command,
    48 V / 10 A supply, the bundle voltage limited to 30 V, 400 mA per wire."""

    amplifier_gain: float = 10.0
    supply_V: float = 48.0
    supply_current_A: float = 10.0
    voltage_limit_V: float = 30.0
    max_current_per_wire_A: float = 0.4

    def __post_init__(self) -> None:
        for name in (
            "amplifier_gain",
            "supply_V",
            "supply_current_A",
            "voltage_limit_V",
            "max_current_per_wire_A",
        ):
            _check_positive("rig", name, getattr(self, name))
        if self.voltage_limit_V > self.supply_V:
            raise ParameterError(
                f"rig.voltage_limit_V={self.voltage_limit_V!r} must not exceed "
                f"rig.supply_V={self.supply_V!r}"
            )

    @property
    def command_max_V(self) -> float:
        """The amplifier input that gives the voltage limit (3 V for the paper)."""
        return self.voltage_limit_V / self.amplifier_gain


@dataclass(frozen=True)
class SensorParams:
    """Sensors and filters of Section 4. Noise levels are our choice (docs/model.md)."""

    position_range_m: float = 0.0381
    position_linearity_fraction: float = 0.00361  # +-0.361 % of full scale
    position_noise_m: float = 2e-6  # 1-sigma white noise
    adc_bits: int = 0  # 0 = no quantization
    position_rest_reading_m: float = 0.002  # transducer reading at rest (tared away), lets a sag below rest be seen
    load_cell_range_N: float = 445.0
    load_cell_accuracy_N: float = 0.445
    shunt_ohm: float = 0.001  # 1 mV/A
    current_noise_A: float = 1e-3
    filter_cutoff_Hz: float = 25.0
    filter_order: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        s = "sensors"
        for name in ("position_range_m", "load_cell_range_N", "shunt_ohm", "filter_cutoff_Hz"):
            _check_positive(s, name, getattr(self, name))
        for name in (
            "position_linearity_fraction",
            "position_noise_m",
            "position_rest_reading_m",
            "load_cell_accuracy_N",
            "current_noise_A",
        ):
            _check_nonnegative(s, name, getattr(self, name))
        _check_int(s, "adc_bits", self.adc_bits, minimum=0)
        _check_int(s, "filter_order", self.filter_order, minimum=1)
        _check_int(s, "seed", self.seed, minimum=0)


@dataclass(frozen=True)
class SimParams:
    """Two clocks: the control period and a whole number of physics substeps in it."""

    control_rate_Hz: float = 200.0
    substeps: int = 50  # 10 kHz physics

    def __post_init__(self) -> None:
        _check_positive("sim", "control_rate_Hz", self.control_rate_Hz)
        _check_int("sim", "substeps", self.substeps)

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.control_rate_Hz

    @property
    def substep_s(self) -> float:
        return self.control_period_s / self.substeps


@dataclass(frozen=True)
class SpreadParams:
    """Per-wire spread of the bundle (the homogeneous case of the paper is
    ``groups = 1`` with zero spread). Calibrated in docs/reproduction.md.

    ``groups`` wire groups are simulated, each with its own resistance,
    convection and transformation temperatures, all sharing one load.
    """

    # Calibrated by smabundle.experiments.calibrate (docs/reproduction.md, "The rise-time
    # problem"): 12 groups; spreads mid-range of their plausible values (Flexinol
    # resistance tolerance ~5-10 %, inner/outer wires +-15 % in h, lot spread of the
    # transformation temperatures ~3-5 K); the extra heat capacity solved by bisection
    # for the published 0.53 s rise (an effective value: see what remains unexplained).
    groups: int = 12
    resistance_rel_std: float = 0.05
    heat_transfer_rel_std: float = 0.10
    transformation_temp_std_K: float = 3.0
    # extra single-phase heat capacity per wire (end plates, crimps), as a fraction of the
    # wire's own single-phase heat capacity: mean and relative spread
    extra_heat_capacity_fraction: float = 6.53
    extra_heat_capacity_rel_std: float = 0.2
    seed: int = 0

    def __post_init__(self) -> None:
        s = "spread"
        _check_int(s, "groups", self.groups)
        for name in (
            "resistance_rel_std",
            "heat_transfer_rel_std",
            "transformation_temp_std_K",
            "extra_heat_capacity_fraction",
            "extra_heat_capacity_rel_std",
        ):
            _check_nonnegative(s, name, getattr(self, name))
        _check_int(s, "seed", self.seed, minimum=0)


@dataclass(frozen=True)
class Config:
    """The whole actuator, rig and simulation configuration."""

    wire: WireParams = field(default_factory=WireParams)
    bundle: BundleParams = field(default_factory=BundleParams)
    thermal: ThermalParams = field(default_factory=ThermalParams)
    load: LoadParams = field(default_factory=LoadParams)
    rig: RigParams = field(default_factory=RigParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    sim: SimParams = field(default_factory=SimParams)
    spread: SpreadParams = field(default_factory=SpreadParams)

    def __post_init__(self) -> None:
        max_current_A = self.rig.max_current_per_wire_A * self.bundle.sets_in_parallel
        current_A = self.rig.voltage_limit_V / self.bundle_resistance_ohm
        if current_A > max_current_A * (1 + 1e-9):
            raise ParameterError(
                f"rig.voltage_limit_V={self.rig.voltage_limit_V!r} drives "
                f"{current_A:.3g} A into {self.bundle_resistance_ohm:.3g} ohm, more than the "
                f"allowed {max_current_A:.3g} A (rig.max_current_per_wire_A="
                f"{self.rig.max_current_per_wire_A!r} x {self.bundle.sets_in_parallel} sets)"
            )

    # ------------------------------------------------------------- derived quantities
    @property
    def bundle_resistance_ohm(self) -> float:
        """Bundle resistance: given, or sets in parallel of wires in series."""
        if self.bundle.resistance_ohm > 0:
            return self.bundle.resistance_ohm
        return self.wire.resistance_ohm * self.bundle.wires_in_series / self.bundle.sets_in_parallel

    @property
    def surface_area_total_m2(self) -> float:
        return self.wire.surface_m2 * self.bundle.wire_count

    @property
    def volume_total_m3(self) -> float:
        return self.wire.volume_m3 * self.bundle.wire_count

    @property
    def heat_capacity_single_phase_J_per_K(self) -> float:
        return self.wire.density_kg_per_m3 * self.volume_total_m3 * self.wire.specific_heat_J_per_kgK

    @property
    def heat_capacity_transforming_J_per_K(self) -> float:
        return (
            self.wire.density_kg_per_m3
            * self.volume_total_m3
            * self.wire.specific_heat_transforming_J_per_kgK
        )

    @property
    def stroke_full_m(self) -> float:
        """Displacement of a full martensite-to-austenite transformation, L0 H (Eq. 33)."""
        return self.wire.length_m * self.wire.max_transformation_strain

    def derived(self) -> dict[str, float]:
        """Derived quantities, SI, keyed with units (``smabundle params --json``)."""
        return {
            "bundle_resistance_ohm": self.bundle_resistance_ohm,
            "wire_resistance_ohm": self.wire.resistance_ohm,
            "surface_area_total_m2": self.surface_area_total_m2,
            "volume_total_m3": self.volume_total_m3,
            "heat_capacity_single_phase_J_per_K": self.heat_capacity_single_phase_J_per_K,
            "heat_capacity_transforming_J_per_K": self.heat_capacity_transforming_J_per_K,
            # the calibrated effective extra capacity (docs/reproduction.md), its nominal value
            "heat_capacity_extra_J_per_K": self.spread.extra_heat_capacity_fraction
            * self.heat_capacity_single_phase_J_per_K,
            "heat_transfer_coefficient_W_per_m2K": self.thermal.heat_transfer_W_per_m2K,
            "ambient_C": self.thermal.ambient_C,
            "load_mass_kg": self.load.mass_kg,
            "stroke_full_mm": self.stroke_full_m * 1e3,
            "max_current_A": self.rig.voltage_limit_V / self.bundle_resistance_ohm,
            "control_period_s": self.sim.control_period_s,
            "substep_s": self.sim.substep_s,
        }

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return {f.name: dataclasses.asdict(getattr(self, f.name)) for f in fields(self)}


#: Table 1 and Section 4 of Lee & Mavroidis (2002), with the choices of docs/model.md and
#: the rise-time calibration of smabundle.experiments.calibrate (docs/reproduction.md).
PAPER = Config()

#: The paper's homogeneous bundle taken literally: Table 1 and Section 4 at their nominal
#: values (linear 10 K branches, one wire group, no spread, h = 100 W/(m^2 K), ambient
#: 25 C). The closed forms of docs/model.md hold for it; PAPER is it plus the calibration.
HOMOGENEOUS = Config(
    wire=replace(WireParams(), branch_toe_width_K=0.0, branch_toe_fraction=0.0,
                 branch_tail_width_K=0.0, branch_tail_fraction=0.0),
    thermal=ThermalParams(heat_transfer_W_per_m2K=100.0, ambient_C=25.0),
    spread=SpreadParams(groups=1, resistance_rel_std=0.0, heat_transfer_rel_std=0.0,
                        transformation_temp_std_K=0.0, extra_heat_capacity_fraction=0.0,
                        extra_heat_capacity_rel_std=0.0),
)


# --------------------------------------------------------------------------- overrides


def _section_types() -> dict[str, type]:
    return {f.name: type(getattr(PAPER, f.name)) for f in fields(Config)}


def _nearest(name: str, options: Iterable[str]) -> str:
    match = difflib.get_close_matches(name, list(options), n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _coerce(section: str, name: str, current: Any, value: Any) -> Any:
    """Coerce ``value`` to the type of the field's current value, or refuse."""
    where = f"{section}.{name}={value!r}"
    if isinstance(current, bool):
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where} must be true or false")
    if isinstance(current, int):
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ConfigError(f"{where} must be a whole number")
        try:
            as_float = float(value)
        except ValueError:
            raise ConfigError(f"{where} must be a whole number") from None
        if not as_float.is_integer():
            raise ConfigError(f"{where} must be a whole number")
        return int(as_float)
    if isinstance(current, float):
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ConfigError(f"{where} must be a number")
        try:
            return float(value)
        except ValueError:
            raise ConfigError(f"{where} must be a number") from None
    return value


def apply_overrides(config: Config, overrides: Mapping[str, Mapping[str, Any]]) -> Config:
    """Return ``config`` with ``{section: {field: value}}`` applied and validated."""
    sections = _section_types()
    new_sections: dict[str, Any] = {}
    for section, values in overrides.items():
        if section not in sections:
            raise ConfigError(
                f"unknown configuration section {section!r}{_nearest(section, sections)}; "
                f"expected one of {', '.join(sections)}"
            )
        if not isinstance(values, Mapping):
            raise ConfigError(f"configuration section {section!r} must be a table of fields")
        current = new_sections.get(section, getattr(config, section))
        names = [f.name for f in fields(current)]
        changes = {}
        for name, value in values.items():
            if name not in names:
                raise ConfigError(
                    f"unknown field {section}.{name}{_nearest(name, names)}; "
                    f"expected one of {', '.join(names)}"
                )
            changes[name] = _coerce(section, name, getattr(current, name), value)
        new_sections[section] = replace(current, **changes)
    return replace(config, **new_sections)


def parse_set(items: Iterable[str]) -> dict[str, dict[str, str]]:
    """Parse ``section.field=value`` strings into an override mapping."""
    out: dict[str, dict[str, str]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not sep or not dot or not section or not name:
            raise ConfigError(f"--set {item!r} must look like section.field=value")
        out.setdefault(section, {})[name] = value.strip()
    return out


def load_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"configuration file {str(p)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"configuration file {str(p)!r} is not valid TOML: {exc}") from None


def resolve_config(
    path: str | Path | None = None, sets: Iterable[str] = (), base: Config = PAPER
) -> Config:
    """The configuration: ``base`` (the paper's), then the TOML file, then ``--set`` items."""
    config = base
    if path is not None:
        config = apply_overrides(config, load_toml(path))
    sets = list(sets)
    if sets:
        config = apply_overrides(config, parse_set(sets))
    return config
