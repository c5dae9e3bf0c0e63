"""Benchmarks of the simulation engine against its peers, measured side by side in one process.

Cases (the 80 s square wave of Fig. 6 with the observer-based LQR, 4.99 kg, sensor noise on):

The plant is the paper's homogeneous bundle (:data:`BENCH` = ``params.HOMOGENEOUS``: one wire
group, linear branches), the plant of the issue's compiled-C limit; the calibrated default bundle
(``spread.groups`` groups, shaped branches) is timed too, for the single run.

(a) one run: ``simulate`` vs the same loop as plain Python (the kernels' ``.py_func``)
    vs the same loop as python-control blocks (``input_output_response``);
(b) 1000 parameter samples (h = 80-110 W/(m^2 K), R = 10-13 ohm, T_inf = 20-30 C,
    a Latin hypercube): the batch engine on every core vs numpy vectorized across the samples;
(c) the controller tick alone: ``ObserverServo.step`` from Python (what the real-time
    loop calls) and the compiled kernel inside a compiled loop.

The slow competitors run a shortened experiment (``--short-s``, the first seconds of the
same square wave) and are scaled linearly to 80 s: their cost per control tick is
constant (fixed steps, the same work each tick). Run ``python benchmarks/bench_engine.py``
or ``smabundle bench``; ``--json`` prints the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import baselines as bl  # noqa: E402

from smabundle.control import kernels as ck  # noqa: E402
from smabundle.control.factory import make_controller  # noqa: E402
from smabundle.params import HOMOGENEOUS, PAPER  # noqa: E402
from smabundle.sim import engine  # noqa: E402
from smabundle.sim import closed_loop as cl  # noqa: E402
from smabundle.sim.closed_loop import simulate  # noqa: E402
from smabundle.sweep.sampling import config_for, draw_samples, parse_vary  # noqa: E402

#: the issue's measured limits of a compiled C loop on this machine (single thread)
C_SINGLE_S = 0.010
C_BATCH1000_S = 1.8
DURATION_S = 80.0
VARY = ("h=80:110", "R=10:13", "ambient=20:30")
#: the benchmark plant: the paper's homogeneous bundle (Table 1 as printed: one wire group,
#: the linear branches of Eq. 4-5, h = 100, 25 C; ``params.HOMOGENEOUS``), the plant of the
#: issue's compiled-C limit; the calibrated default bundle (``PAPER``: ``spread.groups``
#: groups, shaped branches) costs about ``groups`` times more per substep
BENCH = HOMOGENEOUS


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


@numba.njit(cache=True)
def _tick_loop(kind, params, state, positions_m, reference_m):
    acc = 0.0
    for i in range(positions_m.shape[0]):
        acc += ck.controller_step(kind, params, state, positions_m[i], reference_m)
    return acc


def samples(n: int, seed: int = 0):
    varies = [parse_vary(v, BENCH) for v in VARY]
    return [config_for(BENCH, varies, row) for row in draw_samples(BENCH, varies, n, seed)]


def bench_single(repeat: int, short_s: float, with_control: bool) -> dict:
    ctrl = make_controller("lqr", BENCH)
    simulate(BENCH, ctrl, "square", DURATION_S)  # compile / load the cache
    ours = _best(lambda: simulate(BENCH, ctrl, "square", DURATION_S), repeat)
    args = bl.loop_args(BENCH, ctrl, "square", DURATION_S, None)
    kernel = _best(lambda: cl.run_closed_loop(*bl.loop_args(BENCH, ctrl, "square", DURATION_S, None)), repeat)
    plain_short = _best(lambda: bl.plain_python_run(bl.loop_args(BENCH, ctrl, "square", short_s, None)), 1)
    calibrated = make_controller("lqr", PAPER)
    groups_s = _best(lambda: simulate(PAPER, calibrated, "square", DURATION_S), max(1, repeat // 2))
    out = {"single_s": ours, "single_kernel_s": kernel, "plain_python_s": plain_short * DURATION_S / short_s,
           "plain_python_measured_s": plain_short, "short_s": short_s,
           "single_calibrated_s": groups_s, "calibrated_groups": PAPER.spread.groups}
    del args
    if with_control:
        pc_short = _best(lambda: bl.python_control_run(BENCH, ctrl, "square", short_s, None), 1)
        out["python_control_s"] = pc_short * DURATION_S / short_s
        out["python_control_measured_s"] = pc_short
    else:
        out["python_control_s"] = None
    return out


def bench_batch(n: int, repeat: int, short_s: float) -> dict:
    configs = samples(n)
    t0 = time.perf_counter()
    plan = engine.plan_batch(configs, "lqr", "square", DURATION_S)
    plan_s = time.perf_counter() - t0
    cols = ("position_m", "position_measured_m", "voltage_V", "temperature_C")
    engine.plan_batch(configs[:2], "lqr", "square", 0.1).run(columns=cols)  # compile / load the cache
    ours = _best(lambda: plan.run(columns=cols), repeat)
    short = engine.plan_batch(configs, "lqr", "square", short_s)
    np_short = _best(lambda: bl.numpy_batch_run(short), 1)
    return {"batch_samples": n, f"batch{n}_s": ours, "batch_plan_s": plan_s,
            "numpy_s": np_short * DURATION_S / short_s, "numpy_measured_s": np_short,
            "threads": numba.get_num_threads()}


def bench_tick(ticks: int = 20000) -> dict:
    ctrl = make_controller("lqr", BENCH)
    ctrl.reset()
    pos = 1e-3 * np.sin(np.arange(ticks) * 1e-3)
    ctrl.step(0.0, 1e-3)
    t0 = time.perf_counter()
    for p in pos:
        ctrl.step(float(p), 1e-3)
    py_us = (time.perf_counter() - t0) / ticks * 1e6
    state = np.zeros_like(ctrl.state)
    params = np.ascontiguousarray(ctrl.params)
    many = np.tile(pos, 50)
    _tick_loop(int(ctrl.kind), params, state, pos[:10], 1e-3)
    compiled = _best(lambda: _tick_loop(int(ctrl.kind), params, state, many, 1e-3), 3)
    return {"tick_us": py_us, "tick_compiled_ns": compiled / many.shape[0] * 1e9}


def run(quick: bool = False, with_control: bool = True, batch: int = 1000) -> dict:
    """All cases; a dict of figures (seconds unless the key says otherwise)."""
    if quick:  # a smoke run for the tests: tiny, not a measurement
        single = bench_single(1, 0.05, with_control)
        batch_fig = bench_batch(4, 1, 0.05)
        tick = bench_tick(2000)
    else:
        single = bench_single(5, 1.0, with_control)
        batch_fig = bench_batch(batch, 2, 0.25)
        tick = bench_tick()
    out = {**single, **batch_fig, **tick}
    key = f"batch{batch_fig['batch_samples']}_s"
    out["batch1000_s"] = out[key] * 1000 / batch_fig["batch_samples"] if key != "batch1000_s" else out[key]
    out["ratios"] = {
        "plain_python_over_single": out["plain_python_s"] / out["single_s"],
        "python_control_over_single": (out["python_control_s"] / out["single_s"]) if out["python_control_s"] else None,
        "numpy_over_batch": out["numpy_s"] / out[key],
        "single_over_c_limit": out["single_s"] / C_SINGLE_S,
        "batch1000_over_c_limit": out["batch1000_s"] / C_BATCH1000_S,
        "single_ns_per_substep": out["single_kernel_s"] / (DURATION_S * BENCH.sim.control_rate_Hz * BENCH.sim.substeps) * 1e9,
        "batch_ns_per_sample_substep": out[key] / (batch_fig["batch_samples"] * DURATION_S
                                                   * PAPER.sim.control_rate_Hz * PAPER.sim.substeps) * 1e9,
    }
    out["machine"] = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                      "python": platform.python_version(), "numba": numba.__version__, "numpy": np.__version__}
    out["quick"] = bool(quick)
    return out


def table(r: dict) -> str:
    ra = r["ratios"]
    n = r["batch_samples"]
    pc = r["python_control_s"]
    lines = [
        f"(a) one 80 s square wave (LQR), best of repeats; competitors measured over {r['short_s']:g} s and scaled",
        f"    ours (simulate)          {r['single_s'] * 1e3:10.1f} ms   {ra['single_ns_per_substep']:.1f} ns/substep (kernel),"
        f" {ra['single_over_c_limit']:.2f}x the C limit (10 ms)",
        f"    ours, kernel only        {r['single_kernel_s'] * 1e3:10.1f} ms   (run_closed_loop, without the set-up)",
        f"    ours, calibrated bundle  {r['single_calibrated_s'] * 1e3:10.1f} ms   ({r['calibrated_groups']} wire groups)",
        f"    plain Python (.py_func)  {r['plain_python_s']:10.2f} s    {ra['plain_python_over_single']:8.0f}x ours",
        (f"    python-control           {pc:10.2f} s    {ra['python_control_over_single']:8.0f}x ours" if pc is not None
         else "    python-control           (not installed: pip install control)"),
        f"(b) {n} samples, {r['threads']} threads",
        f"    ours (batch engine)      {r[f'batch{n}_s']:10.2f} s    {ra['batch_ns_per_sample_substep']:.2f} ns/sample-substep,"
        f" {ra['batch1000_over_c_limit']:.2f}x the C limit (1.8 s for 1000)",
        f"    numpy across samples     {r['numpy_s']:10.1f} s    {ra['numpy_over_batch']:8.0f}x ours",
        "(c) controller tick",
        f"    ObserverServo.step       {r['tick_us']:10.2f} us (from Python)",
        f"    compiled kernel          {r['tick_compiled_ns']:10.1f} ns (inside a compiled loop)",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true", help="a tiny smoke run (not a measurement)")
    ap.add_argument("--samples", type=int, default=1000)
    args = ap.parse_args(argv)
    try:
        import control  # noqa: F401  (availability check only)
        with_control = True
    except ImportError:
        with_control = False
        print("python-control is not installed (pip install control); skipping that competitor", file=sys.stderr)
    r = run(args.quick, with_control, args.samples)
    print(json.dumps(r, indent=2) if args.json else table(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
