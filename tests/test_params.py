"""Parameter validation and overrides (issue 2: every bad input gets one clear error)."""

import math

import pytest

from smabundle.errors import ConfigError, ParameterError
from smabundle.params import (
    PAPER,
    BundleParams,
    Config,
    LoadParams,
    RigParams,
    ThermalParams,
    WireParams,
    apply_overrides,
    resolve_config,
)


def test_paper_values_table1_and_section4():
    # Table 1 and Section 4 of Lee & Mavroidis (2002)
    w = PAPER.wire
    assert (w.diameter_m, w.length_m, w.density_kg_per_m3) == (150e-6, 0.305, 6450.0)
    assert (w.austenite_start_C, w.austenite_finish_C) == (68.0, 78.0)
    assert (w.martensite_start_C, w.martensite_finish_C) == (52.0, 42.0)
    assert (w.specific_heat_J_per_kgK, w.specific_heat_transforming_J_per_kgK) == (235.0, 2695.0)
    assert PAPER.bundle.wire_count == 48 and PAPER.bundle.sets_in_parallel == 8
    assert PAPER.load.mass_kg == 4.99 and PAPER.rig.voltage_limit_V == 30.0


def test_derived_quantities_closed_forms():
    d = PAPER.derived()
    area = math.pi * (150e-6) ** 2 / 4
    r_wire = 85e-8 * 0.305 / area
    assert d["wire_resistance_ohm"] == pytest.approx(r_wire, rel=1e-12)
    # 6 wires in series, 8 sets in parallel; Section 4 quotes 10-13 ohm
    assert d["bundle_resistance_ohm"] == pytest.approx(r_wire * 6 / 8, rel=1e-12)
    assert 10.0 <= d["bundle_resistance_ohm"] <= 13.0
    assert d["surface_area_total_m2"] == pytest.approx(48 * math.pi * 150e-6 * 0.305, rel=1e-12)
    mass = 6450 * 48 * area * 0.305
    assert d["heat_capacity_single_phase_J_per_K"] == pytest.approx(mass * 235, rel=1e-12)
    assert d["heat_capacity_transforming_J_per_K"] == pytest.approx(mass * 2695, rel=1e-12)
    f = PAPER.spread.extra_heat_capacity_fraction
    assert d["heat_capacity_extra_J_per_K"] == pytest.approx(f * mass * 235, rel=1e-12)
    assert d["stroke_full_mm"] == pytest.approx(0.305 * 0.05 * 1e3, rel=1e-12)
    # 30 V into ~11 ohm is below 8 sets x 400 mA = 3.2 A (Section 4)
    assert d["max_current_A"] < 3.2


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"austenite_start_C": 80.0}, ["wire.austenite_start_C=80.0", "austenite_finish_C=78.0"]),
        ({"austenite_start_C": 78.0}, ["wire.austenite_start_C=78.0", "below"]),
        ({"martensite_finish_C": 52.0}, ["wire.martensite_finish_C=52.0", "martensite_start_C=52.0"]),
        ({"martensite_finish_C": 70.0, "martensite_start_C": 75.0}, ["martensite_finish_C=70.0"]),
        ({"diameter_m": 0.0}, ["wire.diameter_m=0.0", "positive"]),
        ({"diameter_m": -1e-4}, ["wire.diameter_m=-0.0001", "positive"]),
        ({"length_m": math.inf}, ["wire.length_m=inf", "finite"]),
        ({"density_kg_per_m3": math.nan}, ["wire.density_kg_per_m3=nan", "finite"]),
        ({"youngs_martensite_Pa": "28e9"}, ["wire.youngs_martensite_Pa='28e9'", "number"]),
        ({"max_transformation_strain": 1.5}, ["max_transformation_strain=1.5"]),
        ({"cc_slope_austenite_Pa_per_K": -1.0}, ["cc_slope_austenite_Pa_per_K=-1.0"]),
    ],
)
def test_wire_refusals_name_field_and_value(kwargs, words):
    with pytest.raises(ParameterError) as info:
        WireParams(**kwargs)
    msg = str(info.value)
    assert "\n" not in msg
    for word in words:
        assert word in msg


def test_other_sections_refuse_non_positive():
    with pytest.raises(ParameterError, match=r"load.mass_kg=0.0 must be positive"):
        LoadParams(mass_kg=0.0)
    with pytest.raises(ParameterError, match=r"load.damping_N_s_per_m=-1.0 must be >= 0"):
        LoadParams(damping_N_s_per_m=-1.0)
    with pytest.raises(ParameterError, match=r"thermal.heat_transfer_W_per_m2K=0.0"):
        ThermalParams(heat_transfer_W_per_m2K=0.0)
    with pytest.raises(ParameterError, match=r"rig.amplifier_gain=-10.0"):
        RigParams(amplifier_gain=-10.0)
    with pytest.raises(ParameterError, match=r"bundle.wire_count=48.0 must be a whole number"):
        BundleParams(wire_count=48.0)


def test_topology_mismatch():
    with pytest.raises(ParameterError) as info:
        BundleParams(wire_count=48, sets_in_parallel=8, wires_in_series=5)
    assert "= 40 must equal bundle.wire_count=48" in str(info.value)


def test_over_current_refused_with_the_current_it_implies():
    # 30 V into 11.0 ohm is 2.73 A; 8 sets x 0.3 A = 2.4 A allowed
    with pytest.raises(ParameterError) as info:
        Config(rig=RigParams(max_current_per_wire_A=0.3))
    msg = str(info.value)
    assert "2.73 A" in msg and "2.4 A" in msg and "rig.voltage_limit_V=30.0" in msg
    # a measured low resistance is refused too
    with pytest.raises(ParameterError, match="more than the allowed"):
        Config(bundle=BundleParams(resistance_ohm=5.0))


def test_unknown_key_suggests_nearest():
    with pytest.raises(ConfigError) as info:
        resolve_config(sets=["wire.austenite_strat_C=70"])
    assert "did you mean 'austenite_start_C'" in str(info.value)
    with pytest.raises(ConfigError, match="did you mean 'thermal'"):
        resolve_config(sets=["thermall.ambient_C=25"])


def test_wrong_type_refused():
    with pytest.raises(ConfigError, match=r"bundle.wire_count='4x' must be a whole number"):
        resolve_config(sets=["bundle.wire_count=4x"])
    with pytest.raises(ConfigError, match=r"thermal.ambient_C='warm' must be a number"):
        resolve_config(sets=["thermal.ambient_C=warm"])
    with pytest.raises(ConfigError, match="must look like section.field=value"):
        resolve_config(sets=["ambient_C=25"])


def test_toml_and_set_overrides(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[thermal]\nheat_transfer_W_per_m2K = 90\n[load]\nmass_kg = 5.5\n")
    c = resolve_config(f, ["load.mass_kg=6"])
    assert c.thermal.heat_transfer_W_per_m2K == 90.0
    assert c.load.mass_kg == 6.0  # --set wins over the file
    assert c.wire == PAPER.wire
    with pytest.raises(ConfigError, match="does not exist"):
        resolve_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[thermal\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        resolve_config(bad)


def test_spread_fields_validated():
    with pytest.raises(ParameterError, match="spread.groups=0"):
        apply_overrides(PAPER, {"spread": {"groups": 0}})
    with pytest.raises(ParameterError, match="spread.extra_heat_capacity_fraction=-0.1"):
        apply_overrides(PAPER, {"spread": {"extra_heat_capacity_fraction": -0.1}})
