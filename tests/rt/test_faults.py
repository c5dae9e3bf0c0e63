"""One test per fault: the command is 0 V within one tick, the fault record is in the log,
and every tick before the fault is in the log.

Sensor, controller and signal faults run on the fake clock against the in-process fake rig;
link faults run on the fake clock against the simulated firmware over a real pty (lock-step
plant, so nothing sleeps except real serial I/O).
"""

import math
import os
import signal

import numpy as np
import pytest

from smabundle.params import PAPER
from smabundle.rt.backends.serial import SerialBackend
from smabundle.rt.clock import FakeClock
from smabundle.rt.firmware import FaultSpec, start_firmware_thread
from smabundle.rt.log import TickLog, read_log
from smabundle.rt.loop import run_loop
from smabundle.rt.safety import EXIT_FAULT, EXIT_INTERRUPT, EXIT_TERMINATE, SafetyLimits

from .fakes import FakeRig, PController, ScriptedController

LIMITS = SafetyLimits.from_config(PAPER, 200)  # the paper's rig: 30 V, 3.2 A, 0-38.1 mm


def assert_fault_run(path, kind, fault_tick):
    run = read_log(path)
    assert run.fault is not None and run.fault["kind"] == kind
    assert run.fault["tick"] == fault_tick
    assert run.fault["message"] and run.fault["wall_time_utc"]
    # every tick before the fault, then the fault tick itself (command 0 V)
    np.testing.assert_array_equal(run["tick"], np.arange(fault_tick + 1))
    assert run["command_V"][-1] == 0.0
    assert run.end is not None and run.end["fault"] == kind
    return run


def fake_run(tmp_path, faults=None, controller=None, raise_at=None, reference=0.001, **kw):
    clock = FakeClock()
    rig = FakeRig(clock, faults=faults, raise_at=raise_at)
    log = TickLog(tmp_path / "run.log")
    res = run_loop(rig, controller or PController(2e5), reference, clock=clock, rate_hz=200, duration_s=2.0,
                   log=log, limits=kw.pop("limits", LIMITS), **kw)
    log.close()
    return res, rig


def zero_in_fault_tick(rig, fault_tick):
    """The write made in the fault tick (after read number fault_tick + 1) is 0 V."""
    in_tick = [v for reads, v in rig.writes if reads == fault_tick + 1]
    assert in_tick and in_tick[0] == 0.0
    assert all(v == 0.0 for reads, v in rig.writes if reads > fault_tick)


def with_value(channel, value):
    def f(s):
        setattr(s, channel, value)
        return s

    return f


@pytest.mark.parametrize(
    "kind, channel, value",
    [
        ("overcurrent", "current_A", 3.3),  # above 8 x 400 mA
        ("position_range", "position_m", 0.0362),  # beyond the 38.1 mm transducer (rest at 2 mm)
        ("position_range", "position_m", -0.00195),  # pegged at the bottom of the transducer
        ("sensor_nan", "force_N", math.nan),
        ("sensor_nan", "position_m", math.inf),
        ("sensor_range", "force_N", 446.0),  # beyond the 445 N load cell
        ("sensor_range", "current_A", -0.5),  # broken shunt channel
    ],
)
def test_sensor_faults(tmp_path, kind, channel, value):
    res, rig = fake_run(tmp_path, faults={57: with_value(channel, value)})
    assert res.fault.kind == kind and res.exit_code == EXIT_FAULT
    assert_fault_run(tmp_path / "run.log", kind, 57)
    zero_in_fault_tick(rig, 57)
    assert channel in res.fault.values


def test_stuck_sensor(tmp_path):
    held = {}

    def stuck(s):
        s.position_m = held.setdefault("p", s.position_m)
        return s

    # from read 30 on the position repeats bit for bit; 100 identical ticks (0.5 s) = stuck
    res, rig = fake_run(tmp_path, faults={k: stuck for k in range(30, 400)})
    assert res.fault.kind == "sensor_stuck"
    assert_fault_run(tmp_path / "run.log", "sensor_stuck", 30 + LIMITS.stuck_ticks - 1)
    zero_in_fault_tick(rig, 129)


