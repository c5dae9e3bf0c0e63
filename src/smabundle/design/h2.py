"""Discrete-time H2 optimal control, Eq. (24)-(29), with the paper's improved estimator.

The generalized plant of Eq. (24), ``w`` the (weighted) disturbances and noises,
``z`` the performance output, ``y`` the measurement, ``u`` the control:

    x[n+1] = A x + B1 w + B2 u
    z[n]   = C1 x + D11 w + D12 u
    y[n]   = C2 x + D21 w + D22 u

The controller is observer-based, ``u[n] = -K xhat[n]`` (Eq. 15), with ``K`` from
the DARE of Eq. (26)-(27). Three estimators are offered:

``"improved"`` (the paper's, Eq. 28-29)
    The Kalman predictor of ``x[n+1]`` built on the measurement
    ``y[n+1] = C2 A x[n] + (C2 B1 + D21) w + ...``: DARE with ``A_L = A'``,
    ``B_L = (C2 A)'``, ``Q_L = B1 B1'``, ``R_L = (C2 B1 + D21)(C2 B1 + D21)'``,
    ``S_L = B1 (C2 B1 + D21)'``, and
    ``L = (A X_L (C2 A)' + S_L)((C2 A) X_L (C2 A)' + R_L)^-1``. It runs as
    Eq. (16), ``xhat[n+1] = A xhat + B2 u + L (y[n+1] - C2 (A xhat + B2 u) - D22 u[n+1])``.
``"current"``
    The standard Kalman filter (current estimator, Eq. 22-23) for process noise
    ``B1 w`` and measurement noise ``D21 w`` (``W = I``, ``G = B1``, ``V = D21 D21'``,
    ``N = D21'``), filter gain, also run as Eq. (16). For the standard problem
    (``B1 D21' = 0``) it equals ``"improved"``: both are the optimal Eq. (16) gain.
``"predictor"``
    The regular H2 estimator (a strictly proper controller),
    ``xhat[n+1] = A xhat + B2 u + L (y[n] - C2 xhat - D22 u)`` with the
    predictor gain ``L = (A P C2' + B1 D21')(C2 P C2' + D21 D21')^-1``.

``norm`` is the H2 norm from ``w`` to ``z`` of the closed loop that the chosen
estimator actually forms (Eq. 25); see :func:`closed_loop`.

python-control's ``h2syn`` handles continuous time only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..errors import DesignError
from . import checks
from .kalman import kalman
from .riccati import check_unit_circle, solve_checked

ESTIMATORS = ("improved", "current", "predictor")


def h2_norm(A, B, C, D=None) -> float:
    """H2 norm of the stable discrete system ``(A, B, C, D)`` by its Gramian, Eq. (25).

    ``||G||_2^2 = trace(D'D + B' Lo B)`` with the observability Gramian
    ``A' Lo A - Lo + C'C = 0``; equal to ``trace(DD' + C Lc C')`` and to the sum of
    the squared impulse-response entries ``D, CB, CAB, ...``.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    C : (p, n) array_like
    D : (p, m) array_like, optional
        Zero if omitted.

    Returns
    -------
    float
        The norm (units of the output per unit of the input, per sqrt(sample)).

    Raises
    ------
    DesignError
        Shapes that do not fit, or ``A`` not Schur stable (the norm is infinite).

    Examples
    --------
    >>> round(h2_norm([[0.5]], [[1.0]], [[1.0]]), 6)   # sqrt(1 / (1 - 0.25))
    1.154701
    """
    A = checks.square("A", A)
    n = A.shape[0]
    B = checks.as_matrix("B", B, rows=n, rows_of=f"(rows to match A, {n} x {n})")
    C = checks.as_matrix("C", C, cols=n, cols_of=f"(columns to match A, {n} x {n})")
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else checks.as_matrix(
        "D", D, rows=C.shape[0], cols=B.shape[1], rows_of=f"to match C ({C.shape[0]} rows) and B ({B.shape[1]} columns)")
    if n:
        poles = np.linalg.eigvals(A)
        rho = float(np.max(np.abs(poles)))
        if rho >= 1.0:
            worst = poles[np.argmax(np.abs(poles))]
            raise DesignError(
                f"h2_norm: the system is not stable (pole {checks.fmt_eig(worst)}, |lambda| = "
                f"{rho:.6g}, expected < 1), so its H2 norm is infinite"
            )
        Lo = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)  # Eq. (25)
        Lo = 0.5 * (Lo + Lo.T)
        val = float(np.trace(D.T @ D + B.T @ Lo @ B))
    else:
        val = float(np.trace(D.T @ D))
    return float(np.sqrt(max(val, 0.0)))


def _opt(name, value, rows, cols):
    if value is None:
        return np.zeros((rows, cols))
    return checks.as_matrix(name, value, rows=rows, cols=cols,
                            rows_of=f"(expected {rows} x {cols} from the other matrices)")


@dataclass(frozen=True, eq=False)
class GeneralizedPlant:
    """The discrete generalized plant of Eq. (24).

    Parameters
    ----------
    A : (n, n) array_like
    B1 : (n, m1) array_like
        Disturbance input (``w``: weighted input disturbance and output noise).
    B2 : (n, m2) array_like
        Control input.
    C1 : (p1, n) array_like
        Performance output ``z``.
    C2 : (p2, n) array_like
        Measurement ``y``.
    D11, D12, D21, D22 : array_like, optional
        Feedthroughs (zero if omitted); ``D12`` must have full column rank and,
        for the estimators, ``D21`` (or ``C2 B1 + D21``) full row rank.

    Raises
    ------
    DesignError
        A matrix of the wrong shape.
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray | None = None
    D12: np.ndarray | None = None
    D21: np.ndarray | None = None
    D22: np.ndarray | None = None
    dims: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        A = checks.square("A", self.A)
        n = A.shape[0]
        B1 = checks.as_matrix("B1", self.B1, rows=n, rows_of=f"(rows to match A, {n} x {n})")
        B2 = checks.as_matrix("B2", self.B2, rows=n, rows_of=f"(rows to match A, {n} x {n})")
        C1 = checks.as_matrix("C1", self.C1, cols=n, cols_of=f"(columns to match A, {n} x {n})")
        C2 = checks.as_matrix("C2", self.C2, cols=n, cols_of=f"(columns to match A, {n} x {n})")
        m1, m2, p1, p2 = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
        values = dict(A=A, B1=B1, B2=B2, C1=C1, C2=C2,
                      D11=_opt("D11", self.D11, p1, m1), D12=_opt("D12", self.D12, p1, m2),
                      D21=_opt("D21", self.D21, p2, m1), D22=_opt("D22", self.D22, p2, m2))
        for k, v in values.items():
            v.setflags(write=False)
            object.__setattr__(self, k, v)
        object.__setattr__(self, "dims", (n, m1, m2, p1, p2))


