"""Run a robustness sweep: N parameter samples of one experiment, metrics kept, traces dropped.

The samples are cut into chunks; each chunk is one call of the batch engine
(:mod:`smabundle.sim.engine`) followed by the metrics of
:func:`smabundle.experiments.paper.result_metrics` for each of its samples, so
that a sample's metrics are exactly those of a single run of its
configuration. A chunk keeps only the trace columns the metrics read
(``chunk x n x 6`` floats) and returns the metrics, so memory does not grow
with the number of samples.

Where the chunks run:

* ``workers=1``: in this process (the engine's blocks on every core through numba's threads);
* ``workers=K > 1``: K local processes, each running its chunks in one thread (the
  metrics then run in parallel as well);
* ``scheduler="tcp://HOST:PORT"``: the tasks of an existing Dask cluster
  (``dask.distributed``), one task per chunk, each in its worker thread (no numba
  thread pool is entered, so a worker may run several tasks at once).
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, ParameterError
from ..experiments.paper import EXPERIMENTS, check_experiment, result_metrics
from ..params import Config
from .sampling import Vary, config_for, draw_samples, parse_vary
from .stats import summarize

#: samples per chunk (one engine call each)
CHUNK = 64


@dataclass(frozen=True)
class ChunkTask:
    """Everything one chunk needs (picklable: configurations are frozen dataclasses)."""

    configs: tuple
    controller: str
    experiment: str
    seed: int
    noise: bool
    design_config: Config
    parallel: bool = True  # the engine's blocks on numba's threads (False: worker processes, Dask tasks)


def run_chunk(task: ChunkTask) -> list[dict]:
    """Run one chunk; the metrics of each of its samples, in order."""
    from ..sim import engine
    from ..sim.references import parse_reference

    spec, duration = EXPERIMENTS[task.experiment]
    plan = engine.plan_batch(list(task.configs), task.controller, parse_reference(spec), duration,
                             seed=task.seed, noise=task.noise, design_config=task.design_config)
    traces = plan.run(columns=engine.METRIC_COLUMNS, parallel=task.parallel)
    g = task.design_config.load.gravity_m_per_s2
    return [result_metrics(plan.result(traces[i], i, engine.METRIC_COLUMNS), g) for i in range(plan.samples)]


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, enabled: bool = True, stream=None) -> None:
        self.total, self.done, self.enabled = total, 0, enabled
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()

    def update(self, k: int) -> None:
        self.done += k
        if not self.enabled:
            return
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac)
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / frac - elapsed if frac > 0 else math.nan
        self.stream.write(f"\rsweep [{bar:<30}] {self.done}/{self.total} samples, {elapsed:.1f} s, "
                          f"eta {eta:.0f} s ")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


@dataclass
class SweepResult:
    """Parameters and metrics of every sample, and the summary."""

    names: list
    values: np.ndarray  # (samples, len(names))
    metrics: list  # per sample
    summary: dict
    elapsed_s: float


def _tasks(configs, controller, experiment, seed, noise, base, chunk, parallel):
    out = []
    for lo in range(0, len(configs), chunk):
        out.append(ChunkTask(tuple(configs[lo:lo + chunk]), controller, experiment, seed, noise, base, parallel))
    return out


def _run_local(tasks, workers, progress):
    results = [None] * len(tasks)
    if workers == 1:
        for i, t in enumerate(tasks):
            results[i] = run_chunk(t)
            progress.update(len(t.configs))
        return results
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: numba's thread pool in this process must not be forked
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(run_chunk, t): i for i, t in enumerate(tasks)}
        for f in as_completed(futures):
            i = futures[f]
            results[i] = f.result()
            progress.update(len(tasks[i].configs))
    return results


def _run_dask(tasks, scheduler, progress):
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - an install problem
        raise ConfigError("--scheduler needs dask.distributed (pip install 'distributed')") from None
    try:
        client = Client(scheduler, timeout=10) if isinstance(scheduler, str) else scheduler
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler {scheduler!r}: {exc}") from None
    own = isinstance(scheduler, str)
    try:
        futures = client.map(run_chunk, tasks, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(tasks)
        for f in as_completed(futures):
            i = index[f.key]
            results[i] = f.result()
            progress.update(len(tasks[i].configs))
        return results
    finally:
        if own:
            client.close()


def run_sweep(
    base: Config,
    experiment: str = "square",
    controller: str = "lqr",
    samples: int = 100,
    vary=(),
    seed: int = 0,
    workers: int | None = None,
    scheduler=None,
    noise: bool = True,
    chunk: int = CHUNK,
    progress: bool = True,
    worst: int = 5,
) -> SweepResult:
    """Run ``samples`` closed-loop runs of ``experiment`` over the ``vary`` ranges.

    Parameters
    ----------
    base : Config
        The nominal configuration: the controller is designed on it, and every
        sample is it with the varied parameters replaced.
    experiment : {"step", "staircase", "square"}
    controller : {"lqr", "h2", "pid"}
    samples : int
    vary : sequence of str or Vary
        ``NAME=LO:HI`` items (see :mod:`smabundle.sweep.sampling`).
    seed : int
        Seed of the parameter draw and of the (shared) sensor noise.
    workers : int, optional
        Local processes (default: the number of CPUs); 1 runs in this process.
    scheduler : str or distributed.Client, optional
        ``tcp://HOST:PORT`` of a Dask scheduler (or a client): run the chunks there.
    noise : bool
    chunk : int
        Samples per engine call.
    progress : bool
        Show a progress bar on stderr.
    worst : int
        Worst samples listed in the summary.
    """
    from ..control.factory import check_name

    check_experiment(experiment)
    controller = check_name(controller)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed={seed!r} must be a whole number >= 0")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers={workers!r} must be a whole number >= 1")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ParameterError(f"chunk={chunk!r} must be a whole number >= 1")
    varies = [v if isinstance(v, Vary) else parse_vary(v, base) for v in vary]
    names = [v.name for v in varies]
    if len(set(names)) != len(names):
        raise ParameterError(f"--vary names must be distinct, got {', '.join(names)}")
    values = draw_samples(base, varies, samples, seed)
    configs = [config_for(base, varies, row) for row in values]
    t0 = time.perf_counter()
    bar = Progress(len(configs), progress)
    if scheduler is not None:
        tasks = _tasks(configs, controller, experiment, int(seed), noise, base, chunk, False)
        chunks = _run_dask(tasks, scheduler, bar)
    else:
        per = min(chunk, max(1, math.ceil(len(configs) / workers)))
        tasks = _tasks(configs, controller, experiment, int(seed), noise, base, per, workers == 1)
        chunks = _run_local(tasks, min(workers, len(tasks)), bar)
    metrics = [m for c in chunks for m in c]
    summary = summarize(metrics, values, names, controller, experiment, worst=worst)
    summary["seed"] = int(seed)
    summary["vary"] = {v.name: [v.low, v.high] for v in varies}
    elapsed = time.perf_counter() - t0
    summary["elapsed_s"] = elapsed
    return SweepResult(names, values, metrics, summary, elapsed)
