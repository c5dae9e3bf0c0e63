"""The compiled closed loop: one numba kernel runs a whole experiment.

Per control tick ``k`` (period ``Ts = 1 / sim.control_rate_Hz``):

1. the plant outputs at ``t_k`` (displacement, reaction force, current);
2. the sensor chain: transducer, load cell and shunt with their noise, then the
   Butterworth filters (:mod:`smabundle.sim.sensors`, :mod:`smabundle.sim.filters`);
3. the controller kernel on the filtered displacement and the reference
   (:func:`smabundle.control.kernels.controller_step`), giving a bundle voltage;
4. the amplifier (supply limits), then ``sim.substeps`` physics substeps of the
   plant at that voltage (:func:`smabundle.plant.bundle.bundle_substep`; the
   constants of the held voltage computed once per tick by
   :func:`~smabundle.plant.bundle.prepare_groups`, the substeps by
   :func:`~smabundle.plant.bundle.run_prepared`).

Everything the kernel touches is a float64 array (plant parameters and state,
sensor and amplifier parameters, filter states, controller parameters and
state, the reference, the pre-drawn standard normal noise, the trace array), so
a batch engine can add a leading sample dimension and loop over it.

Two plant models share the loop: ``PLANT_NONLINEAR`` (the bundle physics) and
``PLANT_LINEAR`` (the discrete design model of Eq. 14 itself, ``x[n+1] = Ad x +
Bd u``, ``y_o = Cd x - C T'``; force fixed at ``m g``; it starts at its 0 mm
point ``x = T'``), the latter for checking the controller against its own design.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..errors import ParameterError
from ..params import Config
from ..plant import bundle as pb
from ..control import kernels as ck
from ..control.factory import make_controller
from . import sensors as sn
from .filters import butterworth_sos, sos_reset, steady_state_zi
from .references import Reference, parse_reference
from .result import COL, COLUMNS, SimResult

PLANT_NONLINEAR = 0
PLANT_LINEAR = 1
PLANTS = {"nonlinear": PLANT_NONLINEAR, "linear": PLANT_LINEAR}

# linear plant parameters (first-order design model)
LP_AD = 0
LP_BD = 1
LP_CD_MM = 2
LP_OFFSET_MM = 3
LP_GAIN = 4
LP_WEIGHT_N = 5
LP_RESISTANCE = 6
N_LINEAR_PARAMS = 7

# trace column indices (numba sees them as globals)
_T_REF = COL["reference_m"]
_T_POS = COL["position_m"]
_T_POS_MEAS = COL["position_measured_m"]
_T_FORCE = COL["force_N"]
_T_FORCE_MEAS = COL["force_measured_N"]
_T_CURRENT = COL["current_measured_A"]
_T_V_REQ = COL["voltage_request_V"]
_T_V = COL["voltage_V"]
_T_TEMP = COL["temperature_C"]
_T_FRAC = COL["austenite_fraction"]
_T_EST = COL["estimation_error_mm"]
_T_POWER = COL["power_W"]
N_TRACES = len(COLUMNS)


@numba.njit(cache=True)
def _plant_outputs(plant_kind, groups, body, temperature, fraction, mech, lin, lin_state, voltage_V, pout):
    if plant_kind == PLANT_NONLINEAR:
        pb.bundle_outputs(temperature, fraction, mech, voltage_V, groups, body, pout)
    else:
        pout[pb.O_DISPLACEMENT] = (lin[LP_CD_MM] * lin_state[0] - lin[LP_OFFSET_MM]) * 1e-3  # Eq. (39)
        pout[pb.O_VELOCITY] = 0.0
        pout[pb.O_FORCE] = lin[LP_WEIGHT_N]
        pout[pb.O_TEMPERATURE] = body[pb.B_AMBIENT] + lin_state[0]
        pout[pb.O_FRACTION] = 0.0
        pout[pb.O_CURRENT] = voltage_V / lin[LP_RESISTANCE]
        pout[pb.O_POWER] = voltage_V * voltage_V / lin[LP_RESISTANCE]


@numba.njit(cache=True)
def filters_start(pout, sp, zi_unit, zi):
    """Start the three filters in the steady state of the noise-free readings of ``pout``."""
    sos_reset(zi[sn.CH_POSITION], zi_unit, sn.measure_position_m(sp, pout[pb.O_DISPLACEMENT], 0.0))
    sos_reset(zi[sn.CH_FORCE], zi_unit, sn.measure_force_N(sp, pout[pb.O_FORCE], 0.0))
    sos_reset(zi[sn.CH_CURRENT], zi_unit, sn.measure_current_A(sp, pout[pb.O_CURRENT], 0.0))


@numba.njit(cache=True)
def control_tick(k, pout, sp, sos, zi, amp, kind, cparams, cstate, noise, reference_m, meas, row):
    """One control tick after the plant outputs ``pout`` of tick ``k``; returns the bundle voltage (V).

    The sensor chain with its filters, the controller kernel and the amplifier;
    fills ``row`` (columns of :data:`~smabundle.sim.result.COLUMNS`) except
    ``power_W``. Shared by :func:`run_closed_loop` and the batch engine
    (:mod:`smabundle.sim.engine`), so both run the same tick. The caller starts
    the filters at ``k = 0`` (:func:`filters_start`; kept out of this function
    so that LLVM inlines the whole tick: 2.7x faster).
    """
    sn.sensor_tick(sp, sos, zi, pout[pb.O_DISPLACEMENT], pout[pb.O_FORCE], pout[pb.O_CURRENT],
                   noise[k, 0], noise[k, 1], noise[k, 2], meas)
    request = ck.controller_step(kind, cparams, cstate, meas[3], reference_m[k])
    voltage = sn.amplifier_output_V(amp, request)
    row[_T_REF] = reference_m[k]
    row[_T_POS] = pout[pb.O_DISPLACEMENT]
    row[_T_POS_MEAS] = meas[3]
    row[_T_FORCE] = pout[pb.O_FORCE]
    row[_T_FORCE_MEAS] = meas[4]
    row[_T_CURRENT] = meas[5]
    row[_T_V_REQ] = request
    row[_T_V] = voltage
    row[_T_TEMP] = pout[pb.O_TEMPERATURE]
    row[_T_FRAC] = pout[pb.O_FRACTION]
    row[_T_EST] = ck.controller_estimation_error_mm(kind, cparams, cstate)
    return voltage


@numba.njit(cache=True)
def run_closed_loop(
    plant_kind, groups, body, temperature, fraction, mech, lin, lin_state,
    amp, sp, sos, zi_unit, zi,
    kind, cparams, cstate,
    reference_m, noise, substeps, dt_s, traces,
):
    """Run one experiment; fills ``traces[k, :]`` (columns of :data:`~smabundle.sim.result.COLUMNS`).

    Parameters
    ----------
    plant_kind : int
        ``PLANT_NONLINEAR`` or ``PLANT_LINEAR``.
    groups, body : ndarray
        Packed bundle (:func:`smabundle.plant.bundle.pack`).
    temperature, fraction, mech : ndarray
        Bundle state (:func:`smabundle.plant.bundle.rest_state`), updated in place.
    lin, lin_state : ndarray
        Linear plant parameters (``LP_*``) and state ``[x]`` (K above ambient), updated.
    amp, sp : ndarray
        Amplifier and sensor parameters (:mod:`smabundle.sim.sensors`).
    sos, zi_unit, zi : ndarray
        Filter sections, unit steady state, and the states ``zi[channel]``.
    kind, cparams, cstate
        Controller kind and arrays (:mod:`smabundle.control.kernels`); the state
        is reset here.
    reference_m : ndarray, shape (n,)
    noise : ndarray, shape (n, 3)
        Standard normal numbers for the position, force and current channels.
    substeps : int
        Physics substeps per control period.
    dt_s : float
        Physics substep, s.
    traces : ndarray, shape (n, N_TRACES)
        Output.
    """
    n = reference_m.shape[0]
    pout = np.zeros(pb.N_OUTPUTS)
    meas = np.zeros(6)
    ck.controller_reset(kind, cparams, cstate)
    voltage = 0.0
    ts = dt_s * substeps
    coefficients = np.empty((groups.shape[0], pb.N_COEFFICIENTS))
    for k in range(n):
        _plant_outputs(plant_kind, groups, body, temperature, fraction, mech, lin, lin_state, voltage, pout)
        if k == 0:  # filters start in the steady state of the first noise-free readings
            filters_start(pout, sp, zi_unit, zi)
        row = traces[k]
        voltage = control_tick(k, pout, sp, sos, zi, amp, kind, cparams, cstate, noise, reference_m, meas, row)

        if plant_kind == PLANT_NONLINEAR:
            row[_T_POWER] = pb.bundle_power_W(voltage, groups, body)
            # the constants of the held voltage once, then the substeps (bit for bit
            # ``substeps`` calls of bundle_substep)
            pb.prepare_groups(voltage, groups, body, dt_s, coefficients)
            pb.run_prepared(temperature, fraction, mech, groups, body, coefficients, dt_s, substeps)
        else:
            command = voltage / lin[LP_GAIN]
            row[_T_POWER] = voltage * voltage / lin[LP_RESISTANCE]
            lin_state[0] = lin[LP_AD] * lin_state[0] + lin[LP_BD] * command * command  # Eq. (14)
    return ts


def linear_plant_params(design, config: Config) -> np.ndarray:
    """Parameters of the linear design model as a plant (``LP_*``), from a first-order design."""
    Ad = np.asarray(design.Ad, dtype=np.float64).reshape(-1)
    if Ad.size != 1:
        raise ParameterError(f"the linear plant needs a first-order design, got {Ad.size} states")
    lin = np.zeros(N_LINEAR_PARAMS)
    lin[LP_AD] = Ad[0]
    lin[LP_BD] = float(np.asarray(design.Bd).reshape(-1)[0])
    lin[LP_CD_MM] = float(np.asarray(design.Cd).reshape(-1)[0])
    lin[LP_OFFSET_MM] = lin[LP_CD_MM] * float(design.T_prime_C)  # Eq. (39): C T'
    lin[LP_GAIN] = float(design.amplifier_gain)
    lin[LP_WEIGHT_N] = config.load.mass_kg * config.load.gravity_m_per_s2
    lin[LP_RESISTANCE] = config.bundle_resistance_ohm
    return lin


def draw_noise(n: int, seed: int) -> np.ndarray:
    """The run's standard normal numbers, shape (n, 3), from ``seed``."""
    return np.random.default_rng([int(seed), 0xC105ED]).standard_normal((n, sn.N_CHANNELS))



