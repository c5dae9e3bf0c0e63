"""Controller and estimator design (Section 3 of the paper): pure functions, arrays in,
frozen result objects out, :class:`~smabundle.errors.DesignError` on bad input.

- :func:`dare` -- the stabilizing DARE solution, Eq. (21), residual checked
- :func:`dlqr`, :func:`dlqr_output` -- discrete LQR, Eq. (20)-(21)
- :func:`kalman` -- steady-state Kalman estimator (filter / predictor), Eq. (22)-(23)
- :func:`h2`, :class:`GeneralizedPlant`, :func:`h2_norm` -- discrete H2, Eq. (24)-(29)
- :func:`servo`, :func:`servo_gains` -- the servo steady state, Eq. (17)-(18)
- :mod:`smabundle.design.calibration` -- the paper's gains: ``controller_design``
"""

from .h2 import GeneralizedPlant, H2Design, closed_loop, h2, h2_norm
from .kalman import KalmanDesign, kalman
from .lqr import LqrDesign, dlqr, dlqr_output
from .riccati import DareSolution, dare
from .servo import servo, servo_gains

__all__ = [
    "DareSolution",
    "GeneralizedPlant",
    "H2Design",
    "KalmanDesign",
    "LqrDesign",
    "closed_loop",
    "dare",
    "dlqr",
    "dlqr_output",
    "h2",
    "h2_norm",
    "kalman",
    "servo",
    "servo_gains",
]
