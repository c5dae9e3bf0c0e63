"""The fixed-rate real-time loop: deadlines without drift, overruns counted, safety first.

Tick ``k`` is due at ``t0 + k T`` (each deadline is the previous one plus the period ``T``;
computing it from ``k`` keeps float rounding from accumulating). Per tick:

1. wait until the deadline (the clock sleeps, then spins); the lateness is the tick's
   *period error*;
2. a SIGINT/SIGTERM seen since the last tick ends the run (0 V, this tick);
3. ``backend.read()`` (a backend with an optional ``tick_started(late_s)`` hears first how
   late the tick began, so it can shorten its wait); the raw sample is checked by the
   :class:`~smabundle.rt.safety.SafetyMonitor`;
4. the sensor filters and the controller run (*compute time*), the command is clamped to 0-30 V;
5. ``backend.write(command)``; the row is appended to the log;
6. if the work ran past the next deadline, that deadline is *overrun*: it is skipped (the
   loop resumes at the first deadline still ahead, the tick numbers of the skipped ones are
   missing from the log) and counted; ``max_consecutive_overruns`` overrun ticks in a row are
   a fault (0 disables the fault).

Any fault writes 0 V in the tick that detects it, writes the fault record, flushes the log
and ends the run; ``close()`` runs in every case.
"""

from __future__ import annotations

import gc
import math
import signal as _signal
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import ConfigError
from .backends.base import Backend

from .safety import EXIT_OK, Fault, FaultError, SafetyLimits, SafetyMonitor, SignalGuard

#: The fastest rate the loop accepts, Hz.
MAX_RATE_HZ = 1000.0


def check_rate(rate_hz: float) -> float:
    """Validate a loop rate (0 < rate <= 1 kHz), Hz."""
    try:
        r = float(rate_hz)
    except (TypeError, ValueError):
        raise ConfigError(f"rate_hz={rate_hz!r} must be a number of Hz") from None
    if not math.isfinite(r) or r <= 0:
        raise ConfigError(f"rate_hz={rate_hz!r} must be a positive number of Hz")
    if r > MAX_RATE_HZ:
        raise ConfigError(
            f"rate_hz={rate_hz!r} exceeds the real-time loop's maximum of {MAX_RATE_HZ:.0f} Hz"
        )
    return r


def _percentile(x: np.ndarray, q: float) -> float:
    return float(np.percentile(x, q)) if x.size else math.nan


@dataclass(frozen=True)
class TimingReport:
    """Timing of a run, s. Period error is the lateness of each tick's start."""

    ticks: int
    overruns: int
    max_consecutive_overruns: int
    rate_hz: float
    period_error_p50_s: float
    period_error_p99_s: float
    period_error_p999_s: float
    period_error_max_s: float
    compute_p50_s: float
    compute_p99_s: float
    compute_max_s: float
    busy_p50_s: float
    busy_p99_s: float
    busy_max_s: float

    @classmethod
    def from_arrays(cls, period_error_s, compute_s, busy_s, overruns: int, max_consecutive: int, rate_hz: float):
        pe = np.asarray(period_error_s, dtype=float)
        cp = np.asarray(compute_s, dtype=float)
        bs = np.asarray(busy_s, dtype=float)
        pe, cp, bs = pe[np.isfinite(pe)], cp[np.isfinite(cp)], bs[np.isfinite(bs)]
        return cls(
            ticks=int(pe.size),
            overruns=int(overruns),
            max_consecutive_overruns=int(max_consecutive),
            rate_hz=float(rate_hz),
            period_error_p50_s=_percentile(pe, 50),
            period_error_p99_s=_percentile(pe, 99),
            period_error_p999_s=_percentile(pe, 99.9),
            period_error_max_s=float(pe.max()) if pe.size else math.nan,
            compute_p50_s=_percentile(cp, 50),
            compute_p99_s=_percentile(cp, 99),
            compute_max_s=float(cp.max()) if cp.size else math.nan,
            busy_p50_s=_percentile(bs, 50),
            busy_p99_s=_percentile(bs, 99),
            busy_max_s=float(bs.max()) if bs.size else math.nan,
        )

    @property
    def overrun_fraction(self) -> float:
        total = self.ticks + self.overruns
        return self.overruns / total if total else 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d["overrun_fraction"] = self.overrun_fraction
        return d

    def format(self) -> str:
        us = 1e6
        return (
            f"timing: {self.ticks} ticks at {self.rate_hz:g} Hz, {self.overruns} overruns "
            f"({100 * self.overrun_fraction:.3f} %, at most {self.max_consecutive_overruns} in a row)\n"
            f"  period error  p50 {self.period_error_p50_s * us:8.1f} us  p99 {self.period_error_p99_s * us:8.1f} us"
            f"  p99.9 {self.period_error_p999_s * us:8.1f} us  max {self.period_error_max_s * us:8.1f} us\n"
            f"  compute       p50 {self.compute_p50_s * us:8.1f} us  p99 {self.compute_p99_s * us:8.1f} us"
            f"  max {self.compute_max_s * us:8.1f} us\n"
            f"  tick (I/O+compute) p50 {self.busy_p50_s * us:8.1f} us  p99 {self.busy_p99_s * us:8.1f} us"
            f"  max {self.busy_max_s * us:8.1f} us"
        )


