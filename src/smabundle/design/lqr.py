"""Discrete-time LQR, Eq. (20)-(21): the state-weighted and the output-weighted forms."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import checks
from .riccati import checked_dare


@dataclass(frozen=True, eq=False)
class LqrDesign:
    """A discrete LQR design, ``u[n] = -K x[n]`` (Eq. 15).

    Attributes
    ----------
    K : (m, n) ndarray
        The state-feedback gain of Eq. (20).
    X : (n, n) ndarray
        The stabilizing DARE solution of Eq. (21); the optimal cost from ``x0``
        is ``x0' X x0``.
    poles : (n,) ndarray of complex
        Eigenvalues of ``A - B K``.
    residual : float
        Relative residual of the DARE.
    """

    K: np.ndarray
    X: np.ndarray
    poles: np.ndarray
    residual: float


def dlqr(A, B, Q, R, S=None) -> LqrDesign:
    """Discrete LQR minimizing ``sum x'Qx + 2 x'Su + u'Ru``, Eq. (20)-(21).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    Q : (n, n) array_like
        Symmetric positive semidefinite state weight.
    R : (m, m) array_like
        Symmetric positive definite input weight.
    S : (n, m) array_like, optional
        Cross weight; ``[[Q, S], [S', R]] >= 0``.

    Returns
    -------
    LqrDesign
        ``K = (B'XB + R)^-1 (B'XA + S')``, ``X``, the closed-loop poles.

    Raises
    ------
    DesignError
        See :func:`smabundle.design.dare`.

    Examples
    --------
    >>> d = dlqr([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(d.K[0, 0]), 6)   # X = golden ratio, K = X / (X + 1)
    0.618034
    """
    sol = checked_dare(A, B, Q, R, S, what="dlqr")
    return LqrDesign(K=sol.K, X=sol.X, poles=sol.poles, residual=sol.residual)


def dlqr_output(Ad, Bd, Cd, Dd, Q, R) -> LqrDesign:
    """Output-weighted discrete LQR, the form the paper uses (Eq. 20-21).

    Minimizes ``sum y'Qy + u'Ru`` with ``y = Cd x + Dd u``, i.e. the DARE with
    ``Q_K = Cd'Q Cd``, ``S = Cd'Q Dd``, ``R_K = Dd'Q Dd + R``.

    Parameters
    ----------
    Ad : (n, n) array_like
    Bd : (n, m) array_like
    Cd : (q, n) array_like
    Dd : (q, m) array_like
    Q : (q, q) array_like
        Symmetric positive semidefinite output weight.
    R : (m, m) array_like
        Symmetric positive definite input weight.

    Returns
    -------
    LqrDesign

    Raises
    ------
    DesignError
        Shapes, definiteness, stabilizability (see :func:`dlqr`).

    Examples
    --------
    >>> d = dlqr_output([[0.9]], [[0.1]], [[1.0]], [[0.0]], [[50.0]], [[0.1]])
    >>> bool(0 < d.poles[0].real < 0.9)
    True
    """
    Ad = checks.square("Ad", Ad)
    n = Ad.shape[0]
    Bd = checks.as_matrix("Bd", Bd, rows=n, rows_of=f"(rows to match Ad, {n} x {n})")
    m = Bd.shape[1]
    Cd = checks.as_matrix("Cd", Cd, cols=n, cols_of=f"(columns to match Ad, {n} x {n})")
    q = Cd.shape[0]
    Dd = checks.as_matrix("Dd", Dd, rows=q, cols=m, rows_of=f"to match Cd ({q} rows) and Bd ({m} columns)")
    Q = checks.as_matrix("Q", Q, rows=q, cols=q, rows_of=f"to match the {q} outputs of Cd")
    R = checks.as_matrix("R", R, rows=m, cols=m, rows_of=f"to match the {m} columns of Bd")
    Q = checks.positive_semidefinite("Q", Q)
    R = checks.positive_definite("R", R)
    QK = Cd.T @ Q @ Cd  # Eq. (21)
    SK = Cd.T @ Q @ Dd
    RK = Dd.T @ Q @ Dd + R
    return dlqr(Ad, Bd, QK, RK, SK)
