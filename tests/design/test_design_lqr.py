"""dare / dlqr / dlqr_output against scipy and python-control, and the LQR cost identity."""

import control
import numpy as np
import pytest
import scipy.linalg
from _design_random import random_system, random_weights

from smabundle.design import dare, dlqr, dlqr_output


def test_dare_matches_scipy_with_cross_term(case):
    seed, n, m = case
    A, B, _, rng = random_system(seed, n, m)
    Q, R, S = random_weights(rng, n, m)
    sol = dare(A, B, Q, R, S)
    X_ref = scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)
    np.testing.assert_allclose(sol.X, X_ref, rtol=1e-8, atol=1e-10 * np.abs(X_ref).max())
    assert sol.residual < 1e-10
    assert np.max(np.abs(sol.poles)) < 1
    # the returned gain is the one of Eq. (20)
    K_ref = np.linalg.solve(B.T @ X_ref @ B + R, B.T @ X_ref @ A + S.T)
    np.testing.assert_allclose(sol.K, K_ref, rtol=1e-7, atol=1e-9)


def test_dlqr_matches_python_control_with_cross_term(case):
    seed, n, m = case
    A, B, _, rng = random_system(seed, n, m)
    Q, R, S = random_weights(rng, n, m)
    d = dlqr(A, B, Q, R, S)
    K, X, E = control.dlqr(A, B, Q, R, S)
    np.testing.assert_allclose(d.K, K, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(d.X, X, rtol=1e-7, atol=1e-9 * np.abs(X).max())
    np.testing.assert_allclose(np.sort_complex(d.poles), np.sort_complex(E), rtol=1e-7, atol=1e-9)


def test_lqr_cost_identity(case):
    """Simulated infinite-horizon cost from x0 equals x0' X x0 (Eq. 20-21)."""
    seed, n, m = case
    A, B, _, rng = random_system(seed, n, m)
    Q, R, S = random_weights(rng, n, m)
    d = dlqr(A, B, Q, R, S)
    x0 = rng.standard_normal(n)
    x, J = x0.copy(), 0.0
    rho = np.max(np.abs(d.poles))
    steps = int(np.ceil(np.log(1e-14) / np.log(rho))) + 10
    for _ in range(steps):
        u = -d.K @ x
        J += x @ Q @ x + 2 * x @ S @ u + u @ R @ u
        x = A @ x + B @ u
    assert J == pytest.approx(float(x0 @ d.X @ x0), rel=1e-9)


def test_lqr_is_optimal_against_perturbed_gains(case):
    """Any other stabilizing gain costs more: trace of its Lyapunov cost >= trace X."""
    seed, n, m = case
    A, B, _, rng = random_system(seed, n, m)
    Q, R, S = random_weights(rng, n, m)
    d = dlqr(A, B, Q, R, S)
    for _ in range(5):
        K = d.K + 1e-3 * rng.standard_normal(d.K.shape) * max(1.0, np.abs(d.K).max())
        Acl = A - B @ K
        if np.max(np.abs(np.linalg.eigvals(Acl))) >= 1:
            continue
        XK = scipy.linalg.solve_discrete_lyapunov(Acl.T, Q - S @ K - K.T @ S.T + K.T @ R @ K)
        assert np.trace(XK) >= np.trace(d.X) * (1 - 1e-12)


def test_dlqr_output_equals_state_form_and_cost(case):
    """The output-weighted form: Q_K = C'QC, S = C'QD, R_K = D'QD + R (Eq. 21)."""
    seed, n, m = case
    A, B, C, rng = random_system(seed, n, m, q=m + 1)
    q = C.shape[0]
    D = rng.standard_normal((q, m))
    F = rng.standard_normal((q, q))
    Qy = F @ F.T + 0.1 * np.eye(q)
    Ru = np.eye(m) * 0.5
    d = dlqr_output(A, B, C, D, Qy, Ru)
    QK, RK = C.T @ Qy @ C, D.T @ Qy @ D + Ru
    K, X, _ = control.dlqr(A, B, (QK + QK.T) / 2, (RK + RK.T) / 2, C.T @ Qy @ D)
    np.testing.assert_allclose(d.K, K, rtol=1e-7, atol=1e-9)
    x0 = rng.standard_normal(n)
    x, J = x0.copy(), 0.0
    for _ in range(int(np.ceil(np.log(1e-14) / np.log(np.max(np.abs(d.poles))))) + 10):
        u = -d.K @ x
        y = C @ x + D @ u
        J += y @ Qy @ y + u @ Ru @ u
        x = A @ x + B @ u
    assert J == pytest.approx(float(x0 @ d.X @ x0), rel=1e-9)


def test_dlqr_scalar_closed_form():
    """Scalar DARE: b^2 X^2 + (r (1 - a^2) - q b^2) X - q r = 0."""
    a, b, q, r = 1.2, 0.7, 3.0, 0.4
    d = dlqr(a, b, q, r)
    c1 = r * (1 - a**2) - q * b**2
    X = (-c1 + np.sqrt(c1**2 + 4 * b**2 * q * r)) / (2 * b**2)
    assert d.X[0, 0] == pytest.approx(X, rel=1e-12)
    assert d.K[0, 0] == pytest.approx(a * b * X / (b**2 * X + r), rel=1e-12)


def test_unobserved_unstable_mode_is_still_stabilized():
    """Detectability of (A, Q) is not needed: the unseen unstable mode is mirrored to 1/lambda."""
    A = np.diag([2.0, 0.5])
    B = np.array([[1.0], [1.0]])
    Q = np.diag([0.0, 1.0])
    d = dlqr(A, B, Q, [[1.0]])
    assert np.max(np.abs(d.poles)) < 1
    # the unseen mode lambda = 2 is mirrored to 1 / 2
    assert np.min(np.abs(d.poles - 0.5)) < 1e-7


def test_newton_refinement_on_a_badly_scaled_problem():
    """scipy's solution leaves a residual ~1e-12 here; the Hewer steps take it to round-off."""
    from smabundle.design.riccati import _residual

    rng = np.random.default_rng(1)
    n = 6
    A = rng.standard_normal((n, n))
    A /= max(abs(np.linalg.eigvals(A))) / 1.05
    B = rng.standard_normal((n, 2))
    Q = np.diag(10.0 ** np.arange(-6, 6, 2))
    R = np.diag([1e-6, 1e6])
    raw = _residual(A, B, Q, R, np.zeros((n, 2)), scipy.linalg.solve_discrete_are(A, B, Q, R))[0]
    sol = dare(A, B, Q, R)
    assert sol.residual < 1e-14 < raw


from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@given(a=st.floats(-3, 3), b=st.floats(0.05, 5), q=st.floats(0.01, 100), r=st.floats(0.01, 100))
def test_scalar_dlqr_property(a, b, q, r):
    """Any scalar (a, b) with b != 0 is stabilizable: K is the closed form and |a - b K| < 1."""
    d = dlqr(a, b, q, r)
    c1 = r * (1 - a**2) - q * b**2
    X = (-c1 + np.sqrt(c1**2 + 4 * b**2 * q * r)) / (2 * b**2)
    assert d.X[0, 0] == pytest.approx(X, rel=1e-9)
    assert abs(a - b * d.K[0, 0]) < 1
