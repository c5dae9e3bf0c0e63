"""Files of a sweep: ``samples.csv``, ``summary.json`` and ``histograms.png`` (matplotlib imported lazily)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .stats import metric_matrix, scalar_keys

#: metrics drawn in the histogram figure (those present)
HISTOGRAM_METRICS = (
    "rms_error_mm", "rise_time_s", "steady_state_error_pct", "overshoot_pct", "hold_voltage_V",
    "peak_voltage_V", "force_min_kg", "force_max_kg", "energy_J",
)


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def write_samples_csv(path: Path, result) -> Path:
    """One row per sample: its parameters, then its scalar metrics."""
    keys = scalar_keys(result.metrics)
    mat = metric_matrix(result.metrics, keys)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sample", *result.names, *keys, "all_plateaus_within"])
        for i in range(len(result.metrics)):
            w.writerow([i, *(f"{x:.9g}" for x in result.values[i]), *("" if not np.isfinite(x) else f"{x:.9g}"
                                                                     for x in mat[i]),
                        result.metrics[i].get("all_plateaus_within")])
    return path


def histogram_figure(path: Path, result) -> Path:
    """Histograms of the main metrics over the samples, the published bands shaded where given."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    keys = [k for k in HISTOGRAM_METRICS if k in scalar_keys(result.metrics)]
    mat = metric_matrix(result.metrics, keys)
    cols = 3
    rows = max(1, math.ceil(len(keys) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 2.8 * rows), squeeze=False)
    for ax, (j, key) in zip(axes.ravel(), enumerate(keys)):
        x = mat[:, j][np.isfinite(mat[:, j])]
        if x.size:
            ax.hist(x, bins=min(40, max(5, int(math.sqrt(x.size)))), color="tab:blue", alpha=0.8)
            for q in (5, 50, 95):
                ax.axvline(np.percentile(x, q), color="k", lw=0.8, ls="--" if q != 50 else "-")
        ax.set_title(f"{key} ({x.size}/{mat.shape[0]} defined)", fontsize=9)
        ax.tick_params(labelsize=8)
    for ax in axes.ravel()[len(keys):]:
        ax.set_visible(False)
    s = result.summary
    fig.suptitle(f"{s['controller']} on {s['experiment']}: {s['samples']} samples, "
                 f"{100 * s['fraction_meeting_all']:.1f} % meet every published figure (p5/p50/p95 dashed)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_outputs(directory, result, figure: bool = True) -> dict:
    """Write the sweep's files into ``directory``; their paths by kind."""
    d = Path(directory)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output directory {str(d)!r} cannot be created: {exc}") from None
    files = {"samples": str(write_samples_csv(d / "samples.csv", result))}
    summary_path = d / "summary.json"
    summary_path.write_text(json.dumps(_json_safe(result.summary), indent=2) + "\n")
    files["summary"] = str(summary_path)
    if figure:
        files["histograms"] = str(histogram_figure(d / "histograms.png", result))
    return files
