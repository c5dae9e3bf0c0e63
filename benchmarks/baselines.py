"""The competitors of the benchmarks: the SAME closed loop, built the ways an engineer otherwise would.

* :func:`plain_python_run`: the compiled loop's own source run as plain Python
  (every numba function replaced by its ``.py_func``, recursively, so nothing
  compiled is called);
* :func:`numpy_batch_run`: the loop vectorized across samples with numpy (the
  branches of the scalar physics written as ``numpy.where``), a sample per array
  element;
* :func:`python_control_run`: plant, sensor + filter and controller as
  ``control.NonlinearIOSystem`` blocks (discrete time, the control period),
  joined by ``control.interconnect`` and run by ``control.input_output_response``;
  the blocks call the plain-Python physics, sensor and controller functions.

Each is checked against the compiled engine in ``tests/test_benchmarks.py``, so
that a benchmark compares the same model.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba.core.registry import CPUDispatcher

from smabundle.control import kernels as ck
from smabundle.control.factory import make_controller
from smabundle.plant import bundle as pb
from smabundle.sim import closed_loop as cl
from smabundle.sim import filters
from smabundle.sim import sensors as sn
from smabundle.sim.filters import butterworth_sos, steady_state_zi
from smabundle.sim.references import parse_reference
from smabundle.sim.result import COLUMNS

# ------------------------------------------------------------ plain Python


_PURE: dict = {}


class _PureModule:
    """A module whose numba functions read as their plain-Python versions."""

    def __init__(self, module) -> None:
        self._module = module

    def __getattr__(self, name):
        return _pure_value(getattr(self._module, name))


def _pure_value(v):
    if isinstance(v, CPUDispatcher):
        return pure(v)
    if isinstance(v, types.ModuleType) and v.__name__.startswith("smabundle"):
        return _PureModule(v)
    return v


def pure(dispatcher):
    """The plain-Python version of a numba function and of everything compiled it calls."""
    if dispatcher in _PURE:
        return _PURE[dispatcher]
    f = dispatcher.py_func
    g = dict(f.__globals__)
    fn = types.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
    _PURE[dispatcher] = fn
    for name in f.__code__.co_names:
        if name in g:
            g[name] = _pure_value(g[name])
    return fn


def loop_args(config, controller="lqr", reference="square", duration_s=None, seed=None, noise=True):
    """The arguments :func:`smabundle.sim.closed_loop.run_closed_loop` gets from ``simulate`` (nonlinear plant)."""
    ref = parse_reference(reference) if isinstance(reference, str) else reference
    duration = ref.default_duration_s if duration_s is None else duration_s
    ts = config.sim.control_period_s
    n = int(round(duration / ts))
    seed = config.sensors.seed if seed is None else int(seed)
    ctrl = make_controller(controller, config) if isinstance(controller, str) else controller
    packed = pb.pack(config)
    temperature, fraction, mech = pb.rest_state(packed)
    lin = np.zeros(cl.N_LINEAR_PARAMS)
    lin[cl.LP_GAIN] = 1.0
    lin[cl.LP_RESISTANCE] = 1.0
    sos = butterworth_sos(config.sensors.filter_cutoff_Hz, config.sim.control_rate_Hz, config.sensors.filter_order)
    zi_unit = steady_state_zi(sos)
    return (
        cl.PLANT_NONLINEAR, packed.groups, packed.body, temperature, fraction, mech, lin, np.zeros(1),
        sn.amplifier_params(config), sn.sensor_params(config, seed, noise), sos, zi_unit,
        np.zeros((sn.N_CHANNELS,) + zi_unit.shape), int(ctrl.kind),
        np.ascontiguousarray(ctrl.params, dtype=np.float64), np.zeros_like(ctrl.state),
        np.ascontiguousarray(ref.sample_m(n * ts, ts)[:n]),
        cl.draw_noise(n, seed) if noise else np.zeros((n, sn.N_CHANNELS)),
        int(config.sim.substeps), float(config.sim.substep_s), np.zeros((n, len(COLUMNS))),
    )


def plain_python_run(args) -> np.ndarray:
    """Run the closed loop's own source as plain Python; the traces (n, 12)."""
    pure(cl.run_closed_loop)(*args)
    return args[-1]


