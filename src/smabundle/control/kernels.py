"""Numba update laws of the runtime controllers, on flat float64 arrays.

The Python objects (:class:`~smabundle.control.servo.ObserverServo`,
:class:`~smabundle.control.pid.PID`) and the compiled closed loop
(:mod:`smabundle.sim.closed_loop`) call the SAME functions here, so the law that
runs in a simulated experiment is the law that runs on a rig.

Every controller is a pair of 1-D float64 arrays: ``params`` (written once, at
construction) and ``state`` (updated in place each tick). A batch engine stacks
them as ``params[sample, :]``. ``controller_step(kind, params, state, position_m,
reference_m)`` dispatches on an integer kind so one kernel can run either law.

Observer-based servo (Lee & Mavroidis 2002, Section 3)
------------------------------------------------------
``params`` layout for an ``n``-state design (``SERVO_*`` offsets, see
:func:`servo_offsets`)::

    [n, Ad (n*n, row-major), Bd (n), Cd (n), K (n), L (n), Nx (n),
     Nu, y_offset_mm, command_max_V, amplifier_gain]

``Nx, Nu`` are the servo feed-forward of Eq. (18) per mm of ``y_d``
(``[x_ss; u_ss] = [Nx; Nu] * y_d``); ``y_offset_mm = C T'`` is the offset of
Eq. (40)-(42). ``state`` layout::

    [xhat (n), xpred (n, scratch), u_applied, estimation_error_mm, u_unsaturated,
     estimated_output_mm]

PID (the paper's baseline)
--------------------------
``params``: ``[kp_V_per_mm, ki_V_per_mm_s, kd_V_s_per_mm, Ts_s, derivative_tau_s,
voltage_max_V]``; ``state``: ``[integral_V, previous_position_mm,
derivative_mm_per_s, started]``.
"""

from __future__ import annotations

import math

import numba

#: controller kinds understood by :func:`controller_step`
KIND_SERVO = 0
KIND_PID = 1

# ----------------------------------------------------------------- servo layout

#: servo state slots after the 2n estimator entries
SERVO_S_U_APPLIED = 0
SERVO_S_EST_ERROR = 1
SERVO_S_U_RAW = 2
SERVO_S_Y_HAT = 3
SERVO_STATE_SCALARS = 4
SERVO_PARAM_SCALARS = 4


@numba.njit(cache=True)
def servo_offsets(n):
    """Start indices of (Ad, Bd, Cd, K, L, Nx, scalars) in a servo ``params`` array."""
    ad = 1
    bd = ad + n * n
    cd = bd + n
    k = cd + n
    el = k + n
    nx = el + n
    sc = nx + n
    return ad, bd, cd, k, el, nx, sc


def servo_param_size(n: int) -> int:
    """Length of a servo ``params`` array for an ``n``-state design."""
    return 1 + n * n + 6 * n + SERVO_PARAM_SCALARS


def servo_state_size(n: int) -> int:
    """Length of a servo ``state`` array for an ``n``-state design."""
    return 2 * n + SERVO_STATE_SCALARS


@numba.njit(cache=True)
def servo_reset(params, state):
    """Estimator at ambient (``xhat = 0``, i.e. ``T = T_inf``), no input applied yet."""
    for i in range(state.shape[0]):
        state[i] = 0.0


@numba.njit(cache=True)
def servo_step(params, state, position_m, reference_m):
    """One tick of the observer-based servo; returns the bundle voltage in V.

    Parameters
    ----------
    params, state : 1-D float64 arrays (layout in the module docstring); ``state``
        is updated in place.
    position_m : float
        Measured displacement (upward positive, 0 at rest), m.
    reference_m : float
        Desired displacement ``y_od``, m.

    Returns
    -------
    float
        Bundle voltage, V, in ``[0, command_max_V * amplifier_gain]``.
    """
    n = int(params[0])
    ad, bd, cd, k, el, nx, sc = servo_offsets(n)
    nu = params[sc]
    y_offset_mm = params[sc + 1]
    command_max_V = params[sc + 2]
    gain = params[sc + 3]
    s = 2 * n  # first scalar slot of the state
    u_prev = state[s + SERVO_S_U_APPLIED]

    y = position_m * 1e3 + y_offset_mm  # Eq. (40): y = y_o + C T'
    y_d = reference_m * 1e3 + y_offset_mm  # Eq. (41): y_d = y_od + C T'

    # Eq. (16), prediction with the input actually applied (after saturation)
    innovation = y
    for i in range(n):
        acc = params[bd + i] * u_prev
        for j in range(n):
            acc += params[ad + i * n + j] * state[j]
        state[n + i] = acc
        innovation -= params[cd + i] * acc
    # Eq. (16), correction with the new measurement (Dd = 0, checked at construction)
    y_hat = 0.0
    for i in range(n):
        state[i] = state[n + i] + params[el + i] * innovation
        y_hat += params[cd + i] * state[i]

    # Eq. (18): x_ss = Nx y_d, u_ss = Nu y_d; Eq. (15) on the deviations of Eq. (19)
    u = nu * y_d
    for i in range(n):
        u -= params[k + i] * (state[i] - params[nx + i] * y_d)

    # one-way actuator: u = command^2, 0 <= command <= command_max
    command = math.sqrt(u) if u > 0.0 else 0.0
    if command > command_max_V:
        command = command_max_V
    state[s + SERVO_S_U_APPLIED] = command * command
    state[s + SERVO_S_EST_ERROR] = y - y_hat
    state[s + SERVO_S_U_RAW] = u
    state[s + SERVO_S_Y_HAT] = y_hat - y_offset_mm
    return command * gain