def resolve_run(config: Config, reference, duration_s, seed):
    """The reference, the number of control ticks and the noise seed of one run.

    ``reference`` is a spec string or a :class:`Reference`; ``duration_s=None`` takes the
    reference's default; ``seed=None`` takes ``config.sensors.seed``. A duration that is not
    a positive number of seconds, or shorter than two control periods, is refused.
    """
    ref = parse_reference(reference) if isinstance(reference, str) else reference
    duration = ref.default_duration_s if duration_s is None else duration_s
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) or duration <= 0:
        raise ParameterError(f"duration_s={duration_s!r} must be a positive number of seconds")
    ts = config.sim.control_period_s
    n = int(round(duration / ts))
    if n < 2:
        raise ParameterError(f"duration_s={duration!r} must cover at least two control periods of {ts:g} s")
    return ref, n, (config.sensors.seed if seed is None else int(seed))



def run_meta(controller, ref: Reference, n: int, ts: float, seed: int, noise: bool, plant: str) -> dict:
    """The ``SimResult.meta`` of a run of ``n`` ticks of ``ts`` s (without its configuration)."""
    return {
        "controller": getattr(controller, "name", type(controller).__name__),
        "reference": ref.spec,
        "reference_kind": ref.kind,
        "plateaus": [list(p) for p in ref.plateaus(n * ts)],
        "duration_s": n * ts,
        "period_s": ts,
        "seed": seed,
        "noise": bool(noise),
        "plant": plant,
    }


