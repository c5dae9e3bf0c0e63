"""Figures to lay beside the paper's Fig. 3-6 (matplotlib is imported here, lazily).

Each function takes ``{controller: SimResult}`` for one experiment and writes
one PNG; the axes follow the paper's (mm, kg, V, seconds).
"""

from __future__ import annotations

from pathlib import Path

LABELS = {"lqr": "LQR + Kalman", "h2": "H2", "pid": "PID"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def fig3_step(results: dict, path) -> Path:
    """Fig. 3: unit-step position vs reference, one panel per controller."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.4), squeeze=False)
    for ax, (name, r) in zip(axes[0], results.items()):
        ax.plot(r.time_s, r["position_measured_m"] * 1e3, label="measure")
        ax.plot(r.time_s, r["reference_m"] * 1e3, "--", label="reference")
        ax.set(title=f"Fig. 3: {LABELS.get(name, name)}", xlabel="time (s)", ylabel="position (mm)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right")
    return _save(fig, path)


def fig4_voltage_force_estimation(results: dict, gravity_m_per_s2: float, path) -> Path:
    """Fig. 4: command voltage, reaction force (kg) and estimation error during the step."""
    plt = _plt()
    fig, axes = plt.subplots(3, len(results), figsize=(4.2 * len(results), 7.5), squeeze=False, sharex=True)
    for j, (name, r) in enumerate(results.items()):
        a0, a1, a2 = axes[0, j], axes[1, j], axes[2, j]
        a0.plot(r.time_s, r["voltage_V"])
        a0.set(title=f"Fig. 4: {LABELS.get(name, name)}", ylabel="voltage (V)", ylim=(-1, 32))
        a1.plot(r.time_s, r["force_measured_N"] / gravity_m_per_s2)
        a1.axhspan(5.0, 5.4, color="green", alpha=0.1, label="paper 5.0-5.4 kg")
        a1.set(ylabel="force (kg)")
        a1.legend(loc="upper right", fontsize=8)
        a2.plot(r.time_s[1:], r["estimation_error_mm"][1:])
        a2.set(ylabel="estimation error (mm)", xlabel="time (s)")
        for a in (a0, a1, a2):
            a.grid(alpha=0.3)
    return _save(fig, path)


def _tracking(results: dict, title: str, path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(2, len(results), figsize=(4.2 * len(results), 5.5), squeeze=False, sharex=True)
    for j, (name, r) in enumerate(results.items()):
        y = r["position_measured_m"] * 1e3
        ref = r["reference_m"] * 1e3
        axes[0, j].plot(r.time_s, y, label="measure")
        axes[0, j].plot(r.time_s, ref, "--", label="reference")
        axes[0, j].set(title=f"{title}: {LABELS.get(name, name)}", ylabel="position (mm)")
        axes[0, j].legend(loc="upper right", fontsize=8)
        axes[1, j].plot(r.time_s, y - ref)
        axes[1, j].set(ylabel="position error (mm)", xlabel="time (s)", ylim=(-3, 3))
        for a in axes[:, j]:
            a.grid(alpha=0.3)
    return _save(fig, path)


def fig5_staircase(results: dict, path) -> Path:
    """Fig. 5: the 0-2-4-2-0 mm step series and its error."""
    return _tracking(results, "Fig. 5", path)


def fig6_square(results: dict, path) -> Path:
    """Fig. 6: the 0.08 Hz square wave between 1 and 3 mm and its error."""
    return _tracking(results, "Fig. 6", path)
