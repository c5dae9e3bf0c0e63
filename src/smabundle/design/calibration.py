"""The paper's controller gains: named design calibrations and the runtime design object.

Lee & Mavroidis (2002), Section 6, print the gains

    LQR + Kalman:  K = 18.01356, L = 1.110429   (Q = 50, R = 0.1, Bw Rwp Bw' = 0.01, Rv = 50 000)
    H2:            K = 18.65029, L = 1.109502   (z = [y, x', u]', "error weighted above saturation")

but not every parameter behind them (Ka, the h, R and c used, the units of y).
A *calibration* names the physical parameters of the design model of Eq. (37)-(40)
(:func:`smabundle.linear.design_model`) and the design weights; the gains are
always computed, never stored.

``paper``
    ``h``, ``R`` and an effective ``C`` solved (by :func:`derive_paper_calibration`)
    so that the paper's weights give its LQR ``K`` and ``L`` and its H2 ``L``
    to a relative 1e-6, and an H2 weight on ``x'`` solved for its H2 ``K``.
    The readings this takes (``u = command**2`` through ``Ka = 10``, so
    ``B = Ka**2 / (rho c Vv R)``; the transforming ``c = 2695``; ``Q`` on the output
    ``y``; the process and measurement covariances swapped relative to the printed
    text; the printed H2 ``L`` being the predictor-form gain) are explained in
    ``docs/reproduction.md``.
``table1``
    Table 1 taken literally: ``C = L0 H / (Af - As)`` (1.525 mm/K) and the
    configuration's ``h`` and ``R``, with the same weights.

Run ``python -m smabundle.design.calibration`` to re-derive the ``paper`` values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from ..errors import DesignError
from ..params import PAPER, Config
from .h2 import GeneralizedPlant, closed_loop, h2, h2_norm
from .kalman import kalman
from .lqr import dlqr_output
from .servo import servo_gains

METHODS = ("lqr", "h2")

#: The gains printed in Section 6 of the paper (the targets of the ``paper`` calibration).
PUBLISHED_GAINS = {
    "lqr": {"K": 18.01356, "L": 1.110429},
    "h2": {"K": 18.65029, "L": 1.109502},
}


@dataclass(frozen=True)
class Calibration:
    """Physical parameters of the design model and the design weights.

    Attributes
    ----------
    name : str
    h_W_per_m2K : float or None
        Convection coefficient of Eq. (37); None: the configuration's.
    resistance_ohm : float or None
        Bundle resistance of Eq. (37); None: the configuration's.
    output_gain_mm_per_K : float or None
        ``C`` of Eq. (39)-(40) (mm/K); None: ``L0 H / (Af - As)``.
    heat_capacity : {"transforming", "single"}
        ``c`` of Eq. (37): 2695 or 235 J/(kg K).
    T_prime_C : float
        ``T'`` of Eq. (42) (the paper's experimental 25 C).
    output_weight : float
        ``Q`` on ``y`` (1/mm^2), Eq. (20)-(21) and the ``y`` entry of the H2 ``z``.
    input_weight : float
        ``R`` on ``u`` (1/V^4), Eq. (20)-(21) and the ``u`` entry of ``z``.
    process_noise : float
        Process-noise covariance on the state (K^2), Eq. (23) ``Bw Rwp Bw'``;
        the H2 ``B1 = [sqrt(process_noise) I, 0]``.
    measurement_noise : float
        Measurement-noise covariance (mm^2), Eq. (22)-(23) ``Dw Rwm Dw'``;
        the H2 ``D21 = [0, sqrt(measurement_noise) I]``.
    h2_state_weight : float
        Squared weight on the deviation state ``x'`` (Eq. 19) in the H2
        ``z = [sqrt(Q) y', sqrt(h2_state_weight) x', sqrt(R) u']`` (1/K^2).
    note : str
        Where the values come from.
    """

    name: str
    h_W_per_m2K: float | None
    resistance_ohm: float | None
    output_gain_mm_per_K: float | None
    heat_capacity: str = "transforming"
    T_prime_C: float = 25.0
    output_weight: float = 50.0
    input_weight: float = 0.1
    process_noise: float = 50_000.0
    measurement_noise: float = 0.01
    h2_state_weight: float = 0.0
    note: str = ""

    def __post_init__(self) -> None:
        for name in ("h_W_per_m2K", "resistance_ohm", "output_gain_mm_per_K"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise DesignError(f"calibration {self.name!r}: {name}={v!r} must be a positive number or None")
        for name in ("output_weight", "input_weight", "process_noise", "measurement_noise"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise DesignError(f"calibration {self.name!r}: {name}={v!r} must be a positive number")
        v = self.h2_state_weight
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise DesignError(f"calibration {self.name!r}: h2_state_weight={v!r} must be >= 0")
        if self.heat_capacity not in ("transforming", "single"):
            raise DesignError(
                f"calibration {self.name!r}: heat_capacity={self.heat_capacity!r} must be 'transforming' or 'single'"
            )


# Solved by derive_paper_calibration(PAPER) (python -m smabundle.design.calibration):
# brentq on h (from the ratio of the two printed L's, Ad = L_H2 / L_LQR), on C (the
# Kalman filter gain), on R (the LQR K, on the branch B ~ 2 K/(s V^2), not the one at
# 289 ohm) and on the H2 weight of x' (the H2 K). h = 108.9 lies in Table 1's
# 80-110 W/(m^2 K); R = 10.39 ohm is the bundle of 6-in-series x 8-in-parallel wires
# of resistivity 80.3e-8 ohm m (Table 1: 80-89e-8) and inside the rig's 10-13 ohm.
PAPER_CALIBRATION = Calibration(
    name="paper",
    h_W_per_m2K=108.8804799785006,
    resistance_ohm=10.390141822304304,
    output_gain_mm_per_K=0.9005526273084432,
    h2_state_weight=3.2746472760861676,
    note="solved so that the paper's weights give its printed gains (Section 6)",
)

#: Table 1 literally: C = L0 H / (Af - As), the configuration's h and R, the paper's weights.
TABLE1_CALIBRATION = Calibration(
    name="table1",
    h_W_per_m2K=None,
    resistance_ohm=None,
    output_gain_mm_per_K=None,
    h2_state_weight=PAPER_CALIBRATION.h2_state_weight,
    note="Table 1 taken literally (C = L0 H / (Af - As)), the configuration's h and R",
)

CALIBRATIONS = {"paper": PAPER_CALIBRATION, "table1": TABLE1_CALIBRATION}


def _readonly(a) -> np.ndarray:
    arr = np.array(a, dtype=np.float64 if np.isrealobj(a) else np.complex128, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ControllerDesign:
    """A discrete design ready for the runtime observer-based servo (Eq. 14-19).

    The runtime runs, every ``Ts_s``, the estimator of Eq. (16) with ``L``,
    ``xhat[n+1] = Ad xhat + Bd u + L (y[n+1] - Cd (Ad xhat + Bd u) - Dd u[n+1])``,
    and ``u = u_ss - K (xhat - x_ss)`` (Eq. 15, 19) with ``(x_ss, u_ss) = servo(y_d)``
    (Eq. 18); ``u`` is ``command**2`` (V^2), the bundle voltage is
    ``amplifier_gain * sqrt(u)`` limited to ``voltage_limit_V``.

    ``L`` is the filter-form gain for both methods, because Eq. (16) is a
    current (filter-form) estimator: for LQR the Kalman gain of Eq. (22), for H2
    the improved estimator of Eq. (28) (the same number when the noise weights
    are the same). ``L_predictor`` is the predictor-form gain of the same
    estimator (``Ad L`` here), the number the paper prints for its H2 design.

    Attributes
    ----------
    method : {"lqr", "h2"}
    calibration : str
    Ad, Bd, Cd, Dd : ndarray (2-D)
        The discrete design model, Eq. (14); ``x`` in K, ``u`` in V^2, ``y`` in mm.
    K : (r, p) ndarray
        State feedback, Eq. (20) or (26).
    L : (p, q) ndarray
        Estimator gain of Eq. (16) (filter form).
    L_predictor : (p, q) ndarray
        Predictor-form gain of the same estimator (not used by Eq. 16).
    T_prime_C : float
        ``T'`` of Eq. (42); the output offset is ``Cd T'`` (Eq. 40).
    Ts_s : float
        Sample period (s).
    x_ss_per_mm, u_ss_per_mm : ndarray (2-D)
        Eq. (18): ``x_ss = x_ss_per_mm @ y_d``, ``u_ss = u_ss_per_mm @ y_d``
        (K/mm, V^2/mm).
    amplifier_gain : float
        Bundle volts per command volt (``Ka``).
    voltage_limit_V : float
        Bundle voltage limit.
    controller_poles, estimator_poles : ndarray
        ``eig(Ad - Bd K)`` and ``eig((I - L Cd) Ad)``.
    h2_norm : float
        Closed-loop H2 norm from the weighted noises to the weighted outputs
        (Eq. 25), for LQR of the LQG loop with the same weights.
    weights : dict
        The weights used (names as in :class:`Calibration`).
    model : LinearModel
        The continuous design model (Eq. 37-40).
    """

    method: str
    calibration: str
    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    K: np.ndarray
    L: np.ndarray
    L_predictor: np.ndarray
    T_prime_C: float
    Ts_s: float
    x_ss_per_mm: np.ndarray
    u_ss_per_mm: np.ndarray
    amplifier_gain: float
    voltage_limit_V: float
    controller_poles: np.ndarray
    estimator_poles: np.ndarray
    h2_norm: float
    weights: dict
    model: object

    def servo(self, y_d_mm) -> tuple[np.ndarray, np.ndarray]:
        """``(x_ss, u_ss)`` for the design output ``y_d`` (mm), Eq. (18).

        ``y_d`` is the output of the design model (Eq. 41: the desired
        displacement plus ``Cd T'``). Returns ``x_ss`` (K, shape (p,)) and
        ``u_ss`` (V^2, shape (r,)).
        """
        yd = np.array(y_d_mm, dtype=np.float64).reshape(-1)
        q = self.x_ss_per_mm.shape[1]
        if yd.size != q or not np.all(np.isfinite(yd)):
            raise DesignError(f"servo: y_d_mm={y_d_mm!r} must be {q} finite value(s) in mm")
        return self.x_ss_per_mm @ yd, self.u_ss_per_mm @ yd

    @property
    def output_offset_mm(self) -> float:
        """``Cd T'`` (mm), Eq. (40): design output = displacement + this."""
        return float(self.Cd[0, 0] * self.T_prime_C)

    def to_dict(self) -> dict:
        """JSON-ready summary (``smabundle design --json``)."""

        def cplx(v):
            return [float(z.real) if abs(z.imag) < 1e-15 else [float(z.real), float(z.imag)] for z in v]

        return {
            "method": self.method,
            "calibration": self.calibration,
            "K": self.K.tolist(),
            "L": self.L.tolist(),
            "L_predictor": self.L_predictor.tolist(),
            "controller_poles": cplx(self.controller_poles),
            "estimator_poles": cplx(self.estimator_poles),
            "h2_norm": self.h2_norm,
            "x_ss_per_mm": self.x_ss_per_mm.tolist(),
            "u_ss_per_mm": self.u_ss_per_mm.tolist(),
            "Ad": self.Ad.tolist(),
            "Bd": self.Bd.tolist(),
            "Cd": self.Cd.tolist(),
            "Dd": self.Dd.tolist(),
            "Ts_s": self.Ts_s,
            "T_prime_C": self.T_prime_C,
            "amplifier_gain": self.amplifier_gain,
            "voltage_limit_V": self.voltage_limit_V,
            "weights": dict(self.weights),
            "model": {
                "h_W_per_m2K": self.model.heat_transfer_W_per_m2K,
                "resistance_ohm": self.model.resistance_ohm,
                "output_gain_mm_per_K": self.model.output_gain_mm_per_K,
                "specific_heat_J_per_kgK": self.model.specific_heat_J_per_kgK,
                "input_gain": self.model.input_gain,
                "A_per_s": float(self.model.A[0, 0]),
                "B_K_per_sV2": float(self.model.B[0, 0]),
            },
        }


# ------------------------------------------------------------------ building blocks


def resolve_calibration(calibration: str | Calibration) -> Calibration:
    """A :class:`Calibration` by name (``"paper"``, ``"table1"``) or as given."""
    if isinstance(calibration, Calibration):
        return calibration
    try:
        return CALIBRATIONS[calibration]
    except (KeyError, TypeError):
        raise DesignError(
            f"calibration={calibration!r} must be one of {', '.join(map(repr, CALIBRATIONS))}"
        ) from None


def discrete_model(calibration: str | Calibration = "paper", config: Config = PAPER):
    """The continuous and ZOH design models of a calibration at ``config.sim``'s period.

    Returns
    -------
    (LinearModel, DiscreteModel)
    """
    from ..linear import design_model, discretize

    cal = resolve_calibration(calibration)
    model = design_model(
        config, heat_capacity=cal.heat_capacity, output_gain_mm_per_K=cal.output_gain_mm_per_K,
        T_prime_C=cal.T_prime_C, h_W_per_m2K=cal.h_W_per_m2K, resistance_ohm=cal.resistance_ohm,
    )
    return model, discretize(model, config.sim.control_period_s)


def generalized_plant(Ad, Bd, Cd, Dd, cal: Calibration, *, state_weight: float | None = None) -> GeneralizedPlant:
    """The H2 plant of Eq. (24) for the bundle design (any dimension).

    ``w = [w_d; v]`` with ``B1 = [sqrt(W) I, 0]``, ``D21 = [0, sqrt(V) I]``;
    ``z = [sqrt(Q) y; sqrt(q_x) x; sqrt(R) u]`` on the deviation system of Eq. (19).
    ``state_weight=0`` gives the LQG problem of the LQR design.
    """
    Ad, Bd, Cd, Dd = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (Ad, Bd, Cd, Dd))
    n, r, q = Ad.shape[0], Bd.shape[1], Cd.shape[0]
    qx = cal.h2_state_weight if state_weight is None else state_weight
    sq, sr, sx = math.sqrt(cal.output_weight), math.sqrt(cal.input_weight), math.sqrt(qx)
    B1 = np.hstack([math.sqrt(cal.process_noise) * np.eye(n), np.zeros((n, q))])
    D21 = np.hstack([np.zeros((q, n)), math.sqrt(cal.measurement_noise) * np.eye(q)])
    C1 = np.vstack([sq * Cd, sx * np.eye(n), np.zeros((r, n))])
    D12 = np.vstack([sq * Dd, np.zeros((n, r)), sr * np.eye(r)])
    return GeneralizedPlant(A=Ad, B1=B1, B2=Bd, C1=C1, C2=Cd, D12=D12, D21=D21)


def _lqr_gains(dm, cal: Calibration):
    q, r = dm.Cd.shape[0], dm.Bd.shape[1]
    n = dm.Ad.shape[0]
    lq = dlqr_output(dm.Ad, dm.Bd, dm.Cd, dm.Dd, cal.output_weight * np.eye(q), cal.input_weight * np.eye(r))
    kf = kalman(dm.Ad, dm.Cd, cal.process_noise * np.eye(n), cal.measurement_noise * np.eye(q))
    return lq, kf


def controller_design(method: str, calibration: str | Calibration = "paper", config: Config = PAPER, *,
                      h2_estimator: str = "improved") -> ControllerDesign:
    """The LQR/Kalman or H2 design of a calibration, for the runtime servo.

    Parameters
    ----------
    method : {"lqr", "h2"}
    calibration : {"paper", "table1"} or Calibration
    config : Config
        Geometry, material, rig and the control period (``config.sim``).
    h2_estimator : {"improved", "predictor"}
        Which H2 gain goes into ``L`` (Eq. 16): the improved estimator of
        Eq. (28) (default, the optimal gain for Eq. 16), or the predictor-form
        gain the paper prints (1.109502), run in Eq. (16) as printed.

    Returns
    -------
    ControllerDesign

    Raises
    ------
    DesignError
        Unknown method or calibration, or a design that cannot be computed.

    Examples
    --------
    >>> d = controller_design("lqr", "paper")
    >>> round(float(d.K[0, 0]), 5), round(float(d.L[0, 0]), 6)
    (18.01356, 1.110429)
    """
    if method not in METHODS:
        raise DesignError(f"method={method!r} must be one of {', '.join(map(repr, METHODS))}")
    if h2_estimator not in ("improved", "predictor"):
        raise DesignError(f"h2_estimator={h2_estimator!r} must be 'improved' or 'predictor'")
    cal = resolve_calibration(calibration)
    model, dm = discrete_model(cal, config)
    n = dm.Ad.shape[0]
    weights = {
        "output_weight": cal.output_weight, "input_weight": cal.input_weight,
        "process_noise": cal.process_noise, "measurement_noise": cal.measurement_noise,
    }
    if method == "lqr":
        lq, kf = _lqr_gains(dm, cal)
        K, L, L_pred = lq.K, kf.L_filter, kf.L_predictor
        ctrl_poles = lq.poles
        # the LQG loop as an H2 problem with the same weights (no x' weight)
        plant = generalized_plant(dm.Ad, dm.Bd, dm.Cd, dm.Dd, cal, state_weight=0.0)
        norm = h2_norm(*closed_loop(plant, K, L, "improved"))
    else:
        plant = generalized_plant(dm.Ad, dm.Bd, dm.Cd, dm.Dd, cal)
        imp = h2(plant, estimator="improved")
        pre = h2(plant, estimator="predictor")
        K, L_pred = imp.K, pre.L
        L = imp.L if h2_estimator == "improved" else pre.L
        ctrl_poles = imp.controller_poles
        norm = h2_norm(*closed_loop(plant, K, L, "improved"))
        weights["h2_state_weight"] = cal.h2_state_weight
    est_poles = np.linalg.eigvals((np.eye(n) - L @ dm.Cd) @ dm.Ad)  # error of Eq. (16)
    Nx, Nu = servo_gains(dm.Ad, dm.Bd, dm.Cd, dm.Dd)  # Eq. (18)
    return ControllerDesign(
        method=method, calibration=cal.name, Ad=_readonly(dm.Ad), Bd=_readonly(dm.Bd),
        Cd=_readonly(dm.Cd), Dd=_readonly(dm.Dd), K=_readonly(K), L=_readonly(L),
        L_predictor=_readonly(L_pred), T_prime_C=float(model.T_prime_C), Ts_s=float(dm.Ts_s),
        x_ss_per_mm=_readonly(Nx), u_ss_per_mm=_readonly(Nu),
        amplifier_gain=float(config.rig.amplifier_gain), voltage_limit_V=float(config.rig.voltage_limit_V),
        controller_poles=_readonly(ctrl_poles), estimator_poles=_readonly(est_poles), h2_norm=float(norm),
        weights=weights, model=model,
    )


# ------------------------------------------------------------------ the derivation


def derive_paper_calibration(config: Config = PAPER, targets: dict = PUBLISHED_GAINS) -> Calibration:
    """Solve for ``h``, ``R``, ``C`` and the H2 ``x'`` weight that give the printed gains.

    Steps (each a :func:`scipy.optimize.brentq` root, xtol at round-off):

    1. ``Ad = L_H2 / L_LQR``: the printed H2 ``L`` is the predictor form
       ``Ad L_filter`` of the same Kalman estimator (``N = 0``), so the ratio is
       ``Ad = exp(-h Aa Ts / (rho c Vv))``; solve ``h``.
    2. ``C``: the filter gain of Eq. (22) with ``W = 50 000`` and ``V = 0.01``
       equals ``L_LQR``.
    3. ``R``: the LQR ``K`` of Eq. (20) (``Q = 50`` on ``y``, ``R = 0.1``) equals
       ``K_LQR``; of the two roots in ``Bd`` the one with ``R`` in the rig's
       10-13 ohm is kept (the other is ~290 ohm).
    4. the H2 weight ``q_x`` on ``x'`` so that the H2 ``K`` equals ``K_H2``.

    Parameters
    ----------
    config : Config
        Geometry, ``c``, ``Ka`` and the sample period; PAPER for the stored values.
    targets : dict
        ``{"lqr": {"K", "L"}, "h2": {"K", "L"}}``.

    Returns
    -------
    Calibration
        Named ``"paper"``.

    Raises
    ------
    DesignError
        A target that cannot be bracketed.
    """
    base = replace(PAPER_CALIBRATION, h_W_per_m2K=None, resistance_ohm=None, output_gain_mm_per_K=None)
    Kl, Ll = targets["lqr"]["K"], targets["lqr"]["L"]
    Kh, Lh = targets["h2"]["K"], targets["h2"]["L"]
    model0, dm0 = discrete_model(base, config)
    Ts = dm0.Ts_s
    # 1. h from Ad = exp(A Ts), A = -h Aa / (rho c Vv)
    Ad = Lh / Ll
    if not 0 < Ad < 1:
        raise DesignError(f"L_H2 / L_LQR = {Ad!r} must be in (0, 1) to be a stable Ad")
    h = -math.log(Ad) / Ts * model0.heat_capacity_J_per_K / config.surface_area_total_m2

    def with_(**kw):
        return replace(base, **kw)

    # 2. C from the Kalman filter gain (independent of B)
    def L_of(C):
        _, dm = discrete_model(with_(h_W_per_m2K=h, output_gain_mm_per_K=C), config)
        return float(_lqr_gains(dm, base)[1].L_filter[0, 0]) - Ll

    C = _root(L_of, 0.1, 10.0, "C (mm/K) for the LQR L")

    # 3. R from the LQR K
    def K_of(R):
        _, dm = discrete_model(with_(h_W_per_m2K=h, output_gain_mm_per_K=C, resistance_ohm=R), config)
        return float(_lqr_gains(dm, base)[0].K[0, 0]) - Kl

    R = _root(K_of, 5.0, 30.0, "R (ohm) for the LQR K")
    cal = with_(h_W_per_m2K=h, output_gain_mm_per_K=C, resistance_ohm=R)
    _, dm = discrete_model(cal, config)

    # 4. the H2 state weight from the H2 K
    def KH_of(qx):
        return float(h2(generalized_plant(dm.Ad, dm.Bd, dm.Cd, dm.Dd, cal, state_weight=qx)).K[0, 0]) - Kh

    qx = _root(KH_of, 0.0, 1000.0, "the H2 weight on x' for the H2 K")
    return replace(cal, name="paper", h2_state_weight=qx, note=PAPER_CALIBRATION.note)


def _root(f, lo, hi, what):
    flo, fhi = f(lo), f(hi)
    if flo * fhi > 0:
        raise DesignError(f"cannot bracket {what} in [{lo}, {hi}]: f = {flo:.3g}, {fhi:.3g}")
    return brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)


def _main() -> None:  # python -m smabundle.design.calibration
    cal = derive_paper_calibration()
    print("derived 'paper' calibration (store these in PAPER_CALIBRATION):")
    for k in ("h_W_per_m2K", "resistance_ohm", "output_gain_mm_per_K", "h2_state_weight"):
        print(f"    {k}={getattr(cal, k)!r},")
    for name in CALIBRATIONS:
        for method in METHODS:
            d = controller_design(method, name)
            print(f"{name:>7} {method:>4}: K = {d.K[0, 0]:.7g}  L = {d.L[0, 0]:.7g}  "
                  f"L_predictor = {d.L_predictor[0, 0]:.7g}  (published {PUBLISHED_GAINS[method]})")


if __name__ == "__main__":
    _main()
