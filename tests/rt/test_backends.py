"""Backends: the registry and its lazy driver imports; the in-process simulated rig against
the compiled closed loop of `smabundle simulate` (same plant, sensors, filters, controller)."""

import subprocess
import sys

import numpy as np
import pytest

from smabundle.errors import ConfigError
from smabundle.params import PAPER
from smabundle.rt.backends import BackendContext, BackendSpec, BACKENDS, make_backend, parse_backend, register_backend
from smabundle.rt.backends.sim import SimBackend, SimRig
from smabundle.rt.clock import FakeClock
from smabundle.rt.log import TickLog, read_log
from smabundle.rt.loop import config_at_rate, run_loop
from smabundle.rt.safety import SafetyLimits


def ctx():
    return BackendContext(PAPER, FakeClock(), 200.0, {})


def test_parse_and_errors():
    assert parse_backend("serial:/dev/pts/3") == ("serial", "/dev/pts/3")
    assert parse_backend("sim") == ("sim", None)
    with pytest.raises(ConfigError, match="unknown backend 'labjack'.*sim, serial:PORT"):
        make_backend("labjack", ctx())
    with pytest.raises(ConfigError, match="needs an argument"):
        make_backend("serial", ctx())
    assert isinstance(make_backend("sim", ctx()), SimBackend)


def test_missing_driver_gives_install_hint():
    register_backend(BackendSpec("fakedaq", "smabundle_no_such_module", "create",
                                 requires=("smabundle_no_such_driver",), install_hint="python -m pip install fakedaq"))
    try:
        with pytest.raises(ConfigError, match="needs the Python package providing 'smabundle_no_such_driver': "
                                              "python -m pip install fakedaq"):
            make_backend("fakedaq", ctx())
    finally:
        del BACKENDS["fakedaq"]


def test_drivers_are_imported_only_when_chosen():
    code = ("import sys, smabundle.rt.backends, smabundle.rt.loop, smabundle.commands.run; "
            "print('serial' in sys.modules, 'smabundle.rt.backends.serial' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_sim_rig_keeps_real_time_with_uneven_samples():
    rig = SimRig(PAPER, noise=False)
    rig.reset(10.0)
    t = 10.0
    rng = np.random.default_rng(0)
    for _ in range(200):
        t += rng.uniform(0.0041, 0.0062)  # jittery sample times
        rig.sample(t)
        # the plant is never ahead of the clock, and at most one physics substep behind
        assert 0.0 <= (t - 10.0) - rig.time_s < rig.dt_s + 1e-12


def test_config_at_rate_keeps_the_physics_step():
    c = config_at_rate(PAPER, 1000.0)
    assert c.sim.control_rate_Hz == 1000.0 and c.sim.substeps == 10
    assert c.sim.substep_s == pytest.approx(PAPER.sim.substep_s)


@pytest.mark.parametrize("controller", ["pid", "lqr"])
def test_sim_backend_reproduces_the_compiled_closed_loop(tmp_path, controller):
    """Noise-free: the real-time loop on the fake clock and `simulate` agree to the log's 9 digits."""
    from smabundle.control import make_controller
    from smabundle.sim.closed_loop import simulate
    from smabundle.sim.filters import ButterworthFilter
    from smabundle.sim.references import parse_reference

    duration = 4.0
    ref = parse_reference("step:1")
    sim = simulate(PAPER, controller, ref, duration, noise=False)
    clock = FakeClock()
    log = TickLog(tmp_path / "run.log")
    res = run_loop(SimBackend(PAPER, clock, noise=False), make_controller(controller, PAPER), ref.sample_m(duration, 0.005),
                   clock=clock, rate_hz=200, duration_s=duration, log=log,
                   limits=SafetyLimits.from_config(PAPER, 200, stuck_s=0),  # noise-free readings repeat
                   filters=[ButterworthFilter.from_config(PAPER) for _ in range(3)])
    log.close()
    assert res.fault is None
    run = read_log(tmp_path / "run.log")
    np.testing.assert_allclose(run["position_filt_m"], sim["position_measured_m"], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(run["command_V"], sim["voltage_V"], rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(run["force_filt_N"], sim["force_measured_N"], rtol=1e-8)
    np.testing.assert_allclose(run["current_filt_A"], sim["current_measured_A"], rtol=1e-8, atol=1e-12)
    assert run["command_V"].max() > 25.0  # the step drove the bundle hard (a real comparison)


def test_report_of_a_run_log_gives_the_simulation_metrics(tmp_path):
    """`smabundle report` on a (noise-free, fake-clock) rig log = the metrics of `simulate`."""
    from smabundle.cli import main
    from smabundle.control import make_controller
    from smabundle.experiments.paper import result_metrics
    from smabundle.rt.log import to_result
    from smabundle.sim.closed_loop import simulate
    from smabundle.sim.filters import ButterworthFilter
    from smabundle.sim.references import parse_reference

    ref = parse_reference("staircase:2")
    duration = 10.0
    clock = FakeClock()
    meta = {"controller": "pid", "reference": ref.spec, "reference_kind": ref.kind, "period_s": 0.005,
            "plateaus": [list(p) for p in ref.plateaus(duration)], "feedback": "filtered"}
    log = TickLog(tmp_path / "run.log", meta)
    run_loop(SimBackend(PAPER, clock, noise=False), make_controller("pid", PAPER), ref.sample_m(duration, 0.005),
             clock=clock, rate_hz=200, duration_s=duration, log=log,
             limits=SafetyLimits.from_config(PAPER, 200, stuck_s=0),
             filters=[ButterworthFilter.from_config(PAPER) for _ in range(3)])
    log.close()
    ours = result_metrics(to_result(read_log(tmp_path / "run.log")))
    sim = result_metrics(simulate(PAPER, "pid", ref, duration, noise=False))
    for key in ("rms_error_mm", "peak_voltage_V", "force_min_kg", "force_max_kg", "descent_voltage_min_V"):
        assert ours[key] == pytest.approx(sim[key], rel=1e-6, abs=1e-9), key
    assert ours["energy_J"] == pytest.approx(sim["energy_J"], rel=1e-3)  # V x filtered current vs model power
    for a, b in zip(ours["plateaus"], sim["plateaus"]):
        assert a["error_mm"] == pytest.approx(b["error_mm"], abs=1e-9)
    assert main(["report", str(tmp_path / "run.log"), "--out", str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "staircase.png").stat().st_size > 10_000
    assert (tmp_path / "rep" / "metrics.json").exists()


def test_serial_factory_scales_the_stale_allowance_with_the_rate():
    from smabundle.rt.backends import _create_serial

    def make(rate, **opts):
        return _create_serial("/dev/null", BackendContext(PAPER, FakeClock(), rate, opts))

    b = make(200.0)
    assert (b.max_missed, b.timeout_s) == (3, pytest.approx(0.003))  # 15 ms, 60 % of 5 ms
    assert make(1000.0).max_missed == 15
    assert make(200.0, max_stale_s=0.05, timeout_s=0.001).max_missed == 10
