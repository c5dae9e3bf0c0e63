"""Validation shared by the design functions: shapes, symmetry, definiteness, PBH tests.

Every check raises :class:`~smabundle.errors.DesignError` with one line that says
what was expected and what was found (the shape, the asymmetry, the smallest
eigenvalue, the offending mode).
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError

#: Relative tolerance of the symmetry test, ``max|M - M'| <= SYM_RTOL * max(1, max|M|)``.
SYM_RTOL = 1e-9
#: Semidefiniteness: eigenvalues down to ``-DEF_RTOL * max(1, ||M||_2) * n`` count as zero.
DEF_RTOL = 1e-12
#: Definiteness: the smallest eigenvalue must exceed ``PD_RTOL * max(1, ||M||_2)`` (100 eps).
PD_RTOL = 100 * float(np.finfo(float).eps)
#: Relative tolerance of the PBH rank test (smallest singular value against ``max(1, ||[A B]||_2)``).
PBH_RTOL = 1e-9
#: A mode counts as "on the unit circle" when ``| |lambda| - 1 | <= UNIT_CIRCLE_TOL``.
UNIT_CIRCLE_TOL = 1e-9


def as_matrix(name: str, value, *, rows: int | None = None, cols: int | None = None,
              rows_of: str = "", cols_of: str = "") -> np.ndarray:
    """``value`` as a finite 2-D float64 array, with its shape checked.

    A scalar is taken as a 1 x 1 matrix; a 1-D array is refused because it does
    not say whether it is a row or a column.

    Parameters
    ----------
    name : str
        The matrix's name in messages (``"B"``).
    value : array_like
        The matrix.
    rows, cols : int, optional
        The expected number of rows / columns.
    rows_of, cols_of : str
        Why that number is expected (``"to match A (3 x 3)"``), for the message.

    Raises
    ------
    DesignError
        Not numeric, not 2-D, not finite, or of the wrong shape.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise DesignError(f"{name} must be a numeric matrix, got {value!r}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise DesignError(f"{name} must be a 2-D matrix, got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DesignError(f"{name} must be finite, got {arr.tolist()}")
    r, c = arr.shape
    want_r = "*" if rows is None else str(rows)
    want_c = "*" if cols is None else str(cols)
    why = " ".join(s for s in (rows_of, cols_of) if s)
    if (rows is not None and r != rows) or (cols is not None and c != cols):
        raise DesignError(
            f"{name} has shape ({r}, {c}), expected ({want_r}, {want_c})" + (f" {why}" if why else "")
        )
    return arr


def square(name: str, value) -> np.ndarray:
    """``value`` as a square finite matrix (see :func:`as_matrix`)."""
    arr = as_matrix(name, value)
    if arr.shape[0] != arr.shape[1]:
        raise DesignError(f"{name} must be square, got shape {arr.shape}")
    return arr


def symmetric(name: str, M: np.ndarray) -> np.ndarray:
    """Check ``M`` is symmetric (to :data:`SYM_RTOL`) and return its symmetric part."""
    scale = max(1.0, float(np.max(np.abs(M)))) if M.size else 1.0
    asym = float(np.max(np.abs(M - M.T))) if M.size else 0.0
    if asym > SYM_RTOL * scale:
        raise DesignError(
            f"{name} must be symmetric, found max |{name} - {name}'| = {asym:.3g} "
            f"(largest entry {scale:.3g})"
        )
    return 0.5 * (M + M.T)


def smallest_eigenvalue(M: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric matrix ``M``."""
    return float(np.linalg.eigvalsh(M)[0]) if M.size else 0.0


def positive_semidefinite(name: str, M: np.ndarray) -> np.ndarray:
    """Check the symmetric ``M`` is positive semidefinite; return it symmetrized."""
    M = symmetric(name, M)
    lam = smallest_eigenvalue(M)
    scale = max(1.0, float(np.linalg.norm(M, 2))) if M.size else 1.0
    if lam < -DEF_RTOL * scale * max(1, M.shape[0]):
        raise DesignError(
            f"{name} must be positive semidefinite, found smallest eigenvalue {lam:.6g}"
        )
    return M


def positive_definite(name: str, M: np.ndarray) -> np.ndarray:
    """Check the symmetric ``M`` is positive definite; return it symmetrized."""
    M = symmetric(name, M)
    lam = smallest_eigenvalue(M)
    scale = max(1.0, float(np.linalg.norm(M, 2))) if M.size else 1.0
    if lam <= PD_RTOL * scale:
        raise DesignError(f"{name} must be positive definite, found smallest eigenvalue {lam:.6g}")
    return M


def _fmt(lam: complex) -> str:
    lam = complex(lam)
    if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
        return f"{lam.real:.6g}"
    return f"{lam.real:.6g}{lam.imag:+.6g}j"


def uncontrollable_modes(A: np.ndarray, B: np.ndarray, *, region: str = "unstable") -> list[complex]:
    """Eigenvalues of ``A`` that ``B`` cannot move, by the PBH rank test.

    ``lambda`` is uncontrollable when ``[A - lambda I, B]`` loses row rank, i.e.
    its smallest singular value is below ``PBH_RTOL * max(1, ||[A B]||_2)``.

    Parameters
    ----------
    A : (n, n) ndarray
    B : (n, m) ndarray
    region : {"unstable", "unit_circle", "all"}
        Which eigenvalues to test: ``|lambda| >= 1`` (stabilizability),
        ``|lambda| = 1`` (the DARE's unit-circle condition) or all
        (controllability).

    Returns
    -------
    list of complex
        The uncontrollable eigenvalues in the region (empty: none).
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.hstack([A, B]), 2)))
    found: list[complex] = []
    for lam in np.linalg.eigvals(A):
        mag = abs(lam)
        if region == "unstable" and mag < 1.0 - UNIT_CIRCLE_TOL:
            continue
        if region == "unit_circle" and abs(mag - 1.0) > UNIT_CIRCLE_TOL:
            continue
        M = np.hstack([A - lam * np.eye(n), B.astype(complex)])
        smin = float(np.linalg.svd(M, compute_uv=False)[-1])
        if smin <= PBH_RTOL * scale:
            found.append(complex(lam))
    return found


