"""Shared test set-up: strict numerics and a derandomized hypothesis profile."""

import os
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def _strict_numerics():
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


@pytest.fixture(scope="session")
def shared_dir():
    """``../shared`` beside the checkout (read-only)."""
    from pathlib import Path

    return Path(__file__).resolve().parents[2] / "shared"


# --------------------------------------------------------------------------- the published design
# A ControllerDesign-like object from the paper's published numbers (Section 6), independent of
# the design library, for the controller, closed-loop and experiment tests.
#
# K = 18.01356 (LQR, Eq. 20) and Ts = 5 ms are published; Ad = 0.99916519 and
# Cd = 0.9006 mm/K are the first-order design model of the design library's
# ``paper`` calibration; Bd = 0.0107012 K/V^2 is the one of the two roots of the
# scalar DARE (Q = 50, R = 0.1, Eq. 21) that gives the published K and the
# published ~15 V hold (the other root, 3.8e-4, would need 47 V to hold 1 mm).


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
