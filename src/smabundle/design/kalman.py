"""Steady-state discrete Kalman estimator, Eq. (22)-(23), in filter and predictor form.

The model is

    x[n+1] = A x[n] + B u[n] + G w[n],     y[n] = C x[n] + D u[n] + v[n]
    E[w w'] = W,  E[v v'] = V,  E[w v'] = N

and the prior error covariance ``P`` (the paper's ``X_L``) is the stabilizing
solution of the dual DARE, Eq. (23) with the cross term:

    A P A' - P - (A P C' + G N)(C P C' + V)^-1 (C P A' + N' G') + G W G' = 0

Two gains come from it (``Sigma = C P C' + V``, the innovation covariance):

* **filter** (current-estimator) form, Eq. (22): ``L_f = P C' Sigma^-1``, the
  measurement update ``xhat[n|n] = xbar[n] + L_f (y[n] - C xbar[n] - D u[n])``.
  This is the gain of the paper's Eq. (16), where ``xbar[n+1] = A xhat[n|n] + B u[n]``.
* **predictor** form: ``L_p = (A P C' + G N) Sigma^-1``, the one-step predictor
  ``xhat[n+1|n] = A xhat[n|n-1] + B u[n] + L_p (y[n] - C xhat[n|n-1] - D u[n])``.
  This is what python-control's ``dlqe`` returns (without the cross term).

They are related by ``L_p = A L_f + G N Sigma^-1``, so ``L_p = A L_f`` when
``N = 0``. With ``N != 0`` the optimal filter-form estimator also needs the
term ``G N Sigma^-1`` in its time update; Eq. (16) has no place for it, so the
Eq. (16) estimator with ``L_f`` is optimal only when ``N = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DesignError
from . import checks
from .riccati import solve_checked

FORMS = ("filter", "predictor")


@dataclass(frozen=True, eq=False)
class KalmanDesign:
    """A steady-state Kalman estimator.

    Attributes
    ----------
    L : (n, q) ndarray
        The gain of the requested ``form`` (``L_filter`` or ``L_predictor``).
    X : (n, n) ndarray
        The prior (one-step-prediction) error covariance ``P``, Eq. (23).
    poles : (n,) ndarray of complex
        Estimation-error poles of that form: ``eig((I - L_f C) A)`` for the
        filter (Eq. 16), ``eig(A - L_p C)`` for the predictor.
    form : str
        ``"filter"`` or ``"predictor"``.
    L_filter, L_predictor : (n, q) ndarray
        Both gains.
    X_posterior : (n, n) ndarray
        The filtered error covariance ``P - L_f Sigma L_f'``.
    innovation_cov : (q, q) ndarray
        ``Sigma = C P C' + V``.
    residual : float
        Relative residual of the DARE.
    """

    L: np.ndarray
    X: np.ndarray
    poles: np.ndarray
    form: str
    L_filter: np.ndarray
    L_predictor: np.ndarray
    X_posterior: np.ndarray
    innovation_cov: np.ndarray
    residual: float


def kalman(A, C, W, V, G=None, N=None, form: str = "filter") -> KalmanDesign:
    """Steady-state Kalman estimator gain, Eq. (22)-(23).

    Parameters
    ----------
    A : (n, n) array_like
    C : (q, n) array_like
    W : (g, g) array_like
        Process-noise covariance (symmetric, positive semidefinite).
    V : (q, q) array_like
        Measurement-noise covariance (symmetric, positive definite).
    G : (n, g) array_like, optional
        Process-noise input; the identity (``g = n``) if omitted.
    N : (g, q) array_like, optional
        Cross-covariance ``E[w v']``; zero if omitted. ``[[W, N], [N', V]]``
        must be positive semidefinite.
    form : {"filter", "predictor"}
        Which gain ``L`` holds (both are in the result).

    Returns
    -------
    KalmanDesign

    Raises
    ------
    DesignError
        Shapes, weights not symmetric or not (semi)definite, ``(A, C)`` not
        detectable (naming the mode), a unit-circle mode the process noise does
        not excite, an unknown ``form``.

    Examples
    --------
    >>> k = kalman([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(k.L[0, 0]), 6), round(float(k.L_predictor[0, 0]), 6)
    (0.618034, 0.618034)
    """
    if form not in FORMS:
        raise DesignError(f"form={form!r} must be one of {', '.join(map(repr, FORMS))}")
    A = checks.square("A", A)
    n = A.shape[0]
    C = checks.as_matrix("C", C, cols=n, cols_of=f"(columns to match A, {n} x {n})")
    q = C.shape[0]
    G = np.eye(n) if G is None else checks.as_matrix("G", G, rows=n, rows_of=f"(rows to match A, {n} x {n})")
    g = G.shape[1]
    W = checks.as_matrix("W", W, rows=g, cols=g, rows_of=f"to match the {g} columns of G")
    V = checks.as_matrix("V", V, rows=q, cols=q, rows_of=f"to match the {q} outputs of C")
    N = np.zeros((g, q)) if N is None else checks.as_matrix(
        "N", N, rows=g, cols=q, rows_of=f"({g} noise inputs x {q} outputs)")
    W = checks.symmetric("W", W)
    V = checks.positive_definite("V", V)
    if np.any(N):
        checks.positive_semidefinite("[[W, N], [N', V]]", np.block([[W, N], [N.T, V]]))
    else:
        checks.positive_semidefinite("W", W)
    checks.check_detectable(A, C)
    Qd = G @ W @ G.T
    Sd = G @ N
    # unit-circle condition (dual): A - Sd V^-1 C must have no unit-circle mode
    # that the effective process noise G (W - N V^-1 N') G' does not excite
    VinvC = np.linalg.solve(V, C)
    A_eff = A - Sd @ VinvC
    Q_eff = Qd - Sd @ np.linalg.solve(V, Sd.T)
    checks.check_no_unit_circle_modes(
        A_eff, 0.5 * (Q_eff + Q_eff.T), what="kalman: the process noise does not excite a unit-circle mode")
    sol = solve_checked(A.T, C.T, Qd, V, Sd, what="kalman")  # Eq. (23), dual form
    P = sol.X
    Sigma = C @ P @ C.T + V
    Sigma = 0.5 * (Sigma + Sigma.T)
    L_f = np.linalg.solve(Sigma, C @ P).T  # Eq. (22): P C' Sigma^-1 (Sigma and P symmetric)
    L_p = np.linalg.solve(Sigma, C @ P @ A.T + Sd.T).T  # = sol.K'
    P_post = P - L_f @ Sigma @ L_f.T
    P_post = 0.5 * (P_post + P_post.T)
    if form == "filter":
        L = L_f
        poles = np.linalg.eigvals((np.eye(n) - L_f @ C) @ A)  # error of Eq. (16)
        rho = float(np.max(np.abs(poles))) if poles.size else 0.0
        if rho >= 1.0:
            worst = poles[np.argmax(np.abs(poles))]
            raise DesignError(
                f"kalman: the filter form (Eq. 16) is not stable with this cross-covariance N: "
                f"pole {checks.fmt_eig(worst)} has |lambda| = {rho:.6g}, expected < 1; "
                f"use form='predictor'"
            )
    else:
        L = L_p
        poles = np.linalg.eigvals(A - L_p @ C)
    return KalmanDesign(L=L, X=P, poles=poles, form=form, L_filter=L_f, L_predictor=L_p,
                        X_posterior=P_post, innovation_cov=Sigma, residual=sol.residual)