# ------------------------------------------------------------ numpy across samples


def _np_wire_force(x, xi, body):  # Eq. (13), tension only
    eps_e = body[pb.B_REST_STRAIN] - x / body[pb.B_LENGTH] - body[pb.B_MAX_STRAIN] * (1.0 - xi)
    e = body[pb.B_E_MARTENSITE] + xi * (body[pb.B_E_AUSTENITE] - body[pb.B_E_MARTENSITE])
    return np.where(eps_e <= 0.0, 0.0, body[pb.B_AREA] * e * eps_e)


def _np_shift(stress, slope):
    return np.where(slope <= 0.0, 0.0, stress / np.where(slope <= 0.0, 1.0, slope))


def _np_thermal_step(T, xi, power, cond, cap_s, latent, amb, As, Af, Ms, Mf, dt):  # Eq. (2), (4)-(5)
    cap = cap_s + dt * cond
    rhs = cap_s * T + dt * (power + cond * amb)
    t_trial = rhs / cap
    slope_h = latent / (Af - As)
    t_h = (rhs + latent * xi + slope_h * As) / (cap + slope_h)
    heat = (xi < 1.0) & (t_trial > As + xi * (Af - As))
    t_heat = np.where(t_h < Af, t_h, (rhs - latent * (1.0 - xi)) / cap)
    xi_heat = np.where(t_h < Af, (t_h - As) / (Af - As), 1.0)
    slope_c = latent / (Ms - Mf)
    t_c = (rhs + latent * xi + slope_c * Mf) / (cap + slope_c)
    cool = ~heat & (xi > 0.0) & (t_trial < Mf + xi * (Ms - Mf))
    t_cool = np.where(t_c > Mf, t_c, (rhs + latent * xi) / cap)
    xi_cool = np.where(t_c > Mf, (t_c - Mf) / (Ms - Mf), 0.0)
    return (np.where(heat, t_heat, np.where(cool, t_cool, t_trial)),
            np.where(heat, xi_heat, np.where(cool, xi_cool, xi)))


def _np_substep(T, xi, pos, vel, vw, groups, body, dt):
    """``bundle_substep`` for arrays of samples: T, xi (G, S); pos, vel, vw (S,); groups (G, C, S); body (B, S)."""
    force = np.zeros_like(pos)
    for g in range(T.shape[0]):
        gr = groups[g]
        stress = _np_wire_force(pos, xi[g], body) / body[pb.B_AREA]
        sa = _np_shift(stress, body[pb.B_CC_AUSTENITE])
        sm = _np_shift(stress, body[pb.B_CC_MARTENSITE])
        power = vw * vw / gr[pb.G_RESISTANCE]
        T[g], xi[g] = _np_thermal_step(T[g], xi[g], power, gr[pb.G_CONDUCTANCE], gr[pb.G_HEAT_CAPACITY],
                                       gr[pb.G_LATENT], body[pb.B_AMBIENT], gr[pb.G_AS] + sa, gr[pb.G_AF] + sa,
                                       gr[pb.G_MS] + sm, gr[pb.G_MF] + sm, dt)
        force += gr[pb.G_COUNT] * _np_wire_force(pos, xi[g], body)
    m = body[pb.B_MASS]
    free = m * vel + dt * (force - m * body[pb.B_GRAVITY])  # Eq. (31), semi-implicit, Coulomb set-valued
    limit = dt * body[pb.B_COULOMB]
    free = np.where(free > limit, free - limit, np.where(free < -limit, free + limit, 0.0))
    vel[:] = free / (m + dt * body[pb.B_DAMPING])
    pos += dt * vel


# the compiled filter's own source, uncompiled: elementwise on zi of shape (sections, 2, S)
_np_sos = filters.sos_step.py_func


