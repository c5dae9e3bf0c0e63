"""The batch engine: one closed-loop experiment for N parameter samples at once.

The engine runs the loop of :mod:`smabundle.sim.closed_loop` for ``N`` plant
configurations (samples) in one compiled call, from the same compiled physics:
per control tick and sample it calls :func:`smabundle.plant.bundle.bundle_outputs`
and :func:`smabundle.sim.closed_loop.control_tick` (sensor chain, filters,
controller kernel, amplifier: the very function the single run calls; the filters
started by :func:`~smabundle.sim.closed_loop.filters_start` at the first tick),
then the substeps of the tick in the single run's order
(:func:`smabundle.plant.bundle.prepare_groups` and
:func:`smabundle.plant.bundle.run_prepared`), so every sample is bit-identical to
:func:`smabundle.sim.closed_loop.simulate` of that sample's configuration
(``tests/test_engine.py``).

Layout: the samples are cut into blocks of at most :data:`BLOCK` samples; a
block is one contiguous slab with the sample index innermost (``state[g, s]``,
``groups[g, column, s]``). When every sample of a block has the paper's linear
branches and no stress shift (:func:`smabundle.plant.bundle.is_linear`: the
homogeneous bundle of the benchmarks), the substeps run sample-innermost
(:func:`block_prepare`, :func:`block_substeps`: the plain path of
:func:`~smabundle.plant.bundle.group_advance`, no division, no branch LLVM cannot
if-convert), and the loop over the samples vectorizes. Otherwise (shaped
branches, Clausius-Clapeyron) the branchy step does not vectorize, and each sample
runs the single run's own :func:`~smabundle.plant.bundle.run_prepared` for the
tick. Blocks run in parallel on all cores (``numba.prange``;
``numba.set_num_threads`` to limit them).

What is shared by every sample and what is not:

* per sample: the plant (``pack(config_i)``: ``h``, ``R``, ``T_inf``, the wire
  spread, ...) and the amplifier's supply-current limit (it depends on ``R``);
* shared: the controller (designed once, on the nominal configuration: a
  robustness sweep holds a fixed design against the spread of the plant), the
  sensors and filters, the reference, and the sensor noise (common random
  numbers: every sample sees the same noise sequence, drawn from ``seed`` as
  in the single run, so that differences between samples are the parameters').
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numba
import numpy as np

from ..control import kernels as ck
from ..control.factory import make_controller
from ..errors import ParameterError
from ..params import Config
from ..plant import bundle as pb
from ..plant.thermal import thermal_core
from . import sensors as sn
from .closed_loop import control_tick, draw_noise, filters_start, resolve_run, run_meta
from .filters import butterworth_sos, steady_state_zi
from .references import Reference
from .result import COL, COLUMNS, SimResult

#: samples per block (sample-innermost slab)
BLOCK = 32

N_TRACES = len(COLUMNS)
_T_POWER = COL["power_W"]

#: the trace columns :func:`smabundle.experiments.paper.result_metrics` reads
METRIC_COLUMNS = (
    "reference_m",
    "position_measured_m",
    "force_measured_N",
    "voltage_V",
    "estimation_error_mm",
    "power_W",
)


# ------------------------------------------------------------------- kernels


@numba.njit(cache=True)
def block_prepare(wire_voltage, groups, body, dt_s, coefficients):
    """The constants of the held voltage for every group and sample of a block (``K_*``).

    :func:`smabundle.plant.bundle.prepare_groups` with the sample index innermost:
    ``coefficients[g, K_*, s]`` from :func:`~smabundle.plant.bundle.group_coefficients`.
    """
    G = groups.shape[0]
    B = groups.shape[2]
    for g in range(G):
        for s in range(B):
            c = pb.group_coefficients(
                wire_voltage[s], groups[g, pb.G_RESISTANCE, s], groups[g, pb.G_CONDUCTANCE, s],
                groups[g, pb.G_HEAT_CAPACITY, s], groups[g, pb.G_LATENT, s], body[pb.B_AMBIENT, s],
                groups[g, pb.G_COUNT, s], body[pb.B_AREA, s],
                groups[g, pb.G_RATE_H0, s], groups[g, pb.G_RATE_H1, s], groups[g, pb.G_RATE_H2, s],
                groups[g, pb.G_RATE_C0, s], groups[g, pb.G_RATE_C1, s], groups[g, pb.G_RATE_C2, s], dt_s)
            for j in range(pb.N_COEFFICIENTS):
                coefficients[g, j, s] = c[j]


@numba.njit(cache=True)
def _advance_linear(temperature, fraction, position, groups, body, coefficients, g, s):
    """One group's step of sample ``s`` with the linear branches and no stress shift: the
    numbers of :func:`smabundle.plant.bundle._advance_linear_row` (the single run's path), on
    the sample-innermost slab, so that the loop over the samples vectorizes."""
    t_new, xi_new = thermal_core(
        temperature[g, s], fraction[g, s], groups[g, pb.G_HEAT_CAPACITY, s],
        coefficients[g, pb.K_Q, s], coefficients[g, pb.K_INV_CAP, s], groups[g, pb.G_LATENT, s],
        groups[g, pb.G_AS, s], groups[g, pb.G_AF, s], groups[g, pb.G_MS, s], groups[g, pb.G_MF, s],
        groups[g, pb.G_RATE_H1, s], coefficients[g, pb.K_INV_H1, s],
        groups[g, pb.G_RATE_C1, s], coefficients[g, pb.K_INV_C1, s])
    impulse = pb.group_impulse(
        xi_new, position[s], coefficients[g, pb.K_IMPULSE, s], body[pb.B_REST_STRAIN, s],
        body[pb.B_INV_LENGTH, s], body[pb.B_MAX_STRAIN, s], body[pb.B_E_AUSTENITE, s],
        body[pb.B_E_MARTENSITE, s])
    return t_new, xi_new, impulse


@numba.njit(cache=True)
def block_substeps(temperature, fraction, position, velocity, free, coefficients, load, groups, body,
                   substeps):
    """``substeps`` physics steps of every sample of one block, in place (linear branches, no shift).

    :func:`smabundle.plant.bundle.run_prepared` with the sample index innermost, for
    blocks whose every sample has the paper's linear branches and no stress shift
    (:func:`smabundle.plant.bundle.is_linear`): per substep and group the plain path of
    :func:`~smabundle.plant.bundle.group_advance` for every sample (same arguments, same
    order), the impulses summed per sample over the groups in order (Eq. 30), then
    :func:`~smabundle.plant.bundle.load_update` (Eq. 31) for every sample. No division,
    no branch LLVM cannot if-convert: the loops over the samples vectorize. With one
    group the three loops are one.

    Parameters
    ----------
    temperature, fraction : ndarray, shape (G, B)
        Per-group wire temperature (C) and austenite fraction; updated.
    position, velocity : ndarray, shape (B,)
        Load displacement (m) and velocity (m/s) per sample; updated.
    free : ndarray, shape (B,)
        Scratch: ``m v0 + dt (F_t - m g)`` (N s).
    coefficients : ndarray, shape (G, N_COEFFICIENTS, B)
        From :func:`block_prepare`.
    load : ndarray, shape (4, B)
        :func:`~smabundle.plant.bundle.load_constants` per sample.
    groups : ndarray, shape (G, N_GROUP_COLUMNS, B)
    body : ndarray, shape (N_BODY, B)
    substeps : int
    """
    G = temperature.shape[0]
    B = temperature.shape[1]
    inv_m = load[0]
    dt_inv_m = load[1]
    limit = load[2]
    dt_mg = load[3]
    mass = body[pb.B_MASS]
    if G == 1:
        for _ in range(substeps):
            for s in range(B):
                t_new, xi_new, impulse = _advance_linear(temperature, fraction, position, groups, body,
                                                         coefficients, 0, s)
                temperature[0, s] = t_new
                fraction[0, s] = xi_new
                x1, v1 = pb.load_update(position[s], (mass[s] * velocity[s] - dt_mg[s]) + impulse,
                                        inv_m[s], dt_inv_m[s], limit[s])
                position[s] = x1
                velocity[s] = v1
        return
    for _ in range(substeps):
        for s in range(B):
            free[s] = mass[s] * velocity[s] - dt_mg[s]
        for g in range(G):
            for s in range(B):
                t_new, xi_new, impulse = _advance_linear(temperature, fraction, position, groups, body,
                                                         coefficients, g, s)
                temperature[g, s] = t_new
                fraction[g, s] = xi_new
                free[s] += impulse  # Eq. (30)
        for s in range(B):
            x1, v1 = pb.load_update(position[s], free[s], inv_m[s], dt_inv_m[s], limit[s])  # Eq. (31)
            position[s] = x1
            velocity[s] = v1


@numba.njit(cache=True)
def run_block(groups, body, groups_rows, body_rows, amp, temperature, fraction, mech,
              sp, sos, zi_unit, zi, kind, cparams, cstate, reference_m, noise,
              substeps, dt_s, slots, traces):
    """Run one experiment for one block of ``B`` samples; fills ``traces[s, k, :]``.

    Parameters
    ----------
    groups : ndarray, shape (G, N_GROUP_COLUMNS, B)
        Packed wire groups, sample innermost (for the substeps).
    body : ndarray, shape (N_BODY, B)
    groups_rows : ndarray, shape (B, G, N_GROUP_COLUMNS)
        The same, one :func:`~smabundle.plant.bundle.pack` array per sample (for the outputs).
    body_rows : ndarray, shape (B, N_BODY)
    amp : ndarray, shape (B, N_AMP_PARAMS)
        Amplifier parameters per sample.
    temperature, fraction : ndarray, shape (G, B); mech : ndarray, shape (2, B)
        Rest state (:func:`~smabundle.plant.bundle.rest_state`), updated.
    sp, sos, zi_unit : ndarray
        Shared sensor parameters and filter sections.
    zi : ndarray, shape (B, N_CHANNELS, sections, 2)
        Filter states per sample.
    kind, cparams : int, ndarray
        Shared controller.
    cstate : ndarray, shape (B, state size)
        Controller state per sample; reset here.
    reference_m : ndarray, shape (n,); noise : ndarray, shape (n, 3)
        Shared reference and standard normal numbers.
    substeps : int; dt_s : float
    slots : ndarray of int64, shape (N_TRACES,)
        Column of ``traces`` for every trace of :data:`~smabundle.sim.result.COLUMNS`, -1: not kept.
    traces : ndarray, shape (B, n, kept columns)
    """
    n = reference_m.shape[0]
    B = temperature.shape[1]
    G = temperature.shape[0]
    coefficients = np.zeros((G, pb.N_COEFFICIENTS, B))
    sample_coefficients = np.zeros((B, G, pb.N_COEFFICIENTS))
    load = np.zeros((4, B))
    linear = True
    for s in range(B):
        lc = pb.load_constants(body[:, s], dt_s)
        for j in range(4):
            load[j, s] = lc[j]
        if (body[pb.B_SHAPED, s] != 0.0 or body[pb.B_INV_CC_AUSTENITE, s] != 0.0
                or body[pb.B_INV_CC_MARTENSITE, s] != 0.0):
            linear = False
    pout = np.zeros(pb.N_OUTPUTS)
    meas = np.zeros(6)
    t1 = np.zeros(G)
    f1 = np.zeros(G)
    m1 = np.zeros(2)
    voltage = np.zeros(B)
    wire_voltage = np.zeros(B)
    force = np.zeros(B)
    values = np.zeros(N_TRACES)
    for s in range(B):
        ck.controller_reset(kind, cparams, cstate[s])
    position = mech[pb.M_POSITION]
    velocity = mech[pb.M_VELOCITY]
    for k in range(n):
        for s in range(B):
            grow = groups_rows[s]
            brow = body_rows[s]
            for g in range(G):
                t1[g] = temperature[g, s]
                f1[g] = fraction[g, s]
            m1[0] = mech[0, s]
            m1[1] = mech[1, s]
            pb.bundle_outputs(t1, f1, m1, voltage[s], grow, brow, pout)
            zs = zi[s]
            if k == 0:  # filters start in the steady state of the first noise-free readings
                filters_start(pout, sp, zi_unit, zs)
            v = control_tick(k, pout, sp, sos, zs, amp[s], kind, cparams, cstate[s], noise,
                             reference_m, meas, values)
            voltage[s] = v
            wire_voltage[s] = v / brow[pb.B_SERIES]
            values[_T_POWER] = pb.bundle_power_W(v, grow, brow)
            row = traces[s, k]
            for c in range(N_TRACES):
                j = slots[c]
                if j >= 0:
                    row[j] = values[c]
        if linear:  # sample-innermost, vectorized
            block_prepare(wire_voltage, groups, body, dt_s, coefficients)
            block_substeps(temperature, fraction, position, velocity, force, coefficients, load, groups,
                           body, substeps)
        else:  # shaped branches or a stress shift: sample by sample, the single run's very calls
            for s in range(B):
                pb.prepare_groups(voltage[s], groups_rows[s], body_rows[s], dt_s, sample_coefficients[s])
                pb.run_prepared(temperature[:, s], fraction[:, s], mech[:, s], groups_rows[s], body_rows[s],
                                sample_coefficients[s], dt_s, substeps)


@numba.njit(cache=True, parallel=True)
def run_blocks(groups, body, groups_rows, body_rows, amp, temperature, fraction, mech,
               sp, sos, zi_unit, zi, kind, cparams, cstate, reference_m, noise,
               substeps, dt_s, slots, traces):
    """:func:`run_block` for every block ``b`` (leading axis of every per-sample array), in parallel."""
    for b in numba.prange(groups.shape[0]):
        run_block(groups[b], body[b], groups_rows[b], body_rows[b], amp[b], temperature[b],
                  fraction[b], mech[b], sp, sos, zi_unit, zi[b], kind, cparams, cstate[b],
                  reference_m, noise, substeps, dt_s, slots, traces[b])


@numba.njit(cache=True)
def run_blocks_serial(groups, body, groups_rows, body_rows, amp, temperature, fraction, mech,
                      sp, sos, zi_unit, zi, kind, cparams, cstate, reference_m, noise,
                      substeps, dt_s, slots, traces):
    """:func:`run_blocks` in this thread only (for worker processes and Dask tasks, whose
    parallelism is across tasks: no numba thread pool is entered)."""
    for b in range(groups.shape[0]):
        run_block(groups[b], body[b], groups_rows[b], body_rows[b], amp[b], temperature[b],
                  fraction[b], mech[b], sp, sos, zi_unit, zi[b], kind, cparams, cstate[b],
                  reference_m, noise, substeps, dt_s, slots, traces[b])


# ------------------------------------------------------------------- Python side


def _controller(controller, config: Config):
    if isinstance(controller, str):
        return make_controller(controller, config)
    ts = config.sim.control_period_s
    if abs(controller.Ts_s - ts) > 1e-12:
        raise ParameterError(f"controller Ts_s={controller.Ts_s!r} s does not match the control period {ts!r} s")
    return controller


def _check_compatible(base: Config, config: Config, i: int) -> None:
    """Samples may differ in the plant, not in what the shared parts are built from."""
    for section in ("sim", "sensors"):
        if getattr(config, section) != getattr(base, section):
            raise ParameterError(
                f"sample {i}: the {section} section differs from sample 0's; a batch shares its "
                f"{section} settings (vary the plant, the load and the thermal conditions only)"
            )
    if config.spread.groups != base.spread.groups:
        raise ParameterError(
            f"sample {i}: spread.groups={config.spread.groups} differs from sample 0's "
            f"{base.spread.groups}; a batch needs one group count"
        )
    for name in ("amplifier_gain", "voltage_limit_V"):
        if getattr(config.rig, name) != getattr(base.rig, name):
            raise ParameterError(f"sample {i}: rig.{name} differs from sample 0's; the controller is shared")


@dataclass
class BatchPlan:
    """Everything a batch run needs, packed once (parameters only, no traces).

    Build it with :func:`plan_batch`; run slices of it with :meth:`run`.
    """

    configs: list
    controller: Any
    reference: Reference
    n_ticks: int
    period_s: float
    seed: int
    noise: bool
    groups_rows: np.ndarray  # (S, G, N_GROUP_COLUMNS)
    body_rows: np.ndarray  # (S, N_BODY)
    amp: np.ndarray  # (S, N_AMP_PARAMS)
    sp: np.ndarray
    sos: np.ndarray
    zi_unit: np.ndarray
    reference_m: np.ndarray
    noise_z: np.ndarray
    substeps: int
    dt_s: float
    meta: dict = field(default_factory=dict)

    @property
    def samples(self) -> int:
        return self.groups_rows.shape[0]

    def run(self, start: int = 0, stop: int | None = None, columns: Sequence[str] | None = None,
            block: int = BLOCK, parallel: bool = True) -> np.ndarray:
        """Run samples ``start:stop``; return their traces, shape (stop - start, n, len(columns)).

        Parameters
        ----------
        start, stop : int
            Sample range (default: all).
        columns : sequence of str, optional
            Trace columns to keep (default: all of :data:`~smabundle.sim.result.COLUMNS`).
        block : int
            Samples per block (sample-innermost slab).
        parallel : bool
            Run the blocks on numba's threads (every core); False: in this thread only.
        """
        stop = self.samples if stop is None else stop
        if not 0 <= start < stop <= self.samples:
            raise ParameterError(f"sample range {start}:{stop} must lie within 0:{self.samples} and be non-empty")
        cols = COLUMNS if columns is None else tuple(columns)
        slots = np.full(N_TRACES, -1, dtype=np.int64)
        for j, name in enumerate(cols):
            if name not in COL:
                raise ParameterError(f"trace column {name!r} is not known; expected one of {', '.join(COLUMNS)}")
            slots[COL[name]] = j
        count = stop - start
        threads = numba.get_num_threads() if parallel else 1
        B = max(1, min(int(block), math.ceil(count / threads)))
        nb = math.ceil(count / B)
        idx = np.minimum(np.arange(nb * B) + start, stop - 1)  # pad with copies of the last sample
        g_rows = self.groups_rows[idx]  # (nb*B, G, C)
        b_rows = self.body_rows[idx]
        G = g_rows.shape[1]
        groups_rows = np.ascontiguousarray(g_rows.reshape(nb, B, G, pb.N_GROUP_COLUMNS))
        body_rows = np.ascontiguousarray(b_rows.reshape(nb, B, pb.N_BODY))
        groups = np.ascontiguousarray(groups_rows.transpose(0, 2, 3, 1))  # (nb, G, C, B)
        body = np.ascontiguousarray(body_rows.transpose(0, 2, 1))  # (nb, N_BODY, B)
        amp = np.ascontiguousarray(self.amp[idx].reshape(nb, B, sn.N_AMP_PARAMS))
        temperature = np.broadcast_to(body[:, pb.B_AMBIENT, None, :], (nb, G, B)).copy()  # rest_state
        fraction = groups[:, :, pb.G_FRACTION0, :].copy()
        mech = np.zeros((nb, 2, B))
        zi = np.zeros((nb, B, sn.N_CHANNELS) + self.zi_unit.shape)
        cstate = np.zeros((nb, B, self.controller.state.shape[0]))
        n = self.n_ticks
        traces = np.zeros((nb, B, n, len(cols)))
        kernel = run_blocks if parallel else run_blocks_serial
        kernel(groups, body, groups_rows, body_rows, amp, temperature, fraction, mech,
                   self.sp, self.sos, self.zi_unit, zi, int(self.controller.kind),
                   np.ascontiguousarray(self.controller.params, dtype=np.float64), cstate,
                   self.reference_m, self.noise_z, self.substeps, self.dt_s, slots, traces)
        return traces.reshape(nb * B, n, len(cols))[:count]

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.n_ticks) * self.period_s

    def result(self, traces_row: np.ndarray, i: int, columns: Sequence[str] | None = None) -> SimResult:
        """A :class:`SimResult` for sample ``i`` from its traces (missing columns are NaN)."""
        cols = COLUMNS if columns is None else tuple(columns)
        if cols == COLUMNS:
            full = np.ascontiguousarray(traces_row)
        else:
            full = np.full((self.n_ticks, N_TRACES), np.nan)
            for j, name in enumerate(cols):
                full[:, COL[name]] = traces_row[:, j]
        meta = dict(self.meta)
        meta["config"] = self.configs[i].to_dict()
        meta["sample"] = i
        return SimResult(time_s=self.time_s, traces=full, meta=meta)


def plan_batch(
    configs: Sequence[Config],
    controller="lqr",
    reference: str | Reference = "step:1",
    duration_s: float | None = None,
    seed: int | None = None,
    noise: bool = True,
    design_config: Config | None = None,
) -> BatchPlan:
    """Pack ``configs`` (one per sample) for :meth:`BatchPlan.run`.

    Parameters
    ----------
    configs : sequence of Config
        One configuration per sample. They may differ in the plant (wire, bundle,
        thermal, load, spread values); ``sim``, ``sensors``, ``spread.groups`` and the
        amplifier gain and voltage limit must be the same.
    controller : {"lqr", "h2", "pid"} or a controller object
        Built once, on ``design_config`` (default: ``configs[0]``), and shared.
    reference, duration_s, seed, noise
        As for :func:`smabundle.sim.closed_loop.simulate` (the noise is shared).
    design_config : Config, optional
        The nominal configuration the controller is designed on.

    Returns
    -------
    BatchPlan
    """
    configs = list(configs)
    if not configs:
        raise ParameterError("a batch needs at least one configuration")
    base = configs[0]
    for i, c in enumerate(configs[1:], start=1):
        _check_compatible(base, c, i)
    ref, n, seed = resolve_run(base, reference, duration_s, seed)
    ts = base.sim.control_period_s
    ctrl = _controller(controller, design_config if design_config is not None else base)

    S = len(configs)
    packed = [pb.pack(c) for c in configs]
    G = packed[0].groups.shape[0]
    groups_rows = np.empty((S, G, pb.N_GROUP_COLUMNS))
    body_rows = np.empty((S, pb.N_BODY))
    amp = np.empty((S, sn.N_AMP_PARAMS))
    for i, (c, p) in enumerate(zip(configs, packed)):
        groups_rows[i] = p.groups
        body_rows[i] = p.body
        amp[i] = sn.amplifier_params(c)
    sos = butterworth_sos(base.sensors.filter_cutoff_Hz, base.sim.control_rate_Hz, base.sensors.filter_order)
    meta = run_meta(ctrl, ref, n, ts, seed, noise, "nonlinear")
    return BatchPlan(
        configs=configs, controller=ctrl, reference=ref, n_ticks=n, period_s=ts, seed=seed,
        noise=bool(noise), groups_rows=groups_rows, body_rows=body_rows, amp=amp,
        sp=sn.sensor_params(base, seed, noise), sos=sos, zi_unit=steady_state_zi(sos),
        reference_m=np.ascontiguousarray(ref.sample_m(n * ts, ts)[:n]),
        noise_z=draw_noise(n, seed) if noise else np.zeros((n, sn.N_CHANNELS)),
        substeps=int(base.sim.substeps), dt_s=float(base.sim.substep_s), meta=meta,
    )


def simulate_batch(
    configs: Sequence[Config],
    controller="lqr",
    reference: str | Reference = "step:1",
    duration_s: float | None = None,
    seed: int | None = None,
    noise: bool = True,
    design_config: Config | None = None,
) -> list[SimResult]:
    """Run one experiment for every configuration; one :class:`SimResult` per sample.

    Sample ``i`` equals ``simulate(configs[i], ctrl, reference, duration_s, seed,
    noise)`` with ``ctrl`` the shared controller (bit for bit). Keeps every trace
    (``n x 12`` floats per sample); for many samples use :func:`plan_batch` and
    :meth:`BatchPlan.run` in chunks with the columns you need.
    """
    plan = plan_batch(configs, controller, reference, duration_s, seed, noise, design_config)
    traces = plan.run()
    return [plan.result(traces[i], i) for i in range(plan.samples)]
