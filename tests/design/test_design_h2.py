"""h2(), h2_norm() and closed_loop(): norms, H2 = LQG, optimality, the realization."""

import control
import numpy as np
import pytest
import scipy.linalg
from _design_random import random_system

from smabundle.design import GeneralizedPlant, closed_loop, dlqr, h2, h2_norm, kalman


def standard_plant(seed, n, m):
    """The standard problem: C1'D12 = 0, B1 D21' = 0, D11 = 0."""
    A, B2, C2, rng = random_system(seed, n, m, q=max(1, m - 1))
    p2 = C2.shape[0]
    g, pq = n, n
    Bw = rng.standard_normal((n, g))
    Cq = rng.standard_normal((pq, n))
    Dr = rng.standard_normal((m, m)) + 2 * np.eye(m)
    Dv = rng.standard_normal((p2, p2)) + 2 * np.eye(p2)
    P = GeneralizedPlant(
        A=A, B1=np.hstack([Bw, np.zeros((n, p2))]), B2=B2,
        C1=np.vstack([Cq, np.zeros((m, n))]), C2=C2,
        D12=np.vstack([np.zeros((pq, m)), Dr]), D21=np.hstack([np.zeros((p2, g)), Dv]))
    return P, Bw, Cq, Dr, Dv, rng


def general_plant(seed, n, m):
    """Every cross term present: D11 != 0, C1'D12 != 0, B1 D21' != 0, D22 != 0."""
    A, B2, C2, rng = random_system(seed + 100, n, m, q=max(1, m - 1))
    p2 = C2.shape[0]
    m1, p1 = n + p2, n + m
    return GeneralizedPlant(
        A=A, B1=rng.standard_normal((n, m1)), B2=B2, C1=rng.standard_normal((p1, n)), C2=C2,
        D11=0.3 * rng.standard_normal((p1, m1)), D12=rng.standard_normal((p1, m)) + np.vstack(
            [np.zeros((n, m)), 2 * np.eye(m)]),
        D21=rng.standard_normal((p2, m1)), D22=rng.standard_normal((p2, m))), rng


# ------------------------------------------------------------------ h2_norm


def test_h2_norm_equals_impulse_response_energy_and_python_control(case):
    seed, n, m = case
    A, B, C, rng = random_system(seed, n, m, q=m + 1, unstable=False)
    D = rng.standard_normal((C.shape[0], m))
    val = h2_norm(A, B, C, D)
    # sqrt of the summed squared impulse response D, CB, CAB, ...
    total, Ak_B = np.sum(D**2), B.copy()
    for _ in range(4000):
        total += np.sum((C @ Ak_B) ** 2)
        Ak_B = A @ Ak_B
    assert val == pytest.approx(np.sqrt(total), rel=1e-10)
    # Eq. (25), the controllability-Gramian form
    Lc = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
    assert val**2 == pytest.approx(np.trace(D @ D.T + C @ Lc @ C.T), rel=1e-10)
    # python-control (discrete time, strictly proper part + feedthrough)
    ref = control.norm(control.ss(A, B, C, np.zeros_like(D), True), p=2)
    assert val**2 == pytest.approx(ref**2 + np.sum(D**2), rel=1e-8)


def test_h2_norm_scalar_closed_form():
    a, b, c, d = -0.7, 2.0, 0.5, 0.3
    assert h2_norm(a, b, c, d) == pytest.approx(np.sqrt(d**2 + (b * c) ** 2 / (1 - a**2)), rel=1e-14)


# ------------------------------------------------------------------ H2 = LQG


