"""CLI: smabundle params / openloop / linear, and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

from smabundle.cli import main
from smabundle.params import PAPER
from smabundle.sim.integrate import simulate_openloop

DERIVED_KEYS = {
    "bundle_resistance_ohm", "surface_area_total_m2", "heat_capacity_single_phase_J_per_K",
    "heat_capacity_transforming_J_per_K", "heat_transfer_coefficient_W_per_m2K", "ambient_C",
    "load_mass_kg", "stroke_full_mm",
}


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_params_json_and_table(capsys):
    data = _json(capsys, ["params", "--json"])
    assert DERIVED_KEYS <= set(data["derived"])
    assert data["derived"]["bundle_resistance_ohm"] == pytest.approx(PAPER.bundle_resistance_ohm)
    assert data["derived"]["stroke_full_mm"] == pytest.approx(15.25)
    assert data["wire"]["austenite_start_C"] == 68.0
    data = _json(capsys, ["params", "--json", "--set", "load.mass_kg=6", "--set",
                          "thermal.ambient_C=22"])
    assert data["derived"]["load_mass_kg"] == 6.0 and data["derived"]["ambient_C"] == 22.0
    assert main(["params"]) == 0
    out = capsys.readouterr().out
    assert "wire.austenite_start_C" in out and "W/(m^2 K)" in out and "derived.stroke_full_mm" in out


def test_params_config_file(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[thermal]\nheat_transfer_W_per_m2K = 90.0\n")
    data = _json(capsys, ["params", "--json", "--config", str(f)])
    assert data["derived"]["heat_transfer_coefficient_W_per_m2K"] == 90.0


def test_openloop_json_matches_the_library(capsys, tmp_path):
    data = _json(capsys, ["openloop", "--voltage", "25", "--duration", "3", "--json",
                          "--out", str(tmp_path / "ol")])
    expected = simulate_openloop(PAPER, 25.0, 3.0).final()
    for key in ("temperature_C", "austenite_fraction", "displacement_mm", "force_kg", "current_A"):
        assert data[key] == pytest.approx(expected[key], rel=1e-12)
    assert data["displacement_mm"] > 1.0
    assert (tmp_path / "ol" / "openloop.csv").stat().st_size > 1000
    png = (tmp_path / "ol" / "openloop.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["openloop", "--voltage", "5", "--duration", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "displacement" in out and "mm" in out and "kg" in out


def test_linear_json(capsys):
    data = _json(capsys, ["linear", "--json"])
    for key in ("A", "B", "C", "D", "Ad", "Bd", "Cd", "Dd", "Ts_s", "T_prime_C"):
        assert key in data
    assert data["C"] == [[pytest.approx(1.525)]]
    assert data["Ts_s"] == 0.005 and data["T_prime_C"] == 25.0
    single = _json(capsys, ["linear", "--json", "--heat-capacity", "single"])
    assert single["A"][0][0] == pytest.approx(data["A"][0][0] * 2695 / 235)
    assert main(["linear"]) == 0
    assert "1/s" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, words",
    [
        (["openloop", "--voltage", "nan", "--duration", "1"], "voltage_V=nan"),
        (["openloop", "--voltage", "31", "--duration", "1"], "voltage_V=31.0"),
        (["openloop", "--voltage", "-1", "--duration", "1"], "voltage_V=-1.0"),
        (["openloop", "--voltage", "10", "--duration", "0"], "duration_s=0.0"),
        (["openloop", "--voltage", "10", "--duration", "-3"], "duration_s=-3.0"),
        (["params", "--set", "wire.austenite_start_C=80"], "wire.austenite_start_C=80.0 must be below"),
        (["params", "--set", "wire.martensite_finish_C=55"], "wire.martensite_finish_C=55.0"),
        (["params", "--set", "bundle.sets_in_parallel=6"], "must equal bundle.wire_count=48"),
        (["params", "--set", "wire.austenite_strat_C=70"], "did you mean 'austenite_start_C'"),
        (["params", "--set", "load.mass_kg=heavy"], "load.mass_kg='heavy' must be a number"),
        (["params", "--set", "load.mass_kg=-1"], "load.mass_kg=-1.0 must be positive"),
        (["params", "--set", "rig.max_current_per_wire_A=0.2"], "more than the allowed"),
        (["linear", "--config", "/nonexistent/x.toml"], "does not exist"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, argv, words):
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"smabundle {argv[0]}: error: ")
    assert words in err
    assert "Traceback" not in captured.err


def test_subprocess_exit_code_and_single_line():
    proc = subprocess.run(
        [sys.executable, "-m", "smabundle", "openloop", "--voltage", "nan", "--duration", "1"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "smabundle openloop: error: voltage_V=nan must be within the rig's command range "
        "0..30 V (rig.voltage_limit_V)"
    ]
    assert proc.stdout == ""