def check_stabilizable(A: np.ndarray, B: np.ndarray, *, a_name: str = "A", b_name: str = "B") -> None:
    """Refuse ``(A, B)`` with an uncontrollable mode on or outside the unit circle.

    Raises
    ------
    DesignError
        Naming the first such eigenvalue and its magnitude.
    """
    bad = uncontrollable_modes(A, B, region="unstable")
    if bad:
        lam = bad[0]
        raise DesignError(
            f"({a_name}, {b_name}) is not stabilizable: the mode lambda = {_fmt(lam)} "
            f"(|lambda| = {abs(lam):.6g} >= 1) is uncontrollable (PBH rank test), "
            f"expected every mode with |lambda| >= 1 to be controllable"
        )


def check_detectable(A: np.ndarray, C: np.ndarray, *, a_name: str = "A", c_name: str = "C") -> None:
    """Refuse ``(A, C)`` with an unobservable mode on or outside the unit circle (PBH, dual)."""
    bad = uncontrollable_modes(A.T, C.T, region="unstable")
    if bad:
        lam = bad[0]
        raise DesignError(
            f"({a_name}, {c_name}) is not detectable: the mode lambda = {_fmt(lam)} "
            f"(|lambda| = {abs(lam):.6g} >= 1) is unobservable (PBH rank test), "
            f"expected every mode with |lambda| >= 1 to be observable"
        )


def check_no_unit_circle_modes(A: np.ndarray, B: np.ndarray, *, what: str) -> None:
    """Refuse a mode of ``A`` on the unit circle that ``B`` cannot reach.

    For the DARE this is the condition on the state weight: the stabilizing
    solution exists only if no unit-circle mode is unobservable from the
    (effective) state weight.
    """
    bad = uncontrollable_modes(A, B, region="unit_circle")
    if bad:
        lam = bad[0]
        raise DesignError(
            f"{what}: the mode lambda = {_fmt(lam)} on the unit circle is not seen by the "
            f"weight (PBH rank test), so no stabilizing Riccati solution exists"
        )


def fmt_eig(lam: complex) -> str:
    """An eigenvalue as short text (real when its imaginary part vanishes)."""
    return _fmt(lam)
