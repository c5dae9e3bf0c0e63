"""Peak memory and time of a large sweep (the issue: 10 000 samples under 2 GiB, metrics not traces).

Runs ``run_sweep`` in this process and samples the resident memory of this
process and of its worker processes together every 0.2 s.

    python benchmarks/bench_sweep_memory.py --samples 10000 --experiment square
"""

from __future__ import annotations

import argparse
import json
import threading
import time

import psutil

from smabundle.params import PAPER
from smabundle.sweep import run_sweep


def tree_rss_bytes(proc: psutil.Process) -> int:
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10000)
    ap.add_argument("--experiment", default="square")
    ap.add_argument("--controller", default="lqr")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    me = psutil.Process()
    peak = [tree_rss_bytes(me)]
    done = threading.Event()

    def sample():
        while not done.is_set():
            peak[0] = max(peak[0], tree_rss_bytes(me))
            time.sleep(0.2)

    t = threading.Thread(target=sample, daemon=True)
    t.start()
    t0 = time.perf_counter()
    r = run_sweep(PAPER, args.experiment, args.controller, args.samples,
                  ["h=80:110", "R=10:13", "ambient=20:30"], seed=0, workers=args.workers, progress=True)
    elapsed = time.perf_counter() - t0
    done.set()
    t.join()
    out = {"samples": args.samples, "experiment": args.experiment, "controller": args.controller,
           "elapsed_s": elapsed, "peak_rss_total_MiB": peak[0] / 2**20,
           "fraction_meeting_all": r.summary["fraction_meeting_all"]}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