@dataclass(frozen=True, eq=False)
class H2Design:
    """An observer-based H2 design.

    Attributes
    ----------
    K : (m2, n) ndarray
        State-feedback gain, Eq. (26).
    L : (n, p2) ndarray
        Estimator gain of ``estimator`` (Eq. 28 for ``"improved"``).
    Xc : (n, n) ndarray
        Control DARE solution, Eq. (27).
    Xf : (n, n) ndarray
        Estimator DARE solution (Eq. 29 for ``"improved"``; the prior covariance
        ``P`` for ``"current"`` and ``"predictor"``).
    norm : float
        Closed-loop H2 norm from ``w`` to ``z``, Eq. (25).
    estimator : str
    controller_poles : ndarray
        ``eig(A - B2 K)``.
    estimator_poles : ndarray
        Estimation-error poles: ``eig((I - L C2) A)`` (Eq. 16 forms) or ``eig(A - L C2)``.
    closed_loop : tuple of ndarray
        ``(Acl, Bcl, Ccl, Dcl)`` from ``w`` to ``z`` (see :func:`closed_loop`).
    """

    K: np.ndarray
    L: np.ndarray
    Xc: np.ndarray
    Xf: np.ndarray
    norm: float
    estimator: str
    controller_poles: np.ndarray
    estimator_poles: np.ndarray
    closed_loop: tuple


def closed_loop(plant: GeneralizedPlant, K, L, estimator: str = "improved") -> tuple:
    """The closed loop from ``w`` to ``z`` of plant, ``u = -K xhat`` and the estimator.

    For the Eq. (16) estimators (``"improved"``, ``"current"``) the estimate at
    ``n`` uses ``y[n]``, which carries ``D21 w[n]``; with the state
    ``(x, eps)``, ``eps[n] = x[n] - xhat[n] + L D21 w[n]``:

        x[n+1]   = (A - B2 K) x + B2 K eps + (B1 - B2 K L D21) w
        eps[n+1] = (I - L C2) A eps + (I - L C2)(B1 - A L D21) w
        z        = (C1 - D12 K) x + D12 K eps + (D11 - D12 K L D21) w

    For ``"predictor"``, with ``e = x - xhat``:

        x[n+1] = (A - B2 K) x + B2 K e + B1 w
        e[n+1] = (A - L C2) e + (B1 - L D21) w
        z      = (C1 - D12 K) x + D12 K e + D11 w

    ``D22`` cancels in both (the estimator subtracts ``D22 u``).

    Returns
    -------
    (Acl, Bcl, Ccl, Dcl) : tuple of ndarray
    """
    if estimator not in ESTIMATORS:
        raise DesignError(f"estimator={estimator!r} must be one of {', '.join(map(repr, ESTIMATORS))}")
    n, m1, m2, p1, p2 = plant.dims
    K = checks.as_matrix("K", K, rows=m2, cols=n, rows_of=f"({m2} inputs x {n} states)")
    L = checks.as_matrix("L", L, rows=n, cols=p2, rows_of=f"({n} states x {p2} measurements)")
    A, B1, B2, C1, C2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2
    D11, D12, D21 = plant.D11, plant.D12, plant.D21
    Z = np.zeros((n, n))
    if estimator == "predictor":
        Acl = np.block([[A - B2 @ K, B2 @ K], [Z, A - L @ C2]])
        Bcl = np.vstack([B1, B1 - L @ D21])
        Ccl = np.hstack([C1 - D12 @ K, D12 @ K])
        Dcl = D11.copy()
    else:
        ILC = np.eye(n) - L @ C2
        Acl = np.block([[A - B2 @ K, B2 @ K], [Z, ILC @ A]])
        Bcl = np.vstack([B1 - B2 @ K @ L @ D21, ILC @ (B1 - A @ L @ D21)])
        Ccl = np.hstack([C1 - D12 @ K, D12 @ K])
        Dcl = D11 - D12 @ K @ L @ D21
    return Acl, Bcl, Ccl, Dcl