def test_controller_nan_and_exception(tmp_path):
    res, rig = fake_run(tmp_path, controller=ScriptedController([5.0] * 20 + [math.nan]))
    assert res.fault.kind == "controller"
    assert_fault_run(tmp_path / "run.log", "controller", 20)
    zero_in_fault_tick(rig, 20)
    res, rig = fake_run(tmp_path, controller=ScriptedController([5.0] * 9 + [ZeroDivisionError("boom")]))
    assert res.fault.kind == "controller" and "ZeroDivisionError" in res.fault.message
    assert_fault_run(tmp_path / "run.log", "controller", 9)


@pytest.mark.parametrize("sig, kind, code", [(signal.SIGTERM, "terminate", EXIT_TERMINATE),
                                             (signal.SIGINT, "interrupt", EXIT_INTERRUPT)])
def test_signal_sets_zero_volts_next_tick(tmp_path, sig, kind, code):
    def send(s):
        os.kill(os.getpid(), sig)  # arrives during tick 40
        return s

    old = signal.getsignal(sig)
    res, rig = fake_run(tmp_path, faults={40: send})
    assert signal.getsignal(sig) is old  # handlers restored
    assert res.fault.kind == kind and res.exit_code == code
    assert_fault_run(tmp_path / "run.log", kind, 41)  # the very next tick
    # tick 41 does not read the rig: it writes 0 V right away (then close writes 0 V again)
    assert rig.reads == 41
    after = [v for reads, v in rig.writes if reads == 41]
    assert len(after) == 3 and after[0] > 0 and after[1:] == [0.0, 0.0]
    assert rig.closed == 1


# ------------------------------------------------------------------ link faults over a pty


@pytest.fixture
def firmware():
    started = []

    def start(*faults, **kw):
        fw, th, port = start_firmware_thread(PAPER, lockstep_s=0.005, faults=[FaultSpec.parse(f) for f in faults],
                                             **kw)
        started.append((fw, th))
        return fw, port

    yield start
    for fw, th in started:
        fw.stop()
        th.join(2)


def serial_run(tmp_path, port, duration_s=1.0, **kw):
    clock = FakeClock()
    backend = SerialBackend(port, timeout_s=0.02, **kw)
    log = TickLog(tmp_path / "run.log")
    res = run_loop(backend, PController(2e5), 0.001, clock=clock, rate_hz=200, duration_s=duration_s, log=log,
                   limits=LIMITS)
    log.close()
    return res, backend


def fw_zero_at(fw, fault_tick):
    """The rig received 0 V with the fault tick's sequence number (tick k uses seq k + 2)."""
    cmds = dict(fw.command_log)
    assert cmds[fault_tick + 2] == 0.0
    assert fw.command_log[-1][1] == 0.0


@pytest.mark.parametrize("poll", [False, True])
def test_clean_serial_run_and_single_losses(tmp_path, firmware, poll):
    # one dropped reply and one corrupted reply: stale samples, no fault
    fw, port = firmware("drop@50:1", "corrupt@80:1")
    res, backend = serial_run(tmp_path, port, duration_s=3.0, poll=poll)
    assert res.fault is None and res.ticks == 600
    run = read_log(tmp_path / "run.log")
    assert list(np.flatnonzero(run["stale"])) == [49, 79]  # request 0 is open()'s warm-up sample
    assert run.end["link"]["crc_errors"] == 1 and run.end["link"]["stale_ticks"] == 2
    assert fw.command_log[-1][1] == 0.0  # close() leaves the rig at 0 V
    assert run["command_V"].max() == 30.0  # it was driving the bundle (clamped at 30 V) ...
    assert run["position_raw_m"][-40:].mean() > 0.3e-3  # ... and the load rose toward 1 mm


def test_serial_timeout(tmp_path, firmware):
    fw, port = firmware("drop@41:5")  # replies to ticks 40.. are lost
    res, backend = serial_run(tmp_path, port)
    assert res.fault.kind == "timeout"
    assert_fault_run(tmp_path / "run.log", "timeout", 42)  # third miss in a row
    fw_zero_at(fw, 42)


def test_checksum_burst(tmp_path, firmware):
    fw, port = firmware("corrupt@61:10")
    res, backend = serial_run(tmp_path, port)
    assert res.fault.kind == "checksum"
    assert_fault_run(tmp_path / "run.log", "checksum", 62)  # the third bad CRC within 50 ticks
    fw_zero_at(fw, 62)


