"""The tick log: format round trip, a truncated last line, and the crash bound under kill -9."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from smabundle.errors import ConfigError
from smabundle.rt.log import COLUMNS, TickLog, read_log
from smabundle.rt.safety import Fault

CHILD = textwrap.dedent(
    """
    import sys
    from smabundle.rt.log import TickLog
    log = TickLog(sys.argv[1], {"child": True}, flush_every=int(sys.argv[2]))
    k = 0
    while True:  # until killed
        log.append((k, k * 0.005) + (1e-3,) * 13 + (0, 0))
        sys.stdout.write(f"{k}\\n")  # the tick was handed to the log
        sys.stdout.flush()
        k += 1
    """
)


def test_roundtrip_and_records(tmp_path):
    p = tmp_path / "a.log"
    with TickLog(p, {"rate_hz": 200.0, "x": float("nan")}) as log:
        for k in range(5):
            log.append((k, k / 200, 1e-3, 2e-3, 48.9, 1.5, 2e-3, 48.9, 1.5, float("nan"), 35.0, 30.0, 1e-6, 5e-6, 9e-5, 0, 0))
        log.fault(Fault.make("timeout", "no reply", 4, 0.02, missed=3))
        log.end({"ticks": 5})
    run = read_log(p)
    assert run.meta["rate_hz"] == 200.0 and np.isnan(run.meta["x"])
    assert run.ticks == 5 and list(run.data) == list(COLUMNS)
    assert run["command_V"][0] == 30.0 and np.isnan(run["estimate_m"][0])
    assert run.fault["kind"] == "timeout" and run.fault["values"] == {"missed": 3}
    assert run.end == {"ticks": 5} and not run.truncated


def test_truncated_last_line_is_dropped(tmp_path):
    p = tmp_path / "b.log"
    with TickLog(p) as log:
        for k in range(3):
            log.append((k,) + (0.0,) * 14 + (0, 0))
    with open(p, "a") as fh:
        fh.write("3,0.015,0.00")  # a crash mid-row
    run = read_log(p)
    assert run.ticks == 3 and run.truncated


def test_not_a_log(tmp_path):
    p = tmp_path / "c.log"
    p.write_text("hello\n")
    with pytest.raises(ConfigError, match="not a smabundle run log"):
        read_log(p)


@pytest.mark.parametrize("flush_every", [1, 8])
def test_kill_minus_9_loses_at_most_flush_every_minus_1_ticks(tmp_path, flush_every):
    path = tmp_path / "crash.log"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path), str(flush_every)],
                             stdout=subprocess.PIPE, text=True)
    try:
        last = -1
        for line in child.stdout:
            last = int(line)
            if last >= 3000 + flush_every // 2:
                break
        child.kill()  # SIGKILL: no atexit, no buffer flush
        child.wait(5)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(5)
        child.stdout.close()
    run = read_log(path)
    # every tick reported as appended is in the file, less at most flush_every - 1 buffered ones
    assert run.ticks >= last + 1 - (flush_every - 1)
    np.testing.assert_array_equal(run["tick"], np.arange(run.ticks))  # contiguous, none garbled
    assert run.meta == {"child": True}
