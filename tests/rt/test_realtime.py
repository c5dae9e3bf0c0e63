"""Against the wall clock: a short real-time run through `smabundle rig-sim` over a pty, and
the exit codes of `smabundle run` on SIGINT/SIGTERM (0 V and a clean close)."""

import signal
import subprocess
import sys
import time
from datetime import datetime

import numpy as np
import pytest

from smabundle.params import PAPER
from smabundle.rt.backends.serial import SerialBackend
from smabundle.rt.clock import MonotonicClock
from smabundle.rt.log import TickLog, read_log
from smabundle.rt.loop import run_loop
from smabundle.rt.safety import SafetyLimits
from smabundle.sim.filters import ButterworthFilter

from .fakes import PController

pytestmark = pytest.mark.realtime


def wait_for(pred, timeout_s, what):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture
def rig_sim(tmp_path):
    port_file = tmp_path / "port"
    proc = subprocess.Popen(
        [sys.executable, "-m", "smabundle", "rig-sim", "--port-file", str(port_file), "--rt-priority", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        port = wait_for(lambda: port_file.exists() and port_file.read_text().strip(), 30, "rig-sim to start")
        yield port
    finally:
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        assert "output at 0 V" in err


def test_real_time_run_over_a_pty(tmp_path, rig_sim):
    """3 s at 200 Hz against the wall clock, the firmware in its own process."""
    rate = 200.0
    log = TickLog(tmp_path / "rt.log")
    res = run_loop(
        # a generous stale allowance (200 ms): this checks the path, the timing is benchmarked
        SerialBackend(rig_sim, timeout_s=0.6 / rate, max_missed=40), PController(2e5), 0.001, clock=MonotonicClock(),
        rate_hz=rate, duration_s=3.0, log=log, limits=SafetyLimits.from_config(PAPER, rate),
        filters=[ButterworthFilter.from_config(PAPER) for _ in range(3)], handle_signals=False,
    )
    log.close()
    assert res.fault is None, res.fault
    run = read_log(tmp_path / "rt.log")
    assert res.ticks + res.timing.overruns == 600
    assert res.timing.period_error_p50_s < 1e-3  # sanity only; the targets are in benchmarks/
    # a late reply (a loaded 2-core machine) is a stale tick, handled; not many of them
    assert run["stale"].sum() <= 60
    # the load rose toward the 1 mm reference under the P controller
    assert run["position_raw_m"][-50:].mean() > 0.3e-3


def _run_cli(tmp_path, *extra):
    log = tmp_path / "cli.log"
    proc = subprocess.Popen(
        [sys.executable, "-m", "smabundle", "run", "--backend", "sim", "--controller", "pid", "--duration", "60",
         "--log", str(log), "--rt-priority", "0", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    return proc, log


def _rows(log):
    try:
        return max(0, log.read_text().count("\n") - 3)
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("sig, code, kind", [(signal.SIGINT, 130, "interrupt"), (signal.SIGTERM, 143, "terminate")])
def test_cli_signal_exit_codes(tmp_path, sig, code, kind):
    # overruns only skip here (a loaded CI machine must not turn this into an overrun fault):
    # the test is about the signals; the overrun policy has its own tests on the fake clock
    proc, log = _run_cli(tmp_path, "--max-overruns", "0")
    try:
        wait_for(lambda: _rows(log) > 40, 60, "the run to start")
        sent = time.time()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    run = read_log(log)
    assert run.fault["kind"] == kind and run.end is not None
    # every tick run is in the log, in order (an overrun skips a deadline: a gap in the numbers)
    assert run["tick"][0] == 0 and np.all(np.diff(run["tick"]) >= 1)
    assert run["command_V"][-1] == 0.0
    # the fault tick came promptly after the signal (the exact "next tick" is checked on the fake
    # clock in test_faults.py; here, normal scheduling on a shared machine gets generous slack)
    fault_wall = datetime.fromisoformat(run.fault["wall_time_utc"]).timestamp()
    assert fault_wall - sent < 0.5
    if sig == signal.SIGINT:
        assert "interrupted" in err
    else:
        assert "fault: terminate" in err


def test_cli_refuses_more_than_1_kHz(tmp_path):
    r = subprocess.run([sys.executable, "-m", "smabundle", "run", "--backend", "sim", "--rate-hz", "1500",
                        "--log", str(tmp_path / "x.log")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].endswith("exceeds the real-time loop's maximum of 1000 Hz")