def test_disconnect(tmp_path, firmware):
    fw, port = firmware("disconnect@31")
    res, backend = serial_run(tmp_path, port)
    assert res.fault.kind == "disconnect"
    run = assert_fault_run(tmp_path / "run.log", "disconnect", 30)
    assert "port" in run.fault["values"]
    assert fw.closed and fw.rig.voltage_V == 0.0  # the rig side dropped to 0 V when it went away


def test_stall_is_a_timeout(tmp_path, firmware):
    fw, port = firmware("stall@21:0.3")
    res, backend = serial_run(tmp_path, port)
    assert res.fault.kind == "timeout"
    assert_fault_run(tmp_path / "run.log", "timeout", 22)


@pytest.mark.parametrize("spec, kind, tick", [("nan@26:position", "sensor_nan", 25),
                                              ("stuck@11:current", "sensor_stuck", 10 + 99),
                                              ("overcurrent@16", "overcurrent", 15)])
def test_firmware_sensor_faults(tmp_path, firmware, spec, kind, tick):
    fw, port = firmware(spec)
    res, backend = serial_run(tmp_path, port)
    assert res.fault.kind == kind
    assert_fault_run(tmp_path / "run.log", kind, tick)
    fw_zero_at(fw, tick)


def test_no_rig_on_the_port(tmp_path):
    # a pty nobody serves: the ping gets no answer; the run records a timeout and never drives
    from smabundle.rt.firmware import open_pty

    master, slave, path = open_pty()
    try:
        clock = FakeClock()
        log = TickLog(tmp_path / "run.log")
        res = run_loop(SerialBackend(path, connect_timeout_s=0.2), PController(), 0.001, clock=clock, rate_hz=200,
                       duration_s=1.0, log=log)
        log.close()
    finally:
        os.close(master)
        os.close(slave)
    assert res.fault.kind == "timeout" and res.ticks == 0
    assert read_log(tmp_path / "run.log").fault["kind"] == "timeout"


def test_firmware_watchdog_zeroes_output():
    import time

    from smabundle.rt import protocol as pr
    import serial

    fw, th, port = start_firmware_thread(PAPER, watchdog_s=0.03)
    try:
        ser = serial.Serial(port, timeout=0.5)
        ser.write(pr.encode_command(1, 20.0))
        deadline = time.monotonic() + 1.0
        while fw.rig.voltage_V != 20.0 and time.monotonic() < deadline:
            time.sleep(0.002)
        assert fw.rig.voltage_V == 20.0
        while fw.rig.voltage_V != 0.0 and time.monotonic() < deadline:
            time.sleep(0.002)  # the host went silent
        assert fw.rig.voltage_V == 0.0 and fw.watchdog_trips == 1
        ser.write(pr.encode_sample(2))
        d = pr.FrameDecoder()
        frames = []
        while not frames and time.monotonic() < deadline:
            frames = d.feed(ser.read(ser.in_waiting or 1))
        m = pr.decode_measurement(frames[0])
        assert m.status & pr.Status.WATCHDOG and m.applied_V == 0.0 and m.last_command_seq == 1
        ser.close()
    finally:
        fw.stop()
        th.join(2)


def test_unexpected_exception_in_a_backend_is_an_internal_fault(tmp_path):
    res, rig = fake_run(tmp_path, raise_at={12: KeyError("bug")})
    assert res.fault.kind == "internal" and "KeyError" in res.fault.message
    run = assert_fault_run(tmp_path / "run.log", "internal", 12)
    assert "Traceback" in run.fault["values"]["traceback"]
    zero_in_fault_tick(rig, 12)  # the read of tick 12 raised: the 0 V write follows it


def test_late_tick_waits_less(firmware):
    """A tick that began late waits that much less for its reply (down to 20 % of the timeout)."""
    import time

    fw, port = firmware("drop@1:2")
    b = SerialBackend(port, timeout_s=0.05)
    b.open()
    try:
        b.tick_started(0.03)
        t = time.perf_counter()
        assert b.read().stale
        assert 0.015 <= time.perf_counter() - t < 0.03  # 50 ms - 30 ms late = 20 ms
        b.tick_started(0.2)
        t = time.perf_counter()
        assert b.read().stale
        assert 0.009 <= time.perf_counter() - t < 0.025  # floor: 20 % of 50 ms
    finally:
        b.close()