# ----------------------------------------------------------------- PID

PID_P_KP = 0
PID_P_KI = 1
PID_P_KD = 2
PID_P_TS = 3
PID_P_TAU = 4
PID_P_VMAX = 5
PID_PARAM_SIZE = 6

PID_S_INTEGRAL = 0
PID_S_PREV_Y = 1
PID_S_DERIV = 2
PID_S_STARTED = 3
PID_STATE_SIZE = 4


@numba.njit(cache=True)
def pid_reset(params, state):
    """Zero integral and derivative; the next tick initializes the derivative."""
    for i in range(state.shape[0]):
        state[i] = 0.0


@numba.njit(cache=True)
def pid_step(params, state, position_m, reference_m):
    """One tick of a PID on the position error with conditional-integration anti-windup.

    ``V = kp e + I + kd d``, ``e = r - y`` in mm, the derivative on the measurement
    (no kick at a reference step) through a first-order filter of time constant
    ``derivative_tau_s``. Output clipped to ``[0, voltage_max_V]`` (one-way
    actuator); while clipped, the integral is frozen if integrating would push
    further into the limit, and it is always kept inside the output range.

    Returns
    -------
    float
        Bundle voltage, V.
    """
    kp = params[PID_P_KP]
    ki = params[PID_P_KI]
    kd = params[PID_P_KD]
    ts = params[PID_P_TS]
    tau = params[PID_P_TAU]
    vmax = params[PID_P_VMAX]
    y_mm = position_m * 1e3
    e = reference_m * 1e3 - y_mm
    if state[PID_S_STARTED] == 0.0:
        state[PID_S_PREV_Y] = y_mm
        state[PID_S_DERIV] = 0.0
        state[PID_S_STARTED] = 1.0
    d_raw = -(y_mm - state[PID_S_PREV_Y]) / ts
    state[PID_S_DERIV] += ts / (tau + ts) * (d_raw - state[PID_S_DERIV])
    state[PID_S_PREV_Y] = y_mm

    integral = state[PID_S_INTEGRAL]
    candidate = integral + ki * ts * e
    v = kp * e + candidate + kd * state[PID_S_DERIV]
    accept = True
    if v > vmax:
        v = vmax
        accept = e < 0.0
    elif v < 0.0:
        v = 0.0
        accept = e > 0.0
    if accept:
        integral = candidate
    if integral > vmax:
        integral = vmax
    elif integral < 0.0:
        integral = 0.0
    state[PID_S_INTEGRAL] = integral
    return v


# ----------------------------------------------------------------- dispatch


@numba.njit(cache=True)
def controller_reset(kind, params, state):
    """Reset a controller of the given kind (``KIND_SERVO`` or ``KIND_PID``)."""
    if kind == KIND_SERVO:
        servo_reset(params, state)
    else:
        pid_reset(params, state)


@numba.njit(cache=True)
def controller_step(kind, params, state, position_m, reference_m):
    """One tick of a controller of the given kind; returns the bundle voltage, V."""
    if kind == KIND_SERVO:
        return servo_step(params, state, position_m, reference_m)
    return pid_step(params, state, position_m, reference_m)


@numba.njit(cache=True)
def controller_estimation_error_mm(kind, params, state):
    """Measured minus estimated output of the last tick (mm); NaN for a PID."""
    if kind == KIND_SERVO:
        n = int(params[0])
        return state[2 * n + SERVO_S_EST_ERROR]
    return math.nan