def test_h2_equals_lqg_for_the_standard_problem(case):
    seed, n, m = case
    P, Bw, Cq, Dr, Dv, _ = standard_plant(seed, n, m)
    lq = dlqr(P.A, P.B2, Cq.T @ Cq, Dr.T @ Dr)
    kf = kalman(P.A, P.C2, Bw @ Bw.T, Dv @ Dv.T)
    imp, cur, pre = (h2(P, estimator=e) for e in ("improved", "current", "predictor"))
    for d in (imp, cur, pre):
        np.testing.assert_allclose(d.K, lq.K, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(d.Xc, lq.X, rtol=1e-8, atol=1e-10 * np.abs(lq.X).max())
    # the improved estimator (Eq. 28-29) is the filter-form Kalman gain of Eq. (22)
    np.testing.assert_allclose(imp.L, kf.L_filter, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(cur.L, kf.L_filter, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(pre.L, kf.L_predictor, rtol=1e-8, atol=1e-10)
    # the Eq. (29) solution is the filtered covariance
    np.testing.assert_allclose(imp.Xf, kf.X_posterior, rtol=1e-7, atol=1e-9 * np.abs(kf.X).max())
    assert imp.norm == pytest.approx(cur.norm, rel=1e-9)
    # using y[n] in u[n] never hurts: the current/improved loop is at least as good
    assert imp.norm <= pre.norm * (1 + 1e-12)
    # LQG cost decomposition: tr(B1'Xc B1) + tr(Rt K P K'), P the prior (predictor)
    # or posterior (Eq. 16) error covariance
    Rt = P.B2.T @ lq.X @ P.B2 + P.D12.T @ P.D12
    base = np.trace(P.B1.T @ lq.X @ P.B1)
    assert pre.norm**2 == pytest.approx(base + np.trace(Rt @ lq.K @ kf.X @ lq.K.T), rel=1e-8)
    assert imp.norm**2 == pytest.approx(base + np.trace(Rt @ lq.K @ kf.X_posterior @ lq.K.T), rel=1e-8)


# ------------------------------------------------------------------ optimality


def _perturbed_norms(P, d, rng, which, estimator):
    out = []
    G = d.K if which == "K" else d.L
    for _ in range(6):
        dG = 1e-3 * rng.standard_normal(G.shape) * max(1.0, np.abs(G).max())
        K, L = (d.K + dG, d.L) if which == "K" else (d.K, d.L + dG)
        Acl, Bcl, Ccl, Dcl = closed_loop(P, K, L, estimator)
        if np.max(np.abs(np.linalg.eigvals(Acl))) >= 1:
            continue
        out.append(h2_norm(Acl, Bcl, Ccl, Dcl))
    return out


@pytest.mark.parametrize("estimator", ["improved", "current", "predictor"])
def test_perturbing_k_or_l_never_lowers_the_norm_standard(case, estimator):
    seed, n, m = case
    P, *_, rng = standard_plant(seed, n, m)
    d = h2(P, estimator=estimator)
    for which in ("K", "L"):
        norms = _perturbed_norms(P, d, rng, which, estimator)
        assert norms, "every perturbation destabilized"
        assert min(norms) >= d.norm * (1 - 1e-12)


def test_perturbing_k_or_l_never_lowers_the_norm_general_predictor(case):
    """With every cross term (D11, C1'D12, B1 D21', D22) the observer-based
    strictly proper controller is still optimal in K and in L."""
    seed, n, m = case
    P, rng = general_plant(seed, n, m)
    d = h2(P, estimator="predictor")
    for which in ("K", "L"):
        norms = _perturbed_norms(P, d, rng, which, "predictor")
        assert norms and min(norms) >= d.norm * (1 - 1e-12)


# ------------------------------------------------------------------ the realization


@pytest.mark.parametrize("estimator", ["improved", "predictor"])
def test_closed_loop_realization_matches_a_simulation(estimator):
    """Run plant, estimator (Eq. 16 or predictor) and u = -K xhat sample by sample."""
    P, rng = general_plant(3, 4, 2)
    d = h2(P, estimator=estimator)
    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    D11, D12, D21, D22 = P.D11, P.D12, P.D21, P.D22
    K, L = d.K, d.L
    steps = 60
    w = rng.standard_normal((steps, B1.shape[1]))
    n = A.shape[0]
    x, z = np.zeros(n), []
    if estimator == "predictor":
        xh = np.zeros(n)
        for k in range(steps):
            u = -K @ xh
            y = C2 @ x + D21 @ w[k] + D22 @ u
            z.append(C1 @ x + D11 @ w[k] + D12 @ u)
            xh = A @ xh + B2 @ u + L @ (y - C2 @ xh - D22 @ u)
            x = A @ x + B1 @ w[k] + B2 @ u
    else:
        xbar = np.zeros(n)
        for k in range(steps):
            # Eq. (16): xhat = xbar + L (y - C2 xbar - D22 u); with u = -K xhat the D22 terms cancel
            xh = xbar + L @ (C2 @ x + D21 @ w[k] - C2 @ xbar)
            u = -K @ xh
            z.append(C1 @ x + D11 @ w[k] + D12 @ u)
            xbar = A @ xh + B2 @ u
            x = A @ x + B1 @ w[k] + B2 @ u
    Acl, Bcl, Ccl, Dcl = d.closed_loop
    s, z_cl = np.zeros(2 * n), []
    for k in range(steps):
        z_cl.append(Ccl @ s + Dcl @ w[k])
        s = Acl @ s + Bcl @ w[k]
    np.testing.assert_allclose(np.array(z), np.array(z_cl), rtol=1e-9, atol=1e-9)


def test_scalar_improved_estimator_closed_form():
    """Scalar standard problem: Eq. (28) gives C P / (C^2 P + v) with P = A^2 X + w."""
    a, b, c, w, v = 0.98, 0.3, 0.9, 4.0, 0.2
    P = GeneralizedPlant(A=a, B1=[[np.sqrt(w), 0]], B2=b, C1=[[1.0], [0.0]], C2=c,
                         D12=[[0.0], [1.0]], D21=[[0.0, np.sqrt(v)]])
    d = h2(P)
    Pp = a**2 * d.Xf[0, 0] + w
    assert d.L[0, 0] == pytest.approx(c * Pp / (c**2 * Pp + v), rel=1e-12)
    pre = h2(P, estimator="predictor")
    assert pre.L[0, 0] == pytest.approx(a * d.L[0, 0], rel=1e-10)
