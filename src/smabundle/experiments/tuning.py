"""How the PID baseline's gains were found: a grid search on the simulated 1 mm step.

The paper tunes its PID "only based on experimental performance" on the unit
step. We do the same on the simulated rig: for every ``(kp, ki)`` of a
logarithmic grid (``kd = 0``: the derivative only amplifies the 25 Hz-filtered
transducer noise on this first-order, thermally slow plant), run the 1 mm step
for 10 s with the sensor noise on, and keep the pair with the smallest ITAE
``sum t |e| Ts`` among those with an overshoot of at most 10 % and a
steady-state error (last 2 s) of at most 2 %.

Run ``python -m smabundle.experiments.tuning`` to repeat it; the result is
stored in :data:`smabundle.control.pid.TUNED_PAPER_GAINS` with the date of the
plant model it was tuned on.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from ..params import PAPER, Config
from . import metrics as m

KP_GRID_V_PER_MM = tuple(float(x) for x in np.geomspace(1.0, 300.0, 21))
KI_GRID_V_PER_MM_S = tuple(float(x) for x in np.geomspace(1.0, 3000.0, 21))


def step_score(config: Config, kp: float, ki: float, seed: int = 0) -> dict:
    """ITAE, overshoot and steady-state error of the PID on the 1 mm step (10 s)."""
    from ..control.pid import PID, PIDGains
    from ..sim.closed_loop import simulate

    pid = PID(PIDGains(kp, ki, 0.0), config.sim.control_period_s, config.rig.voltage_limit_V)
    r = simulate(config, pid, "step:1", 10.0, seed=seed)
    t, y = r.time_s, r["position_measured_m"] * 1e3
    itae = float(np.sum(t * np.abs(y - 1.0)) * r.period_s)
    return {
        "kp": kp,
        "ki": ki,
        "itae": itae,
        "overshoot_pct": m.overshoot_pct(t, y, 0.0, 1.0),
        "steady_state_error_pct": m.steady_state_error_pct(t, y, 0.0, 1.0, 10.0),
        "rise_time_s": m.rise_time_s(t, y, 0.0, 1.0),
    }


def tune_pid(config: Config = PAPER, kp_grid=KP_GRID_V_PER_MM, ki_grid=KI_GRID_V_PER_MM_S) -> dict:
    """The best admissible grid point (see the module docstring) and the whole grid."""
    scores = [step_score(config, kp, ki) for kp in kp_grid for ki in ki_grid]
    ok = [s for s in scores if s["overshoot_pct"] <= 10.0 and abs(s["steady_state_error_pct"]) <= 2.0
          and math.isfinite(s["itae"])]
    best = min(ok or scores, key=lambda s: s["itae"])
    return {"best": best, "admissible": len(ok), "grid": scores}


def main() -> int:  # pragma: no cover - a procedure, run by hand
    out = tune_pid()
    b = out["best"]
    print(f"best kp={b['kp']:.4g} V/mm ki={b['ki']:.4g} V/(mm s): ITAE {b['itae']:.4g} mm s^2, "
          f"overshoot {b['overshoot_pct']:.2f} %, sse {b['steady_state_error_pct']:+.2f} %, "
          f"rise {b['rise_time_s']:.3f} s ({out['admissible']}/{len(out['grid'])} admissible)", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