def _np_position(sp, d, z):
    fs = sp[sn.SP_POS_RANGE]
    r = sp[sn.SP_POS_REST] + d
    r = r + fs * (sp[sn.SP_LIN_A1] * np.sin(math.pi * r / fs) + sp[sn.SP_LIN_A2] * np.sin(2.0 * math.pi * r / fs))
    r = np.clip(r + sp[sn.SP_POS_NOISE] * z, 0.0, fs)
    if sp[sn.SP_ADC_LEVELS] > 0.0:
        q = fs / sp[sn.SP_ADC_LEVELS]
        r = np.floor(r / q + 0.5) * q
    return r - sp[sn.SP_POS_TARE]


def numpy_batch_run(plan) -> np.ndarray:
    """The closed loop vectorized across the samples of a :class:`~smabundle.sim.engine.BatchPlan`.

    Observer-based servo only (the benchmark's LQR), linear branches of Eq. (4)-(5) only
    (``wire.branch_*`` = 0; refused otherwise). Returns traces (S, n, 4): true
    position (m), filtered position (m), bundle voltage (V) and mean wire temperature (C).
    """
    ctrl = plan.controller
    if int(ctrl.kind) != ck.KIND_SERVO:
        raise ValueError("the numpy baseline implements the observer-based servo")
    p = np.asarray(ctrl.params)
    nst = int(p[0])
    ad, bd, cd, kk, el, nx, sc = ck.servo_offsets(nst)
    Ad = p[ad:ad + nst * nst].reshape(nst, nst)
    Bd, Cd, K, L, Nx = (p[o:o + nst] for o in (bd, cd, kk, el, nx))
    nu, y_off, cmax, gain = p[sc:sc + 4]
    if np.any(plan.body_rows[:, [pb.B_TOE_K, pb.B_TAIL_K]] > 0.0):
        raise ValueError("the numpy baseline implements the linear branches of Eq. (4)-(5) (wire.branch_* = 0)")
    S = plan.samples
    groups = np.ascontiguousarray(plan.groups_rows.transpose(1, 2, 0))  # (G, C, S)
    body = np.ascontiguousarray(plan.body_rows.T)  # (B, S)
    amp = plan.amp.T
    T = np.broadcast_to(body[pb.B_AMBIENT], groups[:, 0].shape).copy()
    xi = groups[:, pb.G_FRACTION0].copy()
    pos = np.zeros(S)
    vel = np.zeros(S)
    xhat = np.zeros((nst, S))
    u_prev = np.zeros(S)
    zi = np.zeros(plan.zi_unit.shape + (S,))
    v = np.zeros(S)
    sp, sos = plan.sp, plan.sos
    n = plan.n_ticks
    out = np.zeros((S, n, 4))
    vmax = np.minimum(amp[sn.AMP_SUPPLY_V], amp[sn.AMP_SUPPLY_A] * amp[sn.AMP_RESISTANCE])
    for k in range(n):
        if k == 0:
            zi[:] = plan.zi_unit[:, :, None] * _np_position(sp, pos, 0.0)[None, None, :]
        meas = _np_sos(sos, zi, _np_position(sp, pos, plan.noise_z[k, 0]))
        # Eq. (16): prediction, correction; Eq. (15), (18)-(19): the servo law; one-way actuator
        y = meas * 1e3 + y_off
        y_d = plan.reference_m[k] * 1e3 + y_off
        xpred = Ad @ xhat + Bd[:, None] * u_prev
        xhat = xpred + L[:, None] * (y - Cd @ xpred)
        u = nu * y_d - K @ (xhat - Nx[:, None] * y_d)
        command = np.minimum(np.sqrt(np.maximum(u, 0.0)), cmax)
        u_prev = command * command
        request = command * gain
        v = np.clip(amp[sn.AMP_GAIN] * (request / amp[sn.AMP_GAIN]), None, vmax)
        v = np.maximum(v, 0.0)
        out[:, k, 0] = pos
        out[:, k, 1] = meas
        out[:, k, 2] = v
        out[:, k, 3] = (groups[:, pb.G_COUNT] * T).sum(axis=0) / groups[:, pb.G_COUNT].sum(axis=0)
        vw = v / body[pb.B_SERIES]
        for _ in range(plan.substeps):
            _np_substep(T, xi, pos, vel, vw, groups, body, plan.dt_s)
    return out


