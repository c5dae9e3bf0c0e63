"""``smabundle design``: the JSON keys and values, the table, errors."""

import json

import pytest

from smabundle import cli


def _json(capsys, *argv):
    assert cli.main(["design", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_lqr(capsys):
    out = _json(capsys, "--method", "lqr")
    for key in ("K", "L", "controller_poles", "estimator_poles", "h2_norm", "x_ss_per_mm", "u_ss_per_mm"):
        assert key in out
    assert out["K"][0][0] == pytest.approx(18.01356, rel=1e-6)
    assert out["L"][0][0] == pytest.approx(1.110429, rel=1e-6)
    assert out["controller_poles"][0] == pytest.approx(out["Ad"][0][0] - out["Bd"][0][0] * out["K"][0][0])
    assert out["x_ss_per_mm"][0][0] == pytest.approx(1 / out["Cd"][0][0], rel=1e-12)
    assert out["h2_norm"] > 0 and out["published"] == {"K": 18.01356, "L": 1.110429}


def test_json_h2_and_table1(capsys):
    out = _json(capsys, "--method", "h2")
    assert out["K"][0][0] == pytest.approx(18.65029, rel=1e-4)
    assert out["L_predictor"][0][0] == pytest.approx(1.109502, rel=1e-6)
    t1 = _json(capsys, "--method", "h2", "--calibration", "table1")
    assert t1["model"]["output_gain_mm_per_K"] == pytest.approx(1.525)
    assert t1["K"][0][0] != pytest.approx(out["K"][0][0], rel=0.1)


def test_config_override(capsys):
    out = _json(capsys, "--method", "lqr", "--calibration", "table1",
                "--set", "thermal.heat_transfer_W_per_m2K=90")
    assert out["model"]["h_W_per_m2K"] == 90.0


def test_human_table(capsys):
    assert cli.main(["design", "--method", "lqr"]) == 0
    text = capsys.readouterr().out
    assert "18.01356" in text and "1.110429" in text and "controller poles" in text


def test_bad_override_is_one_line_exit_2(capsys):
    assert cli.main(["design", "--method", "lqr", "--set", "thermal.nope=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown field thermal.nope" in err[0]
