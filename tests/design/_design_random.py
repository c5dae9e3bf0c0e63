"""Seeded random systems for the design tests (imported by the test modules)."""

import numpy as np


def random_system(seed: int, n: int, m: int, q: int | None = None, *, unstable: bool = True):
    """A generic (hence controllable and observable) random (A, B, C) with some
    eigenvalues outside the unit circle when ``unstable``."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    rho = max(abs(np.linalg.eigvals(A)))
    A *= (1.3 if unstable else 0.8) / rho
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((q if q is not None else m, n))
    return A, B, C, rng


def random_weights(rng, n: int, m: int, *, cross: bool = True):
    """Q (n x n), R (m x m), S (n x m) with [[Q, S], [S', R]] >= 0 and R > 0."""
    F = rng.standard_normal((n + m, n + m))
    W = F @ F.T / (n + m) + 0.1 * np.eye(n + m)
    Q, S, R = W[:n, :n], W[:n, n:], W[n:, n:]
    if not cross:
        S = np.zeros((n, m))
    return Q, R, S


CASES = [(seed, n, m) for seed, (n, m) in enumerate([(1, 1), (2, 1), (3, 2), (4, 2), (5, 3), (6, 2), (3, 3), (8, 4)])]

