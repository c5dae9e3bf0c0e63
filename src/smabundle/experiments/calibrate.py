"""The rise-time calibration of the ``paper`` configuration: a rerunnable procedure.

The paper's bundle rises from 0.1 to 0.9 mm in 0.53 s under its LQR and H2
controllers (Section 6); the homogeneous lumped bundle of Table 1 does it in
~0.03 s. This module holds the procedure that measures that gap, evaluates the
candidate explanations within their physically plausible ranges, and
calibrates the stored values of :data:`smabundle.params.PAPER`
(``docs/reproduction.md``, section "The rise-time problem").

Steps (``python -m smabundle.experiments.calibrate`` runs them all and prints the
tables; ``--quick`` skips the candidate table):

1. :func:`fit_branch_shape` -- the shape of the transformation branches (a toe
   below As/Mf and a tail above Af/Ms, :func:`smabundle.plant.phase.branch_knot`)
   fitted by least squares to the measured isobaric cycles of a Flexinol wire
   (``../shared/data/flexinol-isobaric``, 100 and 200 MPa), and the
   Clausius-Clapeyron slope from the shift of the fitted knots between the two
   stresses (:func:`fit_clausius_clapeyron`).
2. :func:`candidate_table` -- the LQR 1 mm step (noise on, seed 0) for each
   candidate explanation alone, at the ends of its plausible range
   (:data:`CANDIDATES`, each with its source).
3. :func:`calibrate_extra_heat_capacity` -- with the fitted shape and the stated
   spread fixed, the one remaining knob, the extra heat capacity in contact with
   the wires (``spread.extra_heat_capacity_fraction``), solved by bisection so
   that the LQR rise time is the published 0.53 s.

Nothing is tuned by hand: the stored values in ``params.py`` are what
:func:`calibrated_overrides` returns, rounded as stated there, and
``tests/test_calibration.py`` holds the calibrated configuration against the
published figures.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import ParameterError
from ..params import HOMOGENEOUS, PAPER, Config, apply_overrides

#: the published rise time 0.1 -> 0.9 mm, both controllers (Section 6), s
PUBLISHED_RISE_S = 0.53

#: the isobaric Flexinol cycles (relative to the repository's parent directory)
ISOBARIC_FILES = {100e6: "isobaric_100MPa.txt", 200e6: "isobaric_200MPa.txt"}


def isobaric_dir() -> Path:
    """``../shared/data/flexinol-isobaric`` of the working tree (or ``$SMABUNDLE_SHARED``)."""
    import os

    env = os.environ.get("SMABUNDLE_SHARED")
    if env:
        return Path(env) / "data" / "flexinol-isobaric"
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent.parent / "shared" / "data" / "flexinol-isobaric"
        if cand.is_dir():
            return cand
    raise ParameterError(
        "the Flexinol isobaric data (../shared/data/flexinol-isobaric) was not found; "
        "set SMABUNDLE_SHARED to the shared directory"
    )


def load_isobaric(path: str | Path):
    """One isobaric cycle: ``(T_heat_C, xi_heat, T_cool_C, xi_cool, stress_Pa)``.

    The austenite fraction is the recovered strain ``1 - eps / eps_max``, with
    ``eps_max`` the mean strain of the first 20 (coldest) rows; the row of
    maximum temperature separates heating from cooling (README of the data).
    """
    d = np.loadtxt(path)
    T, eps, stress = d[:, 0], d[:, 1], d[:, 2]
    i = int(np.argmax(T))
    eps_max = float(np.mean(eps[:20]))
    xi = 1.0 - eps / eps_max
    return T[: i + 1], xi[: i + 1], T[i:], xi[i:], float(np.mean(stress)) * 1e6


# ------------------------------------------------------------------- 1. the data fit


@dataclass(frozen=True)
class BranchFit:
    """Shaped branches fitted to one isobaric cycle (temperatures in C, widths in K).

    ``toe_K, toe_fraction, tail_K, tail_fraction`` are shared by the heating and
    cooling branches (as in the plant, :func:`smabundle.plant.phase.branch_knot`);
    ``as_C, af_C`` and ``mf_C, ms_C`` are the ends of the steep (linear) parts.
    """

    stress_Pa: float
    as_C: float
    af_C: float
    ms_C: float
    mf_C: float
    toe_K: float
    toe_fraction: float
    tail_K: float
    tail_fraction: float
    rms: float

    @property
    def heating_band_K(self) -> float:
        return self.af_C - self.as_C


def _shaped(T, low, high, toe_K, toe_f, tail_K, tail_f):
    xs = np.array([low - toe_K, low, high, high + tail_K])
    ys = np.array([0.0, toe_f, 1.0 - tail_f, 1.0])
    return np.interp(T, xs, ys)


def fit_branch_shape(path: str | Path) -> BranchFit:
    """Least-squares fit of the shaped branches to one isobaric cycle.

    Parameters are the four knot temperatures of the steep parts (As, Af, Mf, Ms)
    and the shared ``toe_K, toe_fraction, tail_K, tail_fraction``; residuals are
    the fraction errors of every heating and cooling row.
    """
    from scipy.optimize import least_squares

    Th, xh, Tc, xc, stress = load_isobaric(path)

    def resid(p):
        a_s, band_a, m_f, band_m, toe_K, toe_f, tail_K, tail_f = p
        rh = _shaped(Th, a_s, a_s + band_a, toe_K, toe_f, tail_K, tail_f) - xh
        rc = _shaped(Tc, m_f, m_f + band_m, toe_K, toe_f, tail_K, tail_f) - xc
        return np.concatenate([rh, rc])

    p0 = [70.0, 30.0, 50.0, 30.0, 25.0, 0.07, 30.0, 0.1]
    lo = [20.0, 1.0, 10.0, 1.0, 0.5, 1e-3, 0.5, 1e-3]
    hi = [150.0, 80.0, 150.0, 80.0, 80.0, 0.4, 80.0, 0.4]
    sol = least_squares(resid, p0, bounds=(lo, hi))
    a_s, band_a, m_f, band_m, toe_K, toe_f, tail_K, tail_f = sol.x
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    return BranchFit(stress, a_s, a_s + band_a, m_f + band_m, m_f, toe_K, toe_f, tail_K, tail_f, rms)


def fit_all(directory: str | Path | None = None) -> dict[float, BranchFit]:
    """:func:`fit_branch_shape` of every file of :data:`ISOBARIC_FILES`, by nominal stress."""
    d = Path(directory) if directory is not None else isobaric_dir()
    return {s: fit_branch_shape(d / name) for s, name in ISOBARIC_FILES.items()}


def fit_clausius_clapeyron(fits: Mapping[float, BranchFit]) -> dict[str, float]:
    """Clausius-Clapeyron slopes (Pa/K) from the shift of the fitted knots with stress.

    ``C_A = d sigma / d(As, Af midpoint)``, ``C_M`` likewise from (Mf, Ms).
    """
    (s1, f1), (s2, f2) = sorted(fits.items())[:2]
    mid_a = lambda f: 0.5 * (f.as_C + f.af_C)  # noqa: E731
    mid_m = lambda f: 0.5 * (f.mf_C + f.ms_C)  # noqa: E731
    return {
        "austenite_Pa_per_K": (f2.stress_Pa - f1.stress_Pa) / (mid_a(f2) - mid_a(f1)),
        "martensite_Pa_per_K": (f2.stress_Pa - f1.stress_Pa) / (mid_m(f2) - mid_m(f1)),
    }


def fitted_shape(fits: Mapping[float, BranchFit]) -> dict[str, float]:
    """Mean toe/tail over the fitted cycles, as ``wire.branch_*`` overrides."""
    f = list(fits.values())
    return {
        "branch_toe_width_K": float(np.mean([x.toe_K for x in f])),
        "branch_toe_fraction": float(np.mean([x.toe_fraction for x in f])),
        "branch_tail_width_K": float(np.mean([x.tail_K for x in f])),
        "branch_tail_fraction": float(np.mean([x.tail_fraction for x in f])),
    }


# ----------------------------------------------------------- 2. measuring a candidate

STEP_KEYS = ("rise_time_s", "steady_state_error_pct", "peak_voltage_V", "hold_voltage_V",
             "force_min_kg", "force_max_kg", "estimation_error_std_mm")


def step_metrics(config: Config, controller: str = "lqr", seed: int = 0, noise: bool = True) -> dict:
    """The 1 mm step (10 s) of the paper on ``config``: the metrics of :data:`STEP_KEYS`."""
    from .paper import run_experiment

    m = run_experiment(config, controller, "step", seed=seed, noise=noise).metrics
    return {k: m[k] for k in STEP_KEYS}


@dataclass(frozen=True)
class Candidate:
    """One candidate explanation at one value of its plausible range."""

    name: str
    overrides: dict
    source: str


def _spread(**kw):
    return {"spread": {"groups": 12, **kw}}


#: Candidate explanations, each alone on the paper's homogeneous bundle, at the ends of
#: its plausible range (``source`` says where the range comes from).
CANDIDATES: tuple[Candidate, ...] = (
    Candidate("homogeneous (Table 1, G = 1)", {}, "the paper's model"),
    Candidate("resistance spread 5 %", _spread(resistance_rel_std=0.05),
              "Flexinol resistance tolerance (Dynalloy: ~ +-5-10 % per lot)"),
    Candidate("resistance spread 10 %", _spread(resistance_rel_std=0.10), "upper end"),
    Candidate("convection spread 15 %", _spread(heat_transfer_rel_std=0.15),
              "inner vs outer wires of a packed bundle; Table 1 h = 80-110 (+-15 %)"),
    Candidate("transformation temperatures 3 K", _spread(transformation_temp_std_K=3.0),
              "Dynalloy lot spread of As/Af (~ +-3-5 K)"),
    Candidate("transformation temperatures 8 K", _spread(transformation_temp_std_K=8.0),
              "lot spread plus stress non-uniformity between wires (a slack of +-0.6 mm "
              "is +-56 MPa, +-7 K at the fitted 8 MPa/K)"),
    Candidate("Clausius-Clapeyron 8 MPa/K + temperatures 8 K",
              {**_spread(transformation_temp_std_K=8.0),
               "wire": {"cc_slope_austenite_Pa_per_K": 8e6, "cc_slope_martensite_Pa_per_K": 8e6}},
              "slope fitted to the 100/200 MPa isobaric cycles"),
    Candidate("extra heat capacity 0.5", _spread(extra_heat_capacity_fraction=0.5),
              "crimps and end-plate contact as a lumped capacity, upper plausible estimate"),
    Candidate("extra heat capacity 3", _spread(extra_heat_capacity_fraction=3.0),
              "far above plausible: shows the sensitivity"),
    Candidate("h 80, ambient 30 C", {"thermal": {"heat_transfer_W_per_m2K": 80.0, "ambient_C": 30.0}},
              "Table 1 h = 80-110, Section 4 ambient 20-30 C (least loss)"),
    Candidate("h 110, ambient 20 C, R 13 ohm",
              {"thermal": {"heat_transfer_W_per_m2K": 110.0, "ambient_C": 20.0},
               "bundle": {"resistance_ohm": 13.0}},
              "Table 1, Section 4 (most loss, least power)"),
    Candidate("shaped branches (fitted toe/tail)", {"wire": "FITTED"},
              "least-squares fit to the Flexinol isobaric cycles (step 1)"),
)


def _resolve(overrides: dict, shape: Mapping[str, float]) -> dict:
    out = {}
    for section, values in overrides.items():
        if values == "FITTED":
            out[section] = dict(shape)
        else:
            out[section] = dict(values)
    return out


def candidate_table(shape: Mapping[str, float], base: Config = None,
                    controller: str = "lqr") -> list[dict]:
    """Run every candidate of :data:`CANDIDATES` alone; rows of name, source and metrics.

    ``base`` defaults to the homogeneous Table 1 bundle (:func:`homogeneous_config`).
    """
    base = homogeneous_config() if base is None else base
    rows = []
    for c in CANDIDATES:
        cfg = apply_overrides(base, _resolve(c.overrides, shape))
        rows.append({"name": c.name, "source": c.source, **step_metrics(cfg, controller)})
    return rows


def homogeneous_config() -> Config:
    """The paper's homogeneous bundle taken literally, :data:`~smabundle.params.HOMOGENEOUS`
    (Table 1, Section 4 nominal; PAPER with this module's calibration undone)."""
    return HOMOGENEOUS


# ----------------------------------------------------------- 3. the calibration


#: Spread held fixed in the calibration (mid-range of the plausible values above): it
#: smooths the bundle (the load-wire mode is excited less) but barely moves the rise time.
CALIBRATION_SPREAD = {
    "groups": 12,
    "resistance_rel_std": 0.05,
    "heat_transfer_rel_std": 0.10,
    "transformation_temp_std_K": 3.0,
    "extra_heat_capacity_rel_std": 0.2,
}


#: The power budget held fixed in the calibration, at the ends of the stated ranges that
#: cool fastest (the paper's square wave needs the load back down within the 7.5 s
#: relaxation) while keeping the hold voltage near the paper's 15 V:
#: h = 110 W/(m^2 K) (Table 1: 80-110) and ambient 20 C (Section 4: 20-30 C). With
#: h = 100 the 3 -> 1 mm relaxations of the square wave end 12-18 % high. The bundle
#: resistance stays the one derived from the mid resistivity (11.0 ohm; Section 4: 10-13).
CALIBRATION_POWER_BUDGET = {
    "thermal": {"heat_transfer_W_per_m2K": 110.0, "ambient_C": 20.0},
}


def calibration_base(shape: Mapping[str, float]) -> Config:
    """Homogeneous Table 1 + the fitted branch shape + :data:`CALIBRATION_SPREAD` +
    :data:`CALIBRATION_POWER_BUDGET` (the extra heat capacity still 0)."""
    over = {"wire": dict(shape), "spread": dict(CALIBRATION_SPREAD), **CALIBRATION_POWER_BUDGET}
    return apply_overrides(homogeneous_config(), over)


def calibrate_extra_heat_capacity(base: Config, target_s: float = PUBLISHED_RISE_S,
                                  lo: float = 0.0, hi: float = 10.0, tol: float = 0.01,
                                  controller: str = "lqr") -> tuple[float, dict]:
    """Bisection on ``spread.extra_heat_capacity_fraction`` for the rise time ``target_s``.

    The rise time grows monotonically with the capacity (more heat per kelvin
    of the toe). Returns the fraction (to ``tol``) and the step metrics there.

    Raises
    ------
    ParameterError
        The target is not bracketed by ``[lo, hi]``.
    """

    def rise(f):
        cfg = apply_overrides(base, {"spread": {"extra_heat_capacity_fraction": f}})
        return step_metrics(cfg, controller)

    m_lo, m_hi = rise(lo), rise(hi)
    if not (m_lo["rise_time_s"] <= target_s <= m_hi["rise_time_s"]):
        raise ParameterError(
            f"rise time {target_s} s is not bracketed by extra_heat_capacity_fraction in [{lo}, {hi}] "
            f"({m_lo['rise_time_s']:.3f}..{m_hi['rise_time_s']:.3f} s)"
        )
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        m = rise(mid)
        if m["rise_time_s"] < target_s:
            lo = mid
        else:
            hi, m_hi = mid, m
    return hi, m_hi


def _round_sig(x: float, digits: int = 3) -> float:
    return float(f"{x:.{digits}g}")


def calibrated_overrides(directory: str | Path | None = None) -> dict:
    """Run steps 1 and 3: the overrides that make :data:`~smabundle.params.PAPER`.

    The fitted shape is rounded to 3 significant digits before the bisection,
    and the extra heat capacity to 0.01 (the bisection tolerance), so the values
    stored in ``params.py`` are exactly what this returns.
    """
    fits = fit_all(directory)
    shape = {k: _round_sig(v) for k, v in fitted_shape(fits).items()}
    f, _ = calibrate_extra_heat_capacity(calibration_base(shape))
    f = round(f, 2)
    return {"wire": shape, "spread": {**CALIBRATION_SPREAD, "extra_heat_capacity_fraction": f},
            **CALIBRATION_POWER_BUDGET}


# ----------------------------------------------------------------------- printing


def _row(name, m):
    return (f"| {name} | {m['rise_time_s']:.3f} | {m['force_min_kg']:.2f}-{m['force_max_kg']:.2f} | "
            f"{m['hold_voltage_V']:.1f} | {m['steady_state_error_pct']:+.1f} |")


def _main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m smabundle.experiments.calibrate", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="skip the candidate table")
    args = ap.parse_args(argv)
    fits = fit_all()
    print("1. shaped branches fitted to the Flexinol isobaric cycles")
    for s, f in fits.items():
        print(f"   {s / 1e6:.0f} MPa: As {f.as_C:.1f} Af {f.af_C:.1f} Mf {f.mf_C:.1f} Ms {f.ms_C:.1f} C; "
              f"toe {f.toe_K:.1f} K / {f.toe_fraction:.3f}; tail {f.tail_K:.1f} K / {f.tail_fraction:.3f}; "
              f"rms {f.rms:.4f}")
    cc = fit_clausius_clapeyron(fits)
    print(f"   Clausius-Clapeyron: C_A {cc['austenite_Pa_per_K'] / 1e6:.2f} MPa/K, "
          f"C_M {cc['martensite_Pa_per_K'] / 1e6:.2f} MPa/K")
    shape = {k: _round_sig(v) for k, v in fitted_shape(fits).items()}
    print("   shape used (mean of the two fits, 3 digits):", shape)
    if not args.quick:
        print("\n2. candidates alone (LQR 1 mm step, noise on, seed 0)")
        print("| candidate | rise 0.1-0.9 mm (s) | force (kg) | hold (V) | SSE (%) |")
        print("|---|---|---|---|---|")
        for r in candidate_table(shape):
            print(_row(r["name"], r))
    print("\n3. calibration of the extra heat capacity for the 0.53 s rise (LQR)")
    base = calibration_base(shape)
    f, m = calibrate_extra_heat_capacity(base)
    f = round(f, 2)
    print(f"   extra_heat_capacity_fraction = {f:.2f}")
    print("| configuration (cumulative) | rise 0.1-0.9 mm (s) | force (kg) | hold (V) | SSE (%) |")
    print("|---|---|---|---|---|")
    h = homogeneous_config()
    ladder = [
        ("homogeneous, Table 1 (before)", h),
        ("+ fitted branch shape", apply_overrides(h, {"wire": dict(shape)})),
        ("+ spread (R 5 %, h 10 %, T 3 K, G = 12)",
         apply_overrides(h, {"wire": dict(shape), "spread": dict(CALIBRATION_SPREAD)})),
        ("+ h 110, ambient 20 C", base),
        (f"+ extra heat capacity {f:.2f} (calibrated), LQR",
         apply_overrides(base, {"spread": {"extra_heat_capacity_fraction": f}})),
    ]
    for name, cfg in ladder:
        print(_row(name, step_metrics(cfg)))
    cal = ladder[-1][1]
    print(_row(f"+ extra heat capacity {f:.2f} (calibrated), H2", step_metrics(cal, "h2")))
    print(_row("PAPER as stored, LQR", step_metrics(PAPER)))
    print(_row("PAPER as stored, H2", step_metrics(PAPER, "h2")))
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
