"""Statistics of a sweep: distributions, the fraction meeting the paper's figures, the worst samples."""

from __future__ import annotations

import math

import numpy as np

from ..experiments.targets import targets

#: the experiment each figure of Section 6 shows (the cross-controller comparisons are left out)
FIGURE_EXPERIMENT = {"Fig. 3": "step", "Fig. 4": "step", "Fig. 5": "staircase", "Fig. 6": "square"}
PERCENTILES = (("min", 0.0), ("p5", 5.0), ("p50", 50.0), ("p95", 95.0), ("max", 100.0))


def scalar_keys(metrics: list[dict]) -> list[str]:
    """Numeric metric names present in the samples (in first-seen order)."""
    keys: list[str] = []
    for m in metrics:
        for k, v in m.items():
            if k not in keys and (v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))):
                keys.append(k)
    return keys


def metric_matrix(metrics: list[dict], keys: list[str]) -> np.ndarray:
    """Shape (samples, keys); a missing or undefined value is NaN."""
    out = np.full((len(metrics), len(keys)), np.nan)
    for i, m in enumerate(metrics):
        for j, k in enumerate(keys):
            v = m.get(k)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                out[i, j] = float(v)
    return out


def distribution(x: np.ndarray) -> dict:
    """``min, p5, p50, p95, max`` of the finite values, and how many were not finite."""
    x = np.asarray(x, float)
    ok = x[np.isfinite(x)]
    out = {name: (float(np.percentile(ok, q)) if ok.size else None) for name, q in PERCENTILES}
    out["undefined"] = int(x.size - ok.size)
    return out


def applicable_targets(controller: str, experiment: str) -> list:
    """The published figures that one (controller, experiment) run can be held against."""
    return [t for t in targets() if t.controller == controller and FIGURE_EXPERIMENT.get(t.figure) == experiment]


def target_checks(metrics: list[dict], controller: str, experiment: str) -> tuple[list, np.ndarray]:
    """The applicable targets and a (samples, targets) boolean matrix: does sample i meet target j."""
    ts = applicable_targets(controller, experiment)
    passed = np.zeros((len(metrics), len(ts)), dtype=bool)
    for i, m in enumerate(metrics):
        wrapped = {controller: {experiment: m}}
        for j, t in enumerate(ts):
            passed[i, j] = bool(t.check(wrapped)[1])
    return ts, passed


def summarize(metrics: list[dict], values: np.ndarray, names: list[str], controller: str,
              experiment: str, worst: int = 5, rank_by: str = "rms_error_mm") -> dict:
    """The sweep's summary: distributions, fractions meeting the paper, worst samples.

    Parameters
    ----------
    metrics : list of dict
        :func:`~smabundle.experiments.paper.result_metrics` of every sample.
    values : ndarray, shape (samples, len(names))
        The varied parameters of every sample.
    names : list of str
        The varied parameters' names.
    controller, experiment : str
    worst : int
        How many worst samples to list.
    rank_by : str
        Metric the worst samples are ranked by (largest first; an undefined value ranks worst).
    """
    keys = scalar_keys(metrics)
    mat = metric_matrix(metrics, keys)
    ts, passed = target_checks(metrics, controller, experiment)
    all_pass = passed.all(axis=1) if ts else np.ones(len(metrics), dtype=bool)
    n = len(metrics)
    summary = {
        "samples": n,
        "controller": controller,
        "experiment": experiment,
        "parameters": {name: distribution(values[:, j]) for j, name in enumerate(names)},
        "metrics": {k: distribution(mat[:, j]) for j, k in enumerate(keys)},
        "targets": [
            {"figure": t.figure, "quantity": t.quantity, "published": t.published, "tolerance": t.tolerance,
             "fraction_meeting": float(passed[:, j].mean()) if n else math.nan}
            for j, t in enumerate(ts)
        ],
        "fraction_meeting_all": float(all_pass.mean()) if n else math.nan,
    }
    if rank_by in keys:
        score = mat[:, keys.index(rank_by)]
        order = np.argsort(np.where(np.isfinite(score), score, np.inf), kind="stable")[::-1]
    else:
        order = np.arange(n)
    rows = []
    for i in order[: max(0, int(worst))]:
        rows.append({
            "sample": int(i),
            "parameters": {name: float(values[i, j]) for j, name in enumerate(names)},
            rank_by: (None if not math.isfinite(mat[i, keys.index(rank_by)]) else float(mat[i, keys.index(rank_by)]))
            if rank_by in keys else None,
            "failed_targets": [f"{t.figure}: {t.quantity}" for j, t in enumerate(ts) if not passed[i, j]],
        })
    summary["worst"] = {"ranked_by": rank_by, "samples": rows}
    return summary
