"""servo() and servo_gains(): Eq. (17)-(18)."""

import numpy as np
import pytest
from _design_random import random_system

from smabundle.design import servo, servo_gains
from smabundle.errors import DesignError


def test_servo_solves_eq17(case):
    seed, n, m = case
    A, B, C, rng = random_system(seed, n, m, q=m)
    D = 0.1 * rng.standard_normal((m, m))
    yd = rng.standard_normal(m)
    x, u = servo(A, B, C, D, yd)
    np.testing.assert_allclose(A @ x + B @ u, x, atol=1e-10 * (1 + np.abs(x).max()))
    np.testing.assert_allclose(C @ x + D @ u, yd, atol=1e-10)
    Nx, Nu = servo_gains(A, B, C, D)
    np.testing.assert_allclose(Nx @ yd, x, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Nu @ yd, u, rtol=1e-10, atol=1e-12)


def test_servo_scalar_closed_form():
    """x_ss = y_d / c, u_ss = (1 - a) x_ss / b for a first-order plant with D = 0."""
    a, b, c = 0.999165, 0.0107, 0.9
    x, u = servo(a, b, c, 0.0, 2.0)
    assert x[0] == pytest.approx(2.0 / c, rel=1e-12)
    assert u[0] == pytest.approx((1 - a) * (2.0 / c) / b, rel=1e-9)


def test_servo_of_an_integrator_needs_no_input():
    x, u = servo(1.0, 0.5, 2.0, 0.0, 3.0)
    assert x[0] == pytest.approx(1.5) and u[0] == pytest.approx(0.0, abs=1e-15)


def test_servo_refuses_a_system_without_dc_gain():
    # a differentiator-like plant: y = x[n] with x[n+1] = x[n] + u, D = 0 is fine, but a
    # zero at z = 1 (C (I - A)^-1 B + D = 0) leaves no DC gain
    A = np.diag([0.5, 0.25])
    B = np.array([[1.0], [1.0]])
    C = np.array([[0.5, -0.75]])  # C (I - A)^-1 B = 1 - 1 = 0
    with pytest.raises(DesignError, match="no DC gain.*singular"):
        servo(A, B, C, 0.0, 1.0)


def test_servo_refuses_non_square_and_bad_reference():
    A, B, C, _ = random_system(0, 3, 2, q=1)
    with pytest.raises(DesignError, match="as many inputs as outputs, got 2 inputs"):
        servo(A, B, C, np.zeros((1, 2)), 1.0)
    with pytest.raises(DesignError, match="y_d=.*must be 1 finite"):
        servo(A, B[:, :1], C, 0.0, [1.0, 2.0])
