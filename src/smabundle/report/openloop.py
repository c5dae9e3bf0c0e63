"""Figure of an open-loop run (matplotlib is imported here, lazily, and only here)."""

from __future__ import annotations

from pathlib import Path


def plot_openloop(result, path: str | Path, *, title: str | None = None) -> Path:
    """Write a PNG of an :class:`~smabundle.sim.integrate.OpenLoopResult`.

    Four stacked panels against time: displacement (mm), reaction force (kg,
    as the paper plots it), wire temperature (C) with the austenite fraction,
    and the bundle voltage (V) with the current (A).

    Parameters
    ----------
    result : OpenLoopResult
        The run.
    path : str or Path
        Output PNG file.
    title : str, optional
        Figure title.

    Returns
    -------
    Path
        The file written.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = result.time_s
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.0), sharex=True, constrained_layout=True)
    axes[0].plot(t, result.displacement_m * 1e3, color="C0")
    axes[0].set_ylabel("displacement (mm)")
    axes[1].plot(t, result.force_kg, color="C1")
    axes[1].set_ylabel("reaction force (kg)")
    axes[2].plot(t, result.temperature_C, color="C3")
    axes[2].set_ylabel("temperature (C)")
    frac = axes[2].twinx()
    frac.plot(t, result.austenite_fraction, color="C2", linestyle="--")
    frac.set_ylabel("austenite fraction", color="C2")
    frac.set_ylim(-0.05, 1.05)
    axes[3].step(t, result.voltage_V, where="post", color="C4")
    axes[3].set_ylabel("bundle voltage (V)")
    cur = axes[3].twinx()
    cur.plot(t, result.current_A, color="C5", linestyle="--")
    cur.set_ylabel("current (A)", color="C5")
    axes[3].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
