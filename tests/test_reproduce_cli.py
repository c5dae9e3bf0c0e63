"""``smabundle reproduce`` and ``smabundle simulate`` end to end (short runs)."""

import json

import pytest

from smabundle.cli import main


def test_reproduce_smoke(tmp_path, capsys):
    # a quarter of each experiment: the calibrated bundle starts to move ~1 s after the step
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--duration-scale", "0.25"]) == 0
    err = capsys.readouterr().err
    assert "[9/9] pid square" in err and "published figures reproduced" in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"lqr", "h2", "pid"}
    for per in metrics.values():
        assert set(per) == {"step", "staircase", "square"}
        assert per["step"]["peak_voltage_V"] == pytest.approx(30.0)  # saturated at motion start
        assert per["step"]["rise_time_s"] is not None
    for name in ("fig3_step", "fig4_voltage_force_estimation", "fig5_staircase", "fig6_square"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| Fig.") or line.startswith("| Sec.")]
    assert len(rows) == 20 and all(line.endswith("| PASS |") or line.endswith("| FAIL |") for line in rows)
    assert "Shortened run" in report


def test_simulate_json(capsys):
    assert main(["simulate", "--controller", "pid", "--reference", "step:1", "--duration", "1", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["controller"] == "pid" and payload["duration_s"] == pytest.approx(1.0)
    assert payload["metrics"]["peak_voltage_V"] <= 30.0


def test_simulate_out_and_csv(tmp_path, capsys):
    ref = tmp_path / "ref.csv"
    ref.write_text("time_s,position_mm\n0,0\n0.5,1.5\n")
    out = tmp_path / "run"
    assert main(["simulate", "--controller", "pid", "--reference", f"csv:{ref}", "--duration", "1",
                 "--out", str(out), "--set", "sensors.seed=3"]) == 0
    text = capsys.readouterr().out
    assert "wrote traces" in text
    assert json.loads((out / "traces.json").read_text())["seed"] == 3
    assert len((out / "traces.csv").read_text().splitlines()) == 201


@pytest.mark.parametrize(
    "argv, match",
    [(["simulate", "--reference", "csv:/nonexistent.csv"], "does not exist"),
     (["simulate", "--reference", "ramp:2"], "not known"),
     (["simulate", "--controller", "pid", "--duration", "-1"], "duration_s"),
     (["reproduce", "--set", "sensors.filter_order=0"], "filter_order")],
)
def test_user_errors_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err
