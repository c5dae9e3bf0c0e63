"""The servo steady state of Eq. (17)-(18).

    x_ss = Ad x_ss + Bd u_ss,   y_d = Cd x_ss + Dd u_ss
    [x_ss; u_ss] = [[Ad - I, Bd], [Cd, Dd]]^-1 [0; y_d]
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from . import checks

#: The servo matrix counts as singular above this condition number.
MAX_CONDITION = 1e12


def _matrices(Ad, Bd, Cd, Dd):
    Ad = checks.square("Ad", Ad)
    n = Ad.shape[0]
    Bd = checks.as_matrix("Bd", Bd, rows=n, rows_of=f"(rows to match Ad, {n} x {n})")
    r = Bd.shape[1]
    Cd = checks.as_matrix("Cd", Cd, cols=n, cols_of=f"(columns to match Ad, {n} x {n})")
    q = Cd.shape[0]
    Dd = checks.as_matrix("Dd", Dd, rows=q, cols=r, rows_of=f"to match Cd ({q} rows) and Bd ({r} columns)")
    if q != r:
        raise DesignError(
            f"servo: Eq. (18) needs as many inputs as outputs, got {r} inputs (Bd) and {q} outputs (Cd)"
        )
    M = np.block([[Ad - np.eye(n), Bd], [Cd, Dd]])
    cond = float(np.linalg.cond(M))
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        raise DesignError(
            f"servo: the system has no DC gain from u to y: [[Ad - I, Bd], [Cd, Dd]] is singular "
            f"(condition number {cond:.3g}, expected < {MAX_CONDITION:.0e})"
        )
    return M, n, q


def servo_gains(Ad, Bd, Cd, Dd) -> tuple[np.ndarray, np.ndarray]:
    """The feed-forward matrices of Eq. (18): ``x_ss = Nx y_d``, ``u_ss = Nu y_d``.

    Parameters
    ----------
    Ad, Bd, Cd, Dd : array_like
        The discrete model of Eq. (14), ``(n, n)``, ``(n, r)``, ``(q, n)``, ``(q, r)``
        with ``q = r``.

    Returns
    -------
    Nx : (n, q) ndarray
        State per unit of reference.
    Nu : (r, q) ndarray
        Input per unit of reference.

    Raises
    ------
    DesignError
        Shapes, ``q != r``, or the singular servo matrix (no DC gain to the output).
    """
    M, n, q = _matrices(Ad, Bd, Cd, Dd)
    rhs = np.vstack([np.zeros((n, q)), np.eye(q)])
    N = np.linalg.solve(M, rhs)  # Eq. (18)
    return N[:n], N[n:]


def servo(Ad, Bd, Cd, Dd, y_d) -> tuple[np.ndarray, np.ndarray]:
    """Steady state ``(x_ss, u_ss)`` that holds the output at ``y_d``, Eq. (18).

    Parameters
    ----------
    Ad, Bd, Cd, Dd : array_like
        The discrete model of Eq. (14); as many inputs as outputs.
    y_d : float or (q,) array_like
        The reference, in the output's units.

    Returns
    -------
    x_ss : (n,) ndarray
    u_ss : (r,) ndarray

    Raises
    ------
    DesignError
        Shapes, or a system with no DC gain to the output.

    Examples
    --------
    >>> x, u = servo([[0.9]], [[0.1]], [[2.0]], [[0.0]], 1.0)
    >>> float(x[0]), round(float(u[0]), 12)   # y = 2 x = 1; x = 0.9 x + 0.1 u
    (0.5, 0.5)
    """
    M, n, q = _matrices(Ad, Bd, Cd, Dd)
    yd = np.array(y_d, dtype=np.float64).reshape(-1)
    if yd.size != q or not np.all(np.isfinite(yd)):
        raise DesignError(f"servo: y_d={y_d!r} must be {q} finite value(s), one per output")
    sol = np.linalg.solve(M, np.concatenate([np.zeros(n), yd]))  # Eq. (18)
    return sol[:n], sol[n:]