def h2(plant: GeneralizedPlant, estimator: str = "improved") -> H2Design:
    """Observer-based discrete H2 optimal design, Eq. (24)-(29).

    Parameters
    ----------
    plant : GeneralizedPlant
        Eq. (24).
    estimator : {"improved", "current", "predictor"}
        The paper's improved estimator (Eq. 28-29), the standard current
        estimator, or the regular predictor (see the module docstring).

    Returns
    -------
    H2Design

    Raises
    ------
    DesignError
        ``D12'D12`` (or the estimator's noise covariance) not positive definite,
        ``(A, B2)`` not stabilizable, ``(A, C2)`` not detectable (naming the
        mode), a unit-circle mode unseen by ``C1`` or not excited by ``B1``, a
        Riccati solution that does not stabilize, or an unknown estimator.

    Examples
    --------
    >>> P = GeneralizedPlant(A=[[0.9]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                      C2=[[1.0]], D12=[[0.0], [1.0]], D21=[[0.0, 1.0]])
    >>> d = h2(P)
    >>> bool(d.norm > 0 and abs(d.controller_poles[0]) < 1)
    True
    """
    if not isinstance(plant, GeneralizedPlant):
        raise DesignError(f"plant must be a GeneralizedPlant, got {type(plant).__name__}")
    if estimator not in ESTIMATORS:
        raise DesignError(f"estimator={estimator!r} must be one of {', '.join(map(repr, ESTIMATORS))}")
    A, B1, B2, C1, C2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2
    D12, D21 = plant.D12, plant.D21
    n = A.shape[0]

    # ---- state feedback, Eq. (26)-(27)
    RK = checks.positive_definite("D12'D12", D12.T @ D12)
    QK = C1.T @ C1
    QK = 0.5 * (QK + QK.T)
    SK = C1.T @ D12
    checks.check_stabilizable(A, B2, b_name="B2")
    check_unit_circle(A, B2, QK, RK, SK, what="h2 (control): C1")
    ctrl = solve_checked(A, B2, QK, RK, SK, what="h2 (control, Eq. 27)")
    K = ctrl.K

    # ---- estimator
    checks.check_detectable(A, C2, c_name="C2")
    if estimator == "improved":
        CA = C2 @ A
        E = C2 @ B1 + D21
        RL = checks.positive_definite("(C2 B1 + D21)(C2 B1 + D21)'", E @ E.T)
        QL = B1 @ B1.T
        SL = B1 @ E.T
        check_unit_circle(A.T, CA.T, 0.5 * (QL + QL.T), RL, SL,
                          what="h2 (improved estimator): B1 does not excite a unit-circle mode")
        est = solve_checked(A.T, CA.T, 0.5 * (QL + QL.T), RL, SL, what="h2 (improved estimator, Eq. 29)")
        Xf = est.X
        # Eq. (28): L = (A X (C2 A)' + B1 (C2 B1 + D21)') ((C2 A) X (C2 A)' + R_L)^-1
        L = np.linalg.solve(CA @ Xf @ CA.T + RL, CA @ Xf @ A.T + SL.T).T
        est_poles = np.linalg.eigvals((np.eye(n) - L @ C2) @ A)
    else:
        checks.positive_definite("D21 D21'", D21 @ D21.T)
        kd = kalman(A, C2, np.eye(B1.shape[1]), D21 @ D21.T, G=B1, N=D21.T,
                    form="filter" if estimator == "current" else "predictor")
        Xf, L, est_poles = kd.X, kd.L, kd.poles
    rho = float(np.max(np.abs(est_poles))) if est_poles.size else 0.0
    if rho >= 1.0:
        worst = est_poles[np.argmax(np.abs(est_poles))]
        raise DesignError(
            f"h2 ({estimator} estimator): the estimator does not stabilize: pole "
            f"{checks.fmt_eig(worst)} has |lambda| = {rho:.6g}, expected < 1"
        )
    cl = closed_loop(plant, K, L, estimator)
    norm = h2_norm(*cl)
    return H2Design(K=K, L=L, Xc=ctrl.X, Xf=Xf, norm=norm, estimator=estimator,
                    controller_poles=ctrl.poles, estimator_poles=est_poles, closed_loop=cl)
