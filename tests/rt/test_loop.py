"""The fixed-rate loop on the fake clock: deadlines, period error, overruns, clamp, timing report."""


import numpy as np
import pytest

from smabundle.errors import ConfigError
from smabundle.rt.clock import FakeClock
from smabundle.rt.log import TickLog, read_log
from smabundle.rt.loop import TimingReport, check_rate, run_loop

from .fakes import FakeRig, PController, ScriptedController


def test_deadlines_do_not_drift_and_period_error_is_recorded(tmp_path):
    late = {}

    def jitter(deadline):  # wake 30 us late on every 3rd tick, 0.3 ms late on tick 40
        k = len(late)
        late[k] = 3e-5 if k % 3 == 0 else 0.0
        if k == 40:
            late[k] = 3e-4
        return late[k]

    clock = FakeClock(100.0, on_wait=jitter)
    rig = FakeRig(clock)
    log = TickLog(tmp_path / "run.log")
    res = run_loop(rig, PController(2e5), 0.001, clock=clock, rate_hz=200, duration_s=1.0, log=log)
    log.close()
    assert res.fault is None and res.ticks == 200 and res.exit_code == 0
    run = read_log(tmp_path / "run.log")
    np.testing.assert_array_equal(run["tick"], np.arange(200))
    # period error = injected lateness, exactly: deadlines are t0 + k T, independent of lateness
    np.testing.assert_allclose(run["period_error_s"], [late[k] for k in range(200)], atol=1e-9)
    np.testing.assert_allclose(run["t_s"], np.arange(200) / 200)
    assert res.timing.period_error_max_s == pytest.approx(3e-4)
    assert res.timing.overruns == 0
    # one write of 0 V at open, one per tick, one 0 V at close
    assert len(rig.writes) == 202 and rig.writes[0][1] == 0.0 and rig.writes[-1][1] == 0.0
    assert rig.opened == rig.closed == 1
    # the controller closes the loop: position approaches the reference
    assert abs(run["position_raw_m"][-1] - 0.001) < 1e-4


def test_overrun_is_skipped_counted_and_logged(tmp_path):
    clock = FakeClock()
    # read 10 (tick 10) takes 1.5 periods, read 20 (tick 21, as 11 is skipped) 2.2 periods
    rig = FakeRig(clock, latency={10: 1.5 / 200, 20: 2.2 / 200})
    log = TickLog(tmp_path / "run.log")
    res = run_loop(rig, PController(), 0.001, clock=clock, rate_hz=200, duration_s=0.5, log=log)
    log.close()
    run = read_log(tmp_path / "run.log")
    ticks = run["tick"].astype(int)
    assert 11 not in ticks and 12 in ticks  # tick 10 ran into tick 11's slot: 11 skipped
    assert 22 not in ticks and 23 not in ticks and 24 in ticks
    assert res.timing.overruns == 3 and res.timing.max_consecutive_overruns == 1
    assert res.fault is None and res.ticks == 100 - 3
    assert run["overrun"][ticks == 10] == 1 and run["overrun"][ticks == 21] == 2
    assert run.end["timing"]["overruns"] == 3
    # after skipping, the next tick is on its original grid: no drift
    assert run["period_error_s"][ticks == 12][0] == pytest.approx(0.0, abs=1e-12)


def test_overruns_in_a_row_fault(tmp_path):
    clock = FakeClock()
    rig = FakeRig(clock, latency={k: 1.2 / 200 for k in range(30, 100)})
    log = TickLog(tmp_path / "run.log")
    res = run_loop(rig, PController(), 0.001, clock=clock, rate_hz=200, duration_s=1.0, log=log,
                   max_consecutive_overruns=4)
    log.close()
    assert res.fault.kind == "overrun" and res.exit_code == 3
    assert rig.writes[-1][1] == 0.0
    run = read_log(tmp_path / "run.log")
    assert run.fault["kind"] == "overrun" and run.fault["values"]["consecutive"] == 4
    # ticks 0..30 then every other deadline: 32, 34, (36 faults)
    assert list(run["tick"][-4:].astype(int)) == [30, 32, 34, 36]


def test_command_is_clamped_to_0_30_V():
    clock = FakeClock()
    rig = FakeRig(clock)
    ctrl = ScriptedController([100.0, -5.0, 12.0, 30.0, 31.0])
    res = run_loop(rig, ctrl, 0.0, clock=clock, rate_hz=100, duration_s=0.05)
    assert [v for _, v in rig.writes[1:-1]] == [30.0, 0.0, 12.0, 30.0, 30.0]
    assert res.clamped == 3 and res.fault is None


def test_rate_limits():
    assert check_rate(1000) == 1000.0
    with pytest.raises(ConfigError, match="1000 Hz"):
        check_rate(1001)
    with pytest.raises(ConfigError, match="positive"):
        check_rate(0)
    with pytest.raises(ConfigError, match="shorter than one period"):
        run_loop(FakeRig(FakeClock()), PController(), 0.0, clock=FakeClock(), rate_hz=10, duration_s=0.01)


def test_reference_function_and_array():
    clock = FakeClock()
    seen = []

    class Spy(PController):
        def reset(self):  # the loop warms the controller up with one step, then resets it
            seen.clear()

        def step(self, position_m, reference_m):
            seen.append(reference_m)
            return 0.0

    run_loop(FakeRig(clock), Spy(), lambda t: 1e-3 * (t >= 0.02), clock=clock, rate_hz=100, duration_s=0.05)
    assert seen == [0.0, 0.0, 1e-3, 1e-3, 1e-3]
    run_loop(FakeRig(clock), Spy(), [1e-3, 2e-3], clock=clock, rate_hz=100, duration_s=0.04)
    assert seen == [1e-3, 2e-3, 2e-3, 2e-3]


def test_timing_report_percentiles_match_numpy():
    rng = np.random.default_rng(1)
    pe = rng.exponential(2e-5, 5000)
    rep = TimingReport.from_arrays(pe, pe / 2, pe, overruns=5, max_consecutive=2, rate_hz=200)
    assert rep.period_error_p99_s == np.percentile(pe, 99)
    assert rep.period_error_p999_s == np.percentile(pe, 99.9)
    assert rep.period_error_max_s == pe.max()
    assert rep.overrun_fraction == 5 / 5005
    assert "p99.9" in rep.format()


def test_estimate_is_logged(tmp_path):
    class WithEstimate(PController):
        estimate_m = 0.0

        def step(self, position_m, reference_m):
            self.estimate_m = position_m * 2
            return 1.0

    clock = FakeClock()
    log = TickLog(tmp_path / "r.log")
    run_loop(FakeRig(clock), WithEstimate(), 0.0, clock=clock, rate_hz=100, duration_s=0.1, log=log)
    log.close()
    run = read_log(tmp_path / "r.log")
    np.testing.assert_allclose(run["estimate_m"], 2 * run["position_filt_m"], rtol=1e-8)
    assert not np.isnan(run["estimate_m"]).any()


def test_an_overrun_at_the_end_counts_only_deadlines_of_the_run():
    clock = FakeClock()
    rig = FakeRig(clock, latency={97: 5.5 / 200})  # tick 97 runs 5.5 periods: 98 and 99 are missed
    res = run_loop(rig, PController(), 0.001, clock=clock, rate_hz=200, duration_s=0.5)
    assert res.ticks == 98 and res.timing.overruns == 2
    assert res.ticks + res.timing.overruns == 100
