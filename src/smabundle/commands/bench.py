"""``smabundle bench [--json] [--quick] [--samples N]``: the engine against its peers, side by side.

The benchmark cases and their competitors (plain Python, numpy, python-control)
live in the source tree's ``benchmarks/`` directory (``bench_engine.py``,
``baselines.py``); this command runs them in this process. python-control is a
test-only dependency, imported only here.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import ConfigError


def _benchmarks_dir() -> Path:
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "benchmarks" / "bench_engine.py"
        if candidate.is_file():
            return candidate.parent
    raise ConfigError("smabundle bench runs from a source checkout: benchmarks/bench_engine.py was not found "
                      "above the installed package (install with pip install -e .)")


def load_bench():
    """The ``benchmarks/bench_engine.py`` module."""
    d = str(_benchmarks_dir())
    if d not in sys.path:
        sys.path.insert(0, d)
    import bench_engine  # one module name, so numba's cache of its kernels stays valid

    return bench_engine


def run(args) -> int:
    if args.samples < 1:
        raise ConfigError(f"--samples {args.samples} must be >= 1")
    bench = load_bench()
    try:
        import control  # noqa: F401  (availability check only)
        with_control = True
    except ImportError:
        with_control = False
        print("smabundle bench: python-control is not installed, skipping that competitor "
              "(pip install control)", file=sys.stderr)
    r = bench.run(quick=args.quick, with_control=with_control, batch=args.samples)
    print(json.dumps(r, indent=2) if args.json else bench.table(r))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bench", help="time the engine against plain Python, numpy and python-control",
        description="Run the benchmark cases of benchmarks/bench_engine.py in this process: one 80 s square "
                    "wave (ours, plain Python, python-control), 1000 samples (ours, numpy) and the "
                    "controller tick. Keys of --json: single_s, batch1000_s, python_control_s, "
                    "plain_python_s, tick_us, and the measured ratios.",
    )
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--quick", action="store_true", help="a tiny smoke run (not a measurement)")
    p.add_argument("--samples", type=int, default=1000, metavar="N", help="samples of the batch case (default 1000)")
    p.set_defaults(func=run)