@dataclass(frozen=True)
class RunResult:
    """What a run did: ticks executed, the fault if any, the timing report, the exit code."""

    ticks: int
    fault: Fault | None
    timing: TimingReport
    clamped: int

    @property
    def exit_code(self) -> int:
        return self.fault.exit_code if self.fault is not None else EXIT_OK


class _Identity:
    def reset(self, value: float = 0.0) -> None:
        pass

    def step(self, x: float) -> float:
        return x


def reference_samples(reference, n_ticks: int, period_s: float) -> np.ndarray:
    """The reference at every tick, m: from a function of time (vectorized or scalar) or an
    array of per-tick values (the last value is held beyond its end)."""
    t = np.arange(n_ticks) * period_s
    if callable(reference):
        try:
            r = np.asarray(reference(t), dtype=float)
            if r.shape != t.shape:
                raise TypeError
        except (TypeError, ValueError):
            r = np.array([float(reference(float(ti))) for ti in t])
    else:
        values = np.asarray(reference, dtype=float).ravel()
        if values.size == 0:
            raise ConfigError("the reference has no samples")
        r = np.empty(n_ticks)
        m = min(n_ticks, values.size)
        r[:m] = values[:m]
        r[m:] = values[-1]
    if not np.all(np.isfinite(r)):
        raise ConfigError("the reference contains NaN or infinite values")
    return r


