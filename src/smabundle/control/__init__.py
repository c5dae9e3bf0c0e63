"""Runtime controllers: the observer-based servo (Eq. 15-19) and the PID baseline.

Every controller has ``reset()`` and ``step(position_m, reference_m) ->
bundle_voltage_V`` and allocates nothing per tick; the update laws are the numba
kernels of :mod:`smabundle.control.kernels`, which the compiled closed loop
(:mod:`smabundle.sim.closed_loop`) calls directly.
"""

from .factory import CONTROLLERS, make_controller
from .pid import PID, TUNED_PAPER_GAINS, PIDGains
from .servo import ObserverServo, servo_params

__all__ = ["CONTROLLERS", "PID", "PIDGains", "ObserverServo", "TUNED_PAPER_GAINS", "make_controller", "servo_params"]
