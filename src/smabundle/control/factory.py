"""``make_controller(name, config)``: the runtime controllers by name, for the CLI and a rig."""

from __future__ import annotations

from ..errors import ParameterError
from ..params import PAPER, Config
from .pid import PID, TUNED_PAPER_GAINS, PIDGains
from .servo import ObserverServo

#: controller names understood by :func:`make_controller`
CONTROLLERS = ("lqr", "h2", "pid")


def check_name(name: str) -> str:
    """Return ``name`` normalised, or raise ParameterError naming the choices."""
    key = str(name).strip().lower()
    if key not in CONTROLLERS:
        raise ParameterError(f"controller {name!r} is not known; expected one of {', '.join(CONTROLLERS)}")
    return key


def make_controller(
    name: str,
    config: Config = PAPER,
    *,
    design=None,
    gains: PIDGains | None = None,
    calibration: str = "paper",
):
    """A runtime controller with ``reset()`` and ``step(position_m, reference_m) -> V``.

    Parameters
    ----------
    name : {"lqr", "h2", "pid"}
        The observer-based servo with the LQR/Kalman or the H2 design, or the PID baseline.
    config : Config
        The configuration (control period, amplifier, voltage limit).
    design : ControllerDesign, optional
        Use this design instead of
        ``smabundle.design.calibration.controller_design(name, calibration, config)``.
    gains : PIDGains, optional
        PID gains instead of :data:`~smabundle.control.pid.TUNED_PAPER_GAINS`.
    calibration : str
        Name of the design calibration (``"paper"``: the paper's published gains).

    Returns
    -------
    ObserverServo or PID

    Raises
    ------
    ParameterError
        Unknown name, or a design discretized at a period other than the
        configuration's control period.
    """
    key = check_name(name)
    Ts_s = config.sim.control_period_s
    if key == "pid":
        return PID(gains or TUNED_PAPER_GAINS, Ts_s, config.rig.voltage_limit_V, name="pid")
    if design is None:
        from ..design.calibration import controller_design

        design = controller_design(key, calibration, config)
    if abs(float(design.Ts_s) - Ts_s) > 1e-12:
        raise ParameterError(
            f"design Ts_s={design.Ts_s!r} s does not match the control period {Ts_s!r} s "
            f"(sim.control_rate_Hz={config.sim.control_rate_Hz!r})"
        )
    return ObserverServo(design, name=key)
