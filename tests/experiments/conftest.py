"""A ControllerDesign-like object from the paper's published numbers (Section 6).

K = 18.01356 (LQR, Eq. 20) and Ts = 5 ms are published; Ad = 0.99916519 and
Cd = 0.9006 mm/K are the first-order design model of the design library's
``paper`` calibration; Bd = 0.0107012 K/V^2 is the one of the two roots of the
scalar DARE (Q = 50, R = 0.1, Eq. 21) that gives the published K and the
published ~15 V hold (the other root, 3.8e-4, would need 47 V to hold 1 mm).
"""

from dataclasses import dataclass

import numpy as np
import pytest


@dataclass(frozen=True)
class PublishedDesign:
    Ad: np.ndarray
    Bd: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    K: np.ndarray
    L: np.ndarray
    T_prime_C: float = 25.0  # Eq. (42)
    Ts_s: float = 0.005
    amplifier_gain: float = 10.0
    voltage_limit_V: float = 30.0

    def servo(self, y_d_mm):  # Eq. (18)
        n = self.Ad.shape[0]
        M = np.block([[self.Ad - np.eye(n), self.Bd], [self.Cd, self.Dd]])
        sol = np.linalg.solve(M, np.r_[np.zeros(n), float(y_d_mm)])
        return sol[:n], sol[n]


def published_design(K=18.01356, L=1.110429):
    return PublishedDesign(
        Ad=np.array([[0.99916519]]), Bd=np.array([[0.010701227483]]), Cd=np.array([[0.9006]]),
        Dd=np.array([[0.0]]), K=np.array([[K]]), L=np.array([[L]]),
    )


@pytest.fixture
def paper_design():
    return published_design()
