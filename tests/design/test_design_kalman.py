"""kalman() against python-control's dlqe, a time-varying Kalman recursion, and optimality."""

import control
import numpy as np
import pytest
import scipy.linalg
from _design_random import random_system

from smabundle.design import kalman


def _noise(rng, g, q, *, cross):
    F = rng.standard_normal((g + q, g + q))
    M = F @ F.T / (g + q) + 0.1 * np.eye(g + q)
    W, N, V = M[:g, :g], M[:g, g:], M[g:, g:]
    W, V = (W + W.T) / 2, (V + V.T) / 2
    return W, V, (N if cross else None)


def test_predictor_matches_python_control_dlqe(case):
    seed, n, m = case
    A, G, C, rng = random_system(seed, n, m, q=max(1, m - 1))
    W, V, _ = _noise(rng, m, C.shape[0], cross=False)
    k = kalman(A, C, W, V, G=G, form="predictor")
    GWG = G @ W @ G.T  # control.dlqe checks G QN G' for exact symmetry: pass it symmetrized
    L, P, E = control.dlqe(A, np.eye(n), C, (GWG + GWG.T) / 2, V)
    np.testing.assert_allclose(k.L, L, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(k.X, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())
    np.testing.assert_allclose(np.sort_complex(k.poles), np.sort_complex(E), rtol=1e-7, atol=1e-9)


def test_filter_and_predictor_forms_are_related_by_A(case):
    """L_pred = A L_filter when N = 0; the filter form is Eq. (22): P C' (C P C' + V)^-1."""
    seed, n, m = case
    A, G, C, rng = random_system(seed, n, m, q=max(1, m - 1))
    W, V, _ = _noise(rng, m, C.shape[0], cross=False)
    k = kalman(A, C, W, V, G=G)
    assert k.form == "filter"
    np.testing.assert_allclose(k.L_predictor, A @ k.L_filter, rtol=1e-9, atol=1e-12)
    P = k.X
    np.testing.assert_allclose(k.L, P @ C.T @ np.linalg.inv(C @ P @ C.T + V), rtol=1e-9, atol=1e-12)
    # Eq. (16) error poles (I - L C) A have the same spectrum as A - L_pred C
    np.testing.assert_allclose(np.sort_complex(k.poles),
                               np.sort_complex(np.linalg.eigvals(A - k.L_predictor @ C)), atol=1e-9)


def test_cross_covariance_matches_time_varying_recursion(case):
    """With N != 0, the steady state of the Riccati recursion
    P+ = A P A' + G W G' - (A P C' + G N)(C P C' + V)^-1 (C P A' + N'G')."""
    seed, n, m = case
    A, G, C, rng = random_system(seed, n, m, q=max(1, m - 1), unstable=False)
    W, V, N = _noise(rng, m, C.shape[0], cross=True)
    k = kalman(A, C, W, V, G=G, N=N, form="predictor")
    P = np.eye(n)
    for _ in range(5000):
        Lp = (A @ P @ C.T + G @ N) @ np.linalg.inv(C @ P @ C.T + V)
        P_new = A @ P @ A.T + G @ W @ G.T - Lp @ (C @ P @ A.T + N.T @ G.T)
        if np.max(np.abs(P_new - P)) < 1e-14 * np.abs(P).max():
            P = P_new
            break
        P = P_new
    np.testing.assert_allclose(k.X, P, rtol=1e-8, atol=1e-10 * np.abs(P).max())
    np.testing.assert_allclose(k.L, Lp, rtol=1e-7, atol=1e-9)
    Sigma = C @ k.X @ C.T + V
    np.testing.assert_allclose(k.L_predictor, A @ k.L_filter + G @ N @ np.linalg.inv(Sigma), rtol=1e-9, atol=1e-12)


def test_filter_gain_minimizes_the_eq16_error_covariance(case):
    """Eq. (16) error e = (I - L C)(A e + G w) - L v: its covariance trace is smallest at L_f,
    where it equals the posterior covariance."""
    seed, n, m = case
    A, G, C, rng = random_system(seed, n, m, q=max(1, m - 1))
    W, V, _ = _noise(rng, m, C.shape[0], cross=False)
    k = kalman(A, C, W, V, G=G)

    def cov(L):
        F = (np.eye(n) - L @ C) @ A
        Qe = (np.eye(n) - L @ C) @ G @ W @ G.T @ (np.eye(n) - L @ C).T + L @ V @ L.T
        return scipy.linalg.solve_discrete_lyapunov(F, Qe)

    S0 = cov(k.L)
    np.testing.assert_allclose(S0, k.X_posterior, rtol=1e-7, atol=1e-9 * np.abs(S0).max())
    for _ in range(5):
        L = k.L + 1e-3 * rng.standard_normal(k.L.shape) * max(1.0, np.abs(k.L).max())
        if np.max(np.abs(np.linalg.eigvals((np.eye(n) - L @ C) @ A))) >= 1:
            continue
        assert np.trace(cov(L)) >= np.trace(S0) * (1 - 1e-12)


def test_scalar_closed_form():
    """Scalar: P = a^2 P V / (P c^2 + V) + w, the positive root."""
    a, c, w, v = 0.95, 0.9, 2.0, 0.3
    k = kalman(a, c, w, v)
    # c^2 P^2 + (v (1 - a^2) - w c^2) P - w v = 0
    b1 = v * (1 - a**2) - w * c**2
    P = (-b1 + np.sqrt(b1**2 + 4 * c**2 * w * v)) / (2 * c**2)
    assert k.X[0, 0] == pytest.approx(P, rel=1e-12)
    assert k.L[0, 0] == pytest.approx(P * c / (c**2 * P + v), rel=1e-12)
    assert k.L_predictor[0, 0] == pytest.approx(a * P * c / (c**2 * P + v), rel=1e-12)