def simulate(
    config: Config,
    controller="lqr",
    reference: str | Reference = "step:1",
    duration_s: float | None = None,
    seed: int | None = None,
    noise: bool = True,
    plant: str = "nonlinear",
    design=None,
) -> SimResult:
    """Run one closed-loop experiment on the simulated rig.

    Parameters
    ----------
    config : Config
    controller : {"lqr", "h2", "pid"} or a controller object
        A name for :func:`smabundle.control.make_controller`, or an
        :class:`~smabundle.control.ObserverServo` / :class:`~smabundle.control.PID`
        (its ``params`` are used; its state is left alone).
    reference : str or Reference
        ``step:A``, ``staircase``, ``square``, ``csv:FILE`` (see
        :mod:`smabundle.sim.references`).
    duration_s : float, optional
        Run length, s (the reference's default when omitted).
    seed : int, optional
        Seed of the sensor noise and linearity error (``config.sensors.seed``).
    noise : bool
        False: ideal sensors (no noise, no transducer linearity error).
    plant : {"nonlinear", "linear"}
        The bundle physics, or the controller's own linear design model.
    design : ControllerDesign, optional
        Passed to :func:`make_controller`; needed for ``plant="linear"`` with a PID.

    Returns
    -------
    SimResult
    """
    if plant not in PLANTS:
        raise ParameterError(f"plant={plant!r} is not known; expected one of {', '.join(PLANTS)}")
    ref, n, seed = resolve_run(config, reference, duration_s, seed)
    ts = config.sim.control_period_s

    if isinstance(controller, str):
        ctrl = make_controller(controller, config, design=design)
    else:
        ctrl = controller
        if abs(ctrl.Ts_s - ts) > 1e-12:
            raise ParameterError(f"controller Ts_s={ctrl.Ts_s!r} s does not match the control period {ts!r} s")
    cparams = np.ascontiguousarray(ctrl.params, dtype=np.float64)
    cstate = np.zeros_like(ctrl.state)

    packed = pb.pack(config)
    temperature, fraction, mech = pb.rest_state(packed)
    if plant == "linear":
        lin_design = design if design is not None else getattr(ctrl, "design", None)
        if lin_design is None:
            raise ParameterError("plant='linear' needs a design (pass design= or an observer-based controller)")
        lin = linear_plant_params(lin_design, config)
    else:
        lin = np.zeros(N_LINEAR_PARAMS)
        lin[LP_GAIN] = 1.0
        lin[LP_RESISTANCE] = 1.0
    lin_state = np.zeros(1)
    if plant == "linear":
        lin_state[0] = float(lin_design.T_prime_C)  # start at the model's 0 mm point, y_o = 0

    amp = sn.amplifier_params(config)
    sp = sn.sensor_params(config, seed, noise)
    sos = butterworth_sos(config.sensors.filter_cutoff_Hz, config.sim.control_rate_Hz, config.sensors.filter_order)
    zi_unit = steady_state_zi(sos)
    zi = np.zeros((sn.N_CHANNELS,) + zi_unit.shape)
    ref_m = np.ascontiguousarray(ref.sample_m(n * ts, ts)[:n])
    z = draw_noise(n, seed) if noise else np.zeros((n, sn.N_CHANNELS))
    traces = np.zeros((n, N_TRACES))
    run_closed_loop(
        PLANTS[plant], packed.groups, packed.body, temperature, fraction, mech, lin, lin_state,
        amp, sp, sos, zi_unit, zi, int(ctrl.kind), cparams, cstate,
        ref_m, z, int(config.sim.substeps), float(config.sim.substep_s), traces,
    )
    meta = run_meta(ctrl, ref, n, ts, seed, noise, plant)
    meta["config"] = config.to_dict()
    return SimResult(time_s=np.arange(n) * ts, traces=traces, meta=meta)