def run_loop(
    backend: Backend,
    controller,
    reference,
    *,
    clock,
    rate_hz: float = 200.0,
    duration_s: float,
    log=None,
    limits: SafetyLimits | None = None,
    filters: Sequence | None = None,
    feedback: str = "filtered",
    max_consecutive_overruns: int = 10,
    handle_signals: bool = True,
    on_tick: Callable[[int], None] | None = None,
) -> RunResult:
    """Run ``controller`` against ``backend`` at ``rate_hz`` for ``duration_s``.

    Parameters
    ----------
    backend : Backend
        Opened by this function and always closed on return.
    controller
        ``reset()`` and ``step(position_m, reference_m) -> bundle_voltage_V``; an
        ``estimate_m`` attribute (or ``estimation_error_mm``, measured minus estimated
        output), if present, gives the logged output estimate after each step.
    reference : callable or array
        Reference displacement, m: a function of time since start (s) or per-tick values.
    clock
        ``now()`` and ``wait_until(deadline_s)`` (:mod:`smabundle.rt.clock`).
    rate_hz : float
        Loop rate, Hz, at most 1 kHz.
    duration_s : float
        Run length, s; ``round(duration_s * rate_hz)`` deadlines.
    log : TickLog, optional
        Receives one row per executed tick, the fault record and the end record.
    limits : SafetyLimits, optional
        Interlock thresholds (default: the paper's rig).
    filters : (position, force, current) filters, optional
        Objects with ``reset()`` and ``step(x) -> y`` (e.g. the 25 Hz Butterworth filters).
    feedback : {"filtered", "raw"}
        Which position the controller gets.
    max_consecutive_overruns : int
        Overrun ticks in a row that make an ``overrun`` fault; 0: never (skip only).
    handle_signals : bool
        Turn SIGINT/SIGTERM into ``interrupt``/``terminate`` faults (main thread only).
    on_tick : callable, optional
        Called with the tick number after each logged tick (tests, progress).
    """
    rate_hz = check_rate(rate_hz)
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError(f"duration_s={duration_s!r} must be a positive number of seconds")
    if feedback not in ("filtered", "raw"):
        raise ConfigError(f"feedback={feedback!r} must be 'filtered' or 'raw'")
    if not isinstance(max_consecutive_overruns, int) or max_consecutive_overruns < 0:
        raise ConfigError(f"max_consecutive_overruns={max_consecutive_overruns!r} must be a whole number >= 0")
    period_s = 1.0 / rate_hz
    n = int(round(duration_s * rate_hz))
    if n < 1:
        raise ConfigError(f"duration_s={duration_s!r} is shorter than one period ({period_s:g} s)")
    ref = reference_samples(reference, n, period_s)
    monitor = SafetyMonitor(limits or SafetyLimits())
    f_pos, f_force, f_cur = filters if filters is not None else (_Identity(), _Identity(), _Identity())
    # warm up (first calls load compiled code), then start from rest
    for f in (f_pos, f_force, f_cur):
        f.step(0.0)
        f.reset()
    controller.step(0.0, float(ref[0]))
    controller.reset()
    use_filtered = feedback == "filtered"
    # estimate of the output: ``estimate_m``, or the fed position minus ``estimation_error_mm``
    est_mode = 1 if hasattr(controller, "estimate_m") else (2 if hasattr(controller, "estimation_error_mm") else 0)

    period_error = np.full(n, math.nan)
    compute = np.full(n, math.nan)
    busy = np.full(n, math.nan)
    log_time = np.full(n, math.nan)
    overruns = 0
    run_over = 0
    worst_run = 0
    executed = 0
    fault: Fault | None = None
    nan = math.nan

    n_run = n
    guard = SignalGuard() if handle_signals else None
    gc_was_enabled = gc.isenabled()
    gc.collect()
    gc.freeze()  # startup objects out of the collector's way
    gc.disable()  # no collector pauses inside the loop; nothing cyclic is created per tick
    try:
        if guard is not None:
            guard.__enter__()
        try:
            backend.open()
            backend.write(0.0)
        except FaultError as exc:  # no rig, or it does not answer: nothing ran
            fault = Fault.make(exc.kind, exc.message, 0, 0.0, **exc.values)
            if log is not None:
                log.fault(fault)
            n_run = 0
        now = clock.now
        t0 = now() + period_s  # first deadline: one period after open
        k = 0
        step = controller.step
        tick_started = getattr(backend, "tick_started", None)
        check = monitor.check
        clamp = monitor.clamp
        append = log.append if log is not None else None
        while k < n_run:
            deadline = t0 + k * period_s
            t_wake = clock.wait_until(deadline)
            t_s = k * period_s
            r = ref[k]
            sample = None
            pos_f = force_f = cur_f = est = req = nan
            try:
                if guard is not None and guard.signum is not None:
                    sig = guard.signum
                    kind = "interrupt" if sig == _signal.SIGINT else "terminate"
                    raise FaultError(kind, f"received {_signal.Signals(sig).name}")
                if tick_started is not None:
                    tick_started(t_wake - deadline)
                sample = backend.read()
                bad = check(sample.position_m, sample.force_N, sample.current_A)
                if bad is not None:
                    raise FaultError(bad[0], bad[1], **bad[2])
                t_c = now()
                if k == 0:  # filters start in the steady state of the first readings
                    f_pos.reset(sample.position_m)
                    f_force.reset(sample.force_N)
                    f_cur.reset(sample.current_A)
                pos_f = f_pos.step(sample.position_m)
                force_f = f_force.step(sample.force_N)
                cur_f = f_cur.step(sample.current_A)
                try:
                    req = step(pos_f if use_filtered else sample.position_m, r)
                except Exception as exc:  # the controller failed: fail safe
                    raise FaultError("controller", f"controller raised {type(exc).__name__}: {exc}") from exc
                u = clamp(req)
                if u is None:
                    raise FaultError("controller", f"controller asked for {req!r} V")
                if est_mode == 1:
                    est = controller.estimate_m
                elif est_mode == 2:
                    est = (pos_f if use_filtered else sample.position_m) - 1e-3 * controller.estimation_error_mm
                t_w = now()
                backend.write(u)
            except Exception as exc:  # FaultError, or a bug: fail safe either way
                if not isinstance(exc, FaultError):
                    import traceback

                    exc = FaultError(
                        "internal", f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=8)
                    )
                try:
                    backend.write(0.0)
                except Exception:  # the link may be gone; the rig watchdog zeroes it
                    pass
                fault = Fault.make(exc.kind, exc.message, k, t_s, **exc.values)
                if append is not None:
                    row = _row(k, t_s, r, sample, pos_f, force_f, cur_f, est, req, 0.0, t_wake - deadline, nan,
                               now() - t_wake, 0)
                    append(row)
                    log.fault(fault)
                period_error[k] = t_wake - deadline
                executed += 1
                break
            t_end = now()
            period_error[k] = t_wake - deadline
            compute[k] = t_w - t_c
            busy[k] = t_end - t_wake
            executed += 1
            next_deadline = deadline + period_s
            over = 0
            if t_end >= next_deadline and k + 1 < n_run:  # deadlines past the run's end are not missed
                over = min(int((t_end - next_deadline) // period_s) + 1, n_run - k - 1)
            if append is not None:
                append(
                    (
                        k, t_s, r, sample.position_m, sample.force_N, sample.current_A,
                        pos_f, force_f, cur_f, est, req, u,
                        t_wake - deadline, t_w - t_c, t_end - t_wake, over, int(sample.stale),
                    )
                )
                log_time[k] = now() - t_end
            if on_tick is not None:
                on_tick(k)
            if over:
                overruns += over
                run_over += 1
                worst_run = max(worst_run, run_over)
                if max_consecutive_overruns and run_over >= max_consecutive_overruns:
                    try:
                        backend.write(0.0)
                    except Exception:
                        pass
                    fault = Fault.make(
                        "overrun",
                        f"{run_over} ticks in a row ran past the next deadline (period {period_s * 1e3:g} ms)",
                        k,
                        t_s,
                        consecutive=run_over,
                    )
                    if log is not None:
                        log.fault(fault)
                    break
            else:
                run_over = 0
            k += 1 + over
    finally:
        try:
            try:
                backend.write(0.0)
            except Exception:
                pass
            backend.close()
        finally:
            if guard is not None:
                guard.__exit__(None, None, None)
            gc.unfreeze()
            if gc_was_enabled:
                gc.enable()
    timing = TimingReport.from_arrays(period_error, compute, busy, overruns, worst_run, rate_hz)
    if log is not None:
        summary = {
            "ticks": executed,
            "deadlines": n,
            "clamped": monitor.clamped,
            "fault": fault.kind if fault is not None else None,
            "timing": timing.to_dict(),
            "log_write": {
                "p50_s": _percentile(log_time[np.isfinite(log_time)], 50),
                "p99_s": _percentile(log_time[np.isfinite(log_time)], 99),
                "max_s": float(np.nanmax(log_time)) if np.isfinite(log_time).any() else math.nan,
            },
        }
        counters = getattr(backend, "counters", None)
        if counters is not None:
            summary["link"] = counters()
        log.end(summary)
    return RunResult(ticks=executed, fault=fault, timing=timing, clamped=monitor.clamped)


def _row(k, t_s, r, sample, pos_f, force_f, cur_f, est, req, u, pe, cp, bs, over):
    nan = math.nan
    if sample is None:
        p = f = c = nan
        stale = 0
    else:
        p, f, c, stale = sample.position_m, sample.force_N, sample.current_A, int(sample.stale)
    return (k, t_s, r, p, f, c, pos_f, force_f, cur_f, est, req, u, pe, cp, bs, over, stale)


def config_at_rate(config, rate_hz: float):
    """``config`` with the control rate set to ``rate_hz`` and the physics substep kept.

    The number of substeps per period becomes ``round(period / substep)`` (at least 1), so
    the simulated rig integrates at (nearly) the same physics step at any loop rate.
    """
    from dataclasses import replace

    rate_hz = check_rate(rate_hz)
    if rate_hz == config.sim.control_rate_Hz:
        return config
    substeps = max(1, int(round((1.0 / rate_hz) / config.sim.substep_s)))
    return replace(config, sim=replace(config.sim, control_rate_Hz=rate_hz, substeps=substeps))
