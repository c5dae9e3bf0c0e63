"""Real-time benchmarks of the runner (run on demand, not part of the test suite).

    python benchmarks/bench_rt.py            # the targets of issue 6 (about 15 minutes)
    python benchmarks/bench_rt.py --quick    # the same measurements, shortened (about 2 minutes)

What it measures, each through the command line a lab would use (``smabundle rig-sim`` on a
pseudo-terminal in one process, ``smabundle run --backend serial:PTY`` in another):

1. 200 Hz for 10 minutes (quick: 30 s), LQR on the square wave: overruns, period error
   p50 / p99 / p99.9 / max. Targets: 0 overruns, p99 <= 200 us, p99.9 <= 1 ms.
2. 1 kHz for 1 minute (quick: 10 s): overruns. Target: at most 0.1 %.
3. The step, staircase and square-wave experiments (quick: shortened) through rig-sim,
   their metrics next to ``smabundle simulate``'s over five noise seeds (mean, spread):
   "match within the noise" means within the seed-to-seed spread (|z| <= 3), or 2 % of the
   value, or 0.01 mm for a position metric (rig-sim carries one seed's linearity error).
4. Controller plus estimator compute per tick (in process, ``perf_counter_ns`` around
   ``controller.step`` and the three filter updates), LQR / H2 / PID, with the cost of an
   empty Python call measured in the same run as the baseline. Target: <= 50 us.

Both processes ask for SCHED_FIFO (``--rt-priority``, the default of both commands); the
report says whether the OS granted it. Results are printed, and written as JSON with
``--json FILE``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SMABUNDLE = [sys.executable, "-m", "smabundle"]


def start_rig_sim(workdir: Path, priority: int) -> tuple[subprocess.Popen, str]:
    port_file = workdir / "port"
    proc = subprocess.Popen(
        SMABUNDLE + ["rig-sim", "--port-file", str(port_file), "--rt-priority", str(priority)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    end = time.monotonic() + 60
    while time.monotonic() < end:
        if port_file.exists():
            return proc, port_file.read_text().strip()
        if proc.poll() is not None:
            raise SystemExit(f"rig-sim exited: {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    raise SystemExit("rig-sim did not start within 60 s")


def stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return err.strip()


def run_cli(port: str, log: Path, *, controller="lqr", reference="square", duration=600.0, rate=200.0,
            priority=20) -> dict:
    from smabundle.rt.log import read_log

    cmd = SMABUNDLE + ["run", "--backend", f"serial:{port}", "--controller", controller, "--reference", reference,
                       "--duration", f"{duration:g}", "--rate-hz", f"{rate:g}", "--log", str(log),
                       "--rt-priority", str(priority), "--quiet"]
    t = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t
    run = read_log(log)
    return {"command": " ".join(cmd[2:]), "exit": r.returncode, "stderr": r.stderr.strip(), "wall_s": wall,
            "ticks": run.ticks, "end": run.end, "fault": run.fault, "scheduling": run.meta.get("scheduling"),
            "run": run}


def timing_line(name: str, res: dict) -> str:
    t = res["end"]["timing"] if res["end"] else None
    if t is None:
        return f"{name}: no timing (exit {res['exit']}: {res['stderr']})"
    us = 1e6
    return (f"{name}: {t['ticks']} ticks, {t['overruns']} overruns ({100 * t['overrun_fraction']:.3f} %), "
            f"period error p50 {t['period_error_p50_s'] * us:.1f} us, p99 {t['period_error_p99_s'] * us:.1f} us, "
            f"p99.9 {t['period_error_p999_s'] * us:.1f} us, max {t['period_error_max_s'] * us:.1f} us; "
            f"compute p99 {t['compute_p99_s'] * us:.1f} us; tick busy p99 {t['busy_p99_s'] * us:.1f} us; "
            f"stale {res['end'].get('link', {}).get('stale_ticks')}; exit {res['exit']}")


METRIC_KEYS = ("rise_time_s", "steady_state_error_pct", "hold_voltage_V", "rms_error_mm", "peak_voltage_V",
               "force_min_kg", "force_max_kg", "energy_J")


def compare_metrics(run, reference: str, duration: float, controller: str, seeds=range(5)) -> list[dict]:
    from smabundle.experiments.paper import result_metrics
    from smabundle.params import PAPER
    from smabundle.rt.log import to_result
    from smabundle.sim.closed_loop import simulate

    ours = result_metrics(to_result(run))
    sims = [result_metrics(simulate(PAPER, controller, reference, duration, seed=s)) for s in seeds]
    rows = []
    for key in METRIC_KEYS + ("plateau_errors_mm",):
        if key == "plateau_errors_mm":
            a = [p.get("error_mm") for p in ours["plateaus"]]
            b = [[p.get("error_mm") for p in m["plateaus"]] for m in sims]
            for i, val in enumerate(a):
                col = [row[i] for row in b if i < len(row) and row[i] is not None]
                if val is not None and col:
                    rows.append(_row(f"plateau {i} ({ours['plateaus'][i].get('level_mm')} mm) error_mm", val, col))
            continue
        if ours.get(key) is None:
            continue
        rows.append(_row(key, ours[key], [m[key] for m in sims if m.get(key) is not None]))
    return rows


def _row(name, val, col):
    col = np.asarray(col, dtype=float)
    mean, sd = float(col.mean()), float(col.std(ddof=1)) if col.size > 1 else 0.0
    z = (val - mean) / sd if sd > 0 else (0.0 if val == mean else math.inf)
    # within the seed-to-seed spread, or 2 % of the value, or (for mm metrics) 0.01 mm, well
    # below the transducer's +-0.14 mm linearity (rig-sim runs one seed's linearity error)
    floor = 0.01 if name.endswith("_mm") else 1e-3
    ok = abs(z) <= 3 or abs(val - mean) <= 0.02 * max(abs(mean), 1e-9) or abs(val - mean) <= floor
    return {"metric": name, "rig": float(val), "sim_mean": mean, "sim_sd": sd, "z": z, "within_noise": bool(ok)}


def compute_per_tick(n: int = 20000) -> dict:
    from smabundle.control import make_controller
    from smabundle.params import PAPER
    from smabundle.sim.filters import ButterworthFilter

    def empty(a, b):
        return 0.0

    out = {}
    ns = time.perf_counter_ns
    samples = np.empty(n)
    for i in range(n):
        if i % 500 == 0:
            time.sleep(0.002)
        t = ns()
        empty(1e-3, 1e-3)
        samples[i] = ns() - t
    out["empty_python_call"] = _stats(samples)
    for name in ("lqr", "h2", "pid"):
        ctrl = make_controller(name, PAPER)
        filters = [ButterworthFilter.from_config(PAPER) for _ in range(3)]
        ctrl.reset()
        rng = np.random.default_rng(0)
        ys = 1e-3 + 1e-5 * rng.standard_normal(n)
        for f in filters:
            f.reset(0.0)
        step = ctrl.step
        fp, ff, fc = filters
        for i in range(n):
            if i % 500 == 0:
                time.sleep(0.002)  # like the loop, yield now and then (SCHED_FIFO throttles a 100 % spinner)
            t = ns()
            p = fp.step(ys[i])
            ff.step(48.9)
            fc.step(1.5)
            step(p, 1e-3)
            samples[i] = ns() - t
        out[name] = _stats(samples)
    return out


def _stats(samples_ns) -> dict:
    s = np.asarray(samples_ns) * 1e-3
    return {"p50_us": float(np.percentile(s, 50)), "p99_us": float(np.percentile(s, 99)),
            "p999_us": float(np.percentile(s, 99.9)), "max_us": float(s.max())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="shortened runs (about 2 minutes)")
    ap.add_argument("--priority", type=int, default=20, help="SCHED_FIFO priority for both processes (0: none)")
    ap.add_argument("--json", metavar="FILE", help="write the results here")
    ap.add_argument("--keep", metavar="DIR", help="keep the run logs in DIR")
    args = ap.parse_args(argv)
    q = args.quick
    workdir = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_rt_"))
    workdir.mkdir(parents=True, exist_ok=True)
    results: dict = {"quick": q, "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                                             "python": platform.python_version(), "load_before": os.getloadavg()}}
    print(f"bench_rt ({'quick' if q else 'full'}), logs in {workdir}; load average {os.getloadavg()}")

    # 4 first: in-process, no rig needed, under the same scheduling as `smabundle run`
    from smabundle.rt.clock import set_realtime_priority

    results["bench_scheduling"] = set_realtime_priority(args.priority)
    cpt = compute_per_tick(5000 if q else 50000)
    results["compute_per_tick"] = cpt
    print("controller + estimator + 3 filters per tick (in process):")
    for name, s in cpt.items():
        print(f"  {name:<18} p50 {s['p50_us']:6.2f} us  p99 {s['p99_us']:6.2f} us  p99.9 {s['p999_us']:6.2f} us  "
              f"max {s['max_us']:7.2f} us")

    proc, port = start_rig_sim(workdir, args.priority)
    try:
        print(f"rig-sim on {port}")
        d200 = 30.0 if q else 600.0
        r = run_cli(port, workdir / "t200.log", duration=d200, rate=200, priority=args.priority)
        print(timing_line(f"200 Hz x {d200:g} s (square, lqr)", r))
        results["rate_200"] = {k: v for k, v in r.items() if k != "run"}
        d1k = 10.0 if q else 60.0
        r = run_cli(port, workdir / "t1000.log", duration=d1k, rate=1000, priority=args.priority)
        print(timing_line(f"1 kHz x {d1k:g} s (square, lqr)", r))
        results["rate_1000"] = {k: v for k, v in r.items() if k != "run"}
        print(f"scheduling: {r['scheduling']}")

        experiments = [("step", "step:1", 10.0)]
        if q:
            experiments += [("staircase", "staircase:4", 20.0), ("square", "square:0.32", 20.0)]
        else:
            experiments += [("staircase", "staircase", 80.0), ("square", "square", 80.0)]
        results["experiments"] = {}
        for name, spec, duration in experiments:
            r = run_cli(port, workdir / f"{name}.log", reference=spec, duration=duration, priority=args.priority)
            rows = compare_metrics(r["run"], spec, duration, "lqr")
            results["experiments"][name] = {"command": r["command"], "exit": r["exit"], "rows": rows}
            ok = all(x["within_noise"] for x in rows)
            print(f"{name} ({spec}, {duration:g} s) through rig-sim vs simulate over 5 seeds: "
                  f"{'all within the noise' if ok else 'NOT all within the noise'}")
            for x in rows:
                print(f"  {x['metric']:<26} rig {x['rig']:10.5g}   sim {x['sim_mean']:10.5g} +- {x['sim_sd']:.3g}"
                      f"   z {x['z']:+6.2f}  {'ok' if x['within_noise'] else 'DIFF'}")
    finally:
        results["rig_sim"] = stop(proc)
    results["machine"]["load_after"] = os.getloadavg()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
