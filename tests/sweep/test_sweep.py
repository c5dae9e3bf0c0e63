"""Sweeps: per-sample metrics equal single runs, statistics, reproducibility, Dask, the CLI."""

import json

import numpy as np
import pytest

from smabundle.cli import main
from smabundle.control import make_controller
from smabundle.experiments.paper import result_metrics
from smabundle.params import PAPER
from smabundle.sim.closed_loop import simulate
from smabundle.sweep import run_sweep
from smabundle.sweep.sampling import config_for, parse_vary
from smabundle.sweep.stats import distribution, summarize

VARY = ["h=80:110", "R=10:13", "ambient=20:30"]


@pytest.fixture(scope="module")
def local_sweep():
    return run_sweep(PAPER, "step", "lqr", 6, VARY, seed=11, workers=1, chunk=4, progress=False)


def test_sample_metrics_equal_single_runs(local_sweep):
    r = local_sweep
    assert r.values.shape == (6, 3) and len(r.metrics) == 6
    ctrl = make_controller("lqr", PAPER)  # designed once, on the nominal configuration
    varies = [parse_vary(v, PAPER) for v in VARY]
    for i in (0, 5):
        c = config_for(PAPER, varies, r.values[i])
        single = simulate(c, ctrl, "step:1", 10.0, seed=11)
        assert r.metrics[i] == result_metrics(single)


def test_summary_statistics(local_sweep):
    s = local_sweep.summary
    rms = np.array([m["rms_error_mm"] for m in local_sweep.metrics])
    d = s["metrics"]["rms_error_mm"]
    assert d["min"] == rms.min() and d["max"] == rms.max()
    assert d["p50"] == pytest.approx(np.median(rms), rel=1e-15)
    assert d["p5"] == pytest.approx(np.percentile(rms, 5), rel=1e-15)
    assert s["parameters"]["h"]["min"] >= 80 and s["parameters"]["h"]["max"] < 110
    # the step's published figures (Fig. 3-4): six per controller
    assert [t["figure"] for t in s["targets"]] == ["Fig. 3", "Fig. 3", "Fig. 4", "Fig. 4", "Fig. 4", "Fig. 4"]
    hold = np.array([m["hold_voltage_V"] for m in local_sweep.metrics])
    expected = np.mean((hold >= 12.0) & (hold <= 18.0))
    assert s["targets"][3]["quantity"] == "voltage to hold 1 mm"
    assert s["targets"][3]["fraction_meeting"] == pytest.approx(expected)
    worst = s["worst"]["samples"]
    assert worst[0]["rms_error_mm"] == rms.max()
    assert worst[0]["parameters"]["h"] == local_sweep.values[int(np.argmax(rms)), 0]


def test_fraction_meeting_on_hand_made_metrics():
    ms = [{"hold_voltage_V": v, "peak_voltage_V": 30.0} for v in (11.0, 13.0, 15.0, 19.0)]
    s = summarize(ms, np.zeros((4, 0)), [], "h2", "step", worst=2, rank_by="hold_voltage_V")
    by = {t["quantity"]: t["fraction_meeting"] for t in s["targets"]}
    assert by["voltage to hold 1 mm"] == 0.5
    assert by["voltage at motion start"] == 1.0
    assert by["1 mm step: rise time 0.1 -> 0.9 mm"] == 0.0  # missing: fails, never passes by default
    assert s["fraction_meeting_all"] == 0.0
    assert [w["sample"] for w in s["worst"]["samples"]] == [3, 2]
    assert distribution(np.array([1.0, np.nan, 3.0])) == {"min": 1.0, "p5": 1.1, "p50": 2.0, "p95": 2.9,
                                                          "max": 3.0, "undefined": 1}


def test_reproducible_and_process_pool(local_sweep):
    again = run_sweep(PAPER, "step", "lqr", 6, VARY, seed=11, workers=2, progress=False)
    assert np.array_equal(again.values, local_sweep.values)
    assert again.metrics == local_sweep.metrics


def test_dask_local_cluster(local_sweep):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        r = run_sweep(PAPER, "step", "lqr", 6, VARY, seed=11, scheduler=cluster.scheduler_address,
                      chunk=3, progress=False)
    assert np.array_equal(r.values, local_sweep.values)
    assert r.metrics == local_sweep.metrics


def test_cli_json_and_files(tmp_path, capsys):
    rc = main(["sweep", "--experiment", "step", "--controller", "pid", "--samples", "3", "--vary", "h=90:100",
               "--seed", "2", "--workers", "1", "--out", str(tmp_path), "--json", "--quiet", "--no-figure"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 3 and out["controller"] == "pid" and out["vary"] == {"h": [90.0, 100.0]}
    lines = (tmp_path / "samples.csv").read_text().splitlines()
    assert lines[0].startswith("sample,h,") and len(lines) == 4
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 2


def test_cli_errors(tmp_path, capsys):
    assert main(["sweep", "--samples", "2", "--vary", "h=110:80", "--out", str(tmp_path)]) == 2
    assert "above the high end" in capsys.readouterr().err
    assert main(["sweep", "--samples", "2", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert "workers=0" in capsys.readouterr().err


def test_histogram_figure(local_sweep, tmp_path):
    from smabundle.sweep.output import write_outputs

    files = write_outputs(tmp_path, local_sweep)
    from pathlib import Path

    assert Path(files["histograms"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
