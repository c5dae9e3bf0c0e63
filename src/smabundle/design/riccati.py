"""The discrete algebraic Riccati equation of Eq. (21), (27) and (29).

    A' X A - X - (A' X B + S) (B' X B + R)^-1 (B' X A + S') + Q = 0

:func:`dare` returns the stabilizing solution: it checks the data
(shapes, symmetry, ``R > 0``, ``[[Q, S], [S', R]] >= 0``, (A, B) stabilizable,
no unit-circle mode hidden from the weight), solves with
:func:`scipy.linalg.solve_discrete_are`, refines with Newton (Hewer) steps if the
residual is not at round-off, and refuses a solution whose residual stays large
or whose closed loop ``A - B K`` is not strictly inside the unit circle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import DesignError
from . import checks

#: A solution is accepted when ``||res||_F <= RESIDUAL_RTOL * (||Q||_F + ||X||_F + ||A'XA||_F)``.
RESIDUAL_RTOL = 1e-9
#: Newton refinement is tried when the relative residual is above this.
REFINE_RTOL = 1e-13
#: The closed loop must satisfy ``max |eig(A - B K)| < 1 - STABILITY_MARGIN``.
STABILITY_MARGIN = 1e-10


@dataclass(frozen=True, eq=False)
class DareSolution:
    """The stabilizing solution of the DARE.

    Attributes
    ----------
    X : (n, n) ndarray
        The symmetric stabilizing solution.
    K : (m, n) ndarray
        ``(B' X B + R)^-1 (B' X A + S')``, the gain that stabilizes ``A - B K``.
    poles : (n,) ndarray of complex
        The eigenvalues of ``A - B K``, all strictly inside the unit circle.
    residual : float
        The relative residual ``||res||_F / (||Q||_F + ||X||_F + ||A'XA||_F)``.
    """

    X: np.ndarray
    K: np.ndarray
    poles: np.ndarray
    residual: float


def _gain(A, B, R, S, X):
    # K = (B'XB + R)^-1 (B'XA + S'), by a solve, not an inverse
    return np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)


def _residual(A, B, Q, R, S, X):
    K = _gain(A, B, R, S, X)
    AXA = A.T @ X @ A
    res = AXA - X - (A.T @ X @ B + S) @ K + Q
    scale = np.linalg.norm(Q) + np.linalg.norm(X) + np.linalg.norm(AXA)
    return float(np.linalg.norm(res) / max(scale, np.finfo(float).tiny)), K


def _newton_step(A, B, Q, R, S, K):
    """One Hewer step: X solves (A - BK)' X (A - BK) - X + [I; -K]' W [I; -K] = 0."""
    Acl = A - B @ K
    Qcl = Q - S @ K - K.T @ S.T + K.T @ R @ K
    X = scipy.linalg.solve_discrete_lyapunov(Acl.T, 0.5 * (Qcl + Qcl.T))
    return 0.5 * (X + X.T)


def solve_checked(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, S: np.ndarray,
                  *, what: str = "the DARE") -> DareSolution:
    """Solve the DARE for already validated data and check the result.

    Use :func:`dare` unless the data has been checked by the caller (the Kalman
    and H2 designs do so in their own words).
    """
    try:
        X = scipy.linalg.solve_discrete_are(A, B, Q, R, s=S, balanced=True)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise DesignError(f"{what} has no stabilizing solution: {exc}") from None
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        raise DesignError(f"{what} has no finite stabilizing solution")
    res, K = _residual(A, B, Q, R, S, X)
    for _ in range(8):  # Newton (Hewer) refinement: quadratic convergence from a stabilizing K
        if res <= REFINE_RTOL:
            break
        if np.max(np.abs(np.linalg.eigvals(A - B @ K))) >= 1.0:
            break
        try:
            X_new = _newton_step(A, B, Q, R, S, K)
        except (np.linalg.LinAlgError, ValueError):
            break
        res_new, K_new = _residual(A, B, Q, R, S, X_new)
        if not res_new < res:
            break
        X, K, res = X_new, K_new, res_new
    if res > RESIDUAL_RTOL:
        raise DesignError(
            f"{what}: the Riccati solution has relative residual {res:.3g}, expected <= {RESIDUAL_RTOL:g}"
        )
    poles = np.linalg.eigvals(A - B @ K)
    rho = float(np.max(np.abs(poles))) if poles.size else 0.0
    if rho >= 1.0 - STABILITY_MARGIN:
        worst = poles[np.argmax(np.abs(poles))]
        raise DesignError(
            f"{what}: the Riccati solution does not stabilize: closed-loop pole "
            f"{checks.fmt_eig(worst)} has |lambda| = {rho:.12g}, expected < 1"
        )
    return DareSolution(X=X, K=K, poles=poles, residual=res)


def check_weights(Q: np.ndarray, R: np.ndarray, S: np.ndarray, *, q_name="Q", r_name="R",
                  s_name="S") -> tuple[np.ndarray, np.ndarray]:
    """Symmetrize ``Q`` and ``R``; require ``R > 0`` and ``[[Q, S], [S', R]] >= 0``."""
    Q = checks.symmetric(q_name, Q)
    R = checks.positive_definite(r_name, R)
    if np.any(S):
        W = np.block([[Q, S], [S.T, R]])
        checks.positive_semidefinite(f"[[{q_name}, {s_name}], [{s_name}', {r_name}]]", W)
    else:
        checks.positive_semidefinite(q_name, Q)
    return Q, R


def check_unit_circle(A, B, Q, R, S, *, what: str) -> None:
    """No unit-circle mode of ``A - B R^-1 S'`` may be unobservable from ``Q - S R^-1 S'``."""
    RinvSt = np.linalg.solve(R, S.T)
    A_eff = A - B @ RinvSt
    Q_eff = Q - S @ RinvSt
    checks.check_no_unit_circle_modes(A_eff.T, 0.5 * (Q_eff + Q_eff.T), what=what)


def dare(A, B, Q, R, S=None) -> DareSolution:
    """Stabilizing solution of the discrete algebraic Riccati equation, Eq. (21).

    ``A' X A - X - (A' X B + S)(B' X B + R)^-1 (B' X A + S') + Q = 0``

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    Q : (n, n) array_like
        Symmetric state weight.
    R : (m, m) array_like
        Symmetric positive definite input weight.
    S : (n, m) array_like, optional
        Cross weight (zero if omitted); ``[[Q, S], [S', R]]`` must be positive
        semidefinite.

    Returns
    -------
    DareSolution
        ``X``, the gain ``K = (B'XB + R)^-1 (B'XA + S')``, the poles of
        ``A - B K`` and the relative residual.

    Raises
    ------
    DesignError
        Shapes that do not fit, weights not symmetric or not (semi)definite
        (with the smallest eigenvalue), ``(A, B)`` not stabilizable (with the
        mode), a unit-circle mode unseen by the weight, or a solution whose
        residual is not small or that does not stabilize.

    Notes
    -----
    Detectability of ``(A, Q)`` is not required: an unstable mode the weight does
    not see is still stabilized (mirrored into the unit circle), and ``X`` is
    then only semidefinite.

    Examples
    --------
    >>> sol = dare([[1.1]], [[1.0]], [[1.0]], [[1.0]])
    >>> bool(abs(sol.poles[0]) < 1)
    True
    """
    return checked_dare(A, B, Q, R, S, what="dare")


def checked_dare(A, B, Q, R, S=None, *, what: str) -> DareSolution:
    """:func:`dare` with every input check, errors labelled ``what`` (e.g. ``"dlqr"``)."""
    A = checks.square("A", A)
    n = A.shape[0]
    B = checks.as_matrix("B", B, rows=n, rows_of=f"(rows to match A, {n} x {n})")
    m = B.shape[1]
    Q = checks.as_matrix("Q", Q, rows=n, cols=n, rows_of=f"to match A ({n} x {n})")
    R = checks.as_matrix("R", R, rows=m, cols=m, rows_of=f"to match the {m} columns of B")
    S = np.zeros((n, m)) if S is None else checks.as_matrix(
        "S", S, rows=n, cols=m, rows_of=f"to match B ({n} x {m})")
    Q, R = check_weights(Q, R, S)
    checks.check_stabilizable(A, B)
    check_unit_circle(A, B, Q, R, S, what=what)
    return solve_checked(A, B, Q, R, S, what=what)