# ------------------------------------------------------------ python-control


def python_control_system(config, controller="lqr", seed=None, noise=True):
    """The closed loop as python-control blocks; returns ``(system, X0, ctrl)``.

    Inputs of the interconnection: the reference (m) and the position channel's
    standard normal noise (the only noise the loop sees); outputs: true position (m), filtered position (m), voltage (V).
    """
    import control as ct

    args = loop_args(config, controller, "step:1", 1.0, seed, noise)
    (_, groups, body, temperature, fraction, mech, _, _, amp, sp, sos, zi_unit, _, kind, cparams,
     cstate, _, _, substeps, dt_s, _) = args
    ts = config.sim.control_period_s
    G = groups.shape[0]
    substep = pure(pb.bundle_substep)
    measure = pure(sn.measure_position_m)
    sos_step = pure(filters.sos_step)
    step = pure(ck.controller_step)
    amplifier = pure(sn.amplifier_output_V)
    sections = sos.shape[0]

    def plant_update(t, x, u, params):  # 50 physics substeps at the held voltage
        T, xi, m = x[:G].copy(), x[G:2 * G].copy(), x[2 * G:2 * G + 2].copy()
        for _ in range(substeps):
            substep(T, xi, m, u[0], groups, body, dt_s)
        return np.concatenate([T, xi, m])

    plant = ct.NonlinearIOSystem(plant_update, lambda t, x, u, params: x[2 * G:2 * G + 1], inputs=["v"],
                                 outputs=["x"], states=2 * G + 2, dt=ts, name="plant")

    def sensor_update(t, x, u, params):
        zi = x.reshape(sections, 2).copy()
        sos_step(sos, zi, measure(sp, u[0], u[1]))
        return zi.ravel()

    def sensor_output(t, x, u, params):
        zi = x.reshape(sections, 2).copy()
        return np.array([sos_step(sos, zi, measure(sp, u[0], u[1]))])

    sensor = ct.NonlinearIOSystem(sensor_update, sensor_output, inputs=["x", "z"], outputs=["y"],
                                  states=2 * sections, dt=ts, name="sensor")

    def ctrl_update(t, x, u, params):
        s = x.copy()
        step(kind, cparams, s, u[0], u[1])
        return s

    def ctrl_output(t, x, u, params):
        return np.array([amplifier(amp, step(kind, cparams, x.copy(), u[0], u[1]))])

    ctrl = ct.NonlinearIOSystem(ctrl_update, ctrl_output, inputs=["y", "r"], outputs=["v"],
                                states=cstate.shape[0], dt=ts, name="controller")
    system = ct.interconnect(
        [plant, sensor, ctrl],
        connections=[["plant.v", "controller.v"], ["sensor.x", "plant.x"], ["controller.y", "sensor.y"]],
        inplist=["controller.r", "sensor.z"], inputs=["r", "z"],
        outlist=["plant.x", "sensor.y", "controller.v"], outputs=["x", "y", "v"], dt=ts, name="closed_loop")
    zi0 = zi_unit * measure(sp, 0.0, 0.0)  # filter in the steady state of the first noise-free reading
    X0 = np.concatenate([temperature, fraction, mech, zi0.ravel(), cstate])
    return system, X0, args


def python_control_run(config, controller="lqr", reference="square", duration_s=1.0, seed=None, noise=True):
    """Run the python-control model; returns (n, 3): true position, filtered position, voltage."""
    import control as ct

    system, X0, _ = python_control_system(config, controller, seed, noise)
    args = loop_args(config, controller, reference, duration_s, seed, noise)
    ref_m, z = args[16], args[17]
    n = ref_m.shape[0]
    ts = config.sim.control_period_s
    U = np.vstack([ref_m, z[:, 0]])
    resp = ct.input_output_response(system, np.arange(n) * ts, U, X0)
    return np.asarray(resp.outputs).T
