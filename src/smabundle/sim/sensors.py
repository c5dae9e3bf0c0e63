"""The rig's signal chain (Section 4): amplifier, position transducer, load cell, current shunt.

Every model is a compiled function of a flat float64 parameter array (built
once by :func:`sensor_params` / :func:`amplifier_params`) so that the compiled
closed loop, a batch engine (``params[sample, :]``) and the Python
:class:`SensorChain` of the real-time simulated rig run the same code.

Models (the paper gives the specifications, the error shapes are our choice):

* amplifier: ``V = clip(gain * command, 0, min(supply_V, supply_current_A * R))``,
  ``command = V_request / gain`` (a 10x op-amp on a 0-3 V command, 48 V / 10 A supply);
* cable position transducer, range 0-38.1 mm, mounted so that rest reads
  ``position_rest_reading_m`` (tared to 0 at start-up, so a sag below rest is seen):
  a static end-point linearity error ``e(r) = FS (a1 sin(pi r/FS) + a2 sin(2 pi r/FS))``
  with seeded ``a1, a2`` scaled so that ``max |e| = linearity * FS`` (the spec's
  worst case, +-0.361 % FS), white noise ``position_noise_m`` (1 sigma), clipping to
  the range and, when ``adc_bits > 0``, quantization to ``FS / 2**adc_bits``;
* load cell, 445 N: white noise with 3 sigma = the stated accuracy (+-0.445 N),
  clipped to +-range;
* current shunt, 0.001 ohm (1 mV/A): shunt voltage plus white noise of
  ``current_noise_A * shunt_ohm`` (1 sigma), divided back by the shunt.

Noise enters as standard normal numbers ``z`` from the caller (pre-drawn and
seeded per run in the closed loop, a seeded ``numpy.random.Generator`` in
:class:`SensorChain`), so a run is reproducible.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .filters import butterworth_sos, sos_reset, sos_step, steady_state_zi

# ------------------------------------------------------------------ layouts
SP_POS_RANGE = 0  # full scale, m
SP_POS_REST = 1  # reading at rest, m
SP_LIN_A1 = 2  # linearity error coefficients, fraction of full scale
SP_LIN_A2 = 3
SP_POS_NOISE = 4  # m, 1 sigma
SP_ADC_LEVELS = 5  # 2**bits, 0 = no quantization
SP_POS_TARE = 6  # reading at rest incl. the linearity error (subtracted), m
SP_LOAD_RANGE = 7  # N
SP_LOAD_NOISE = 8  # N, 1 sigma
SP_SHUNT = 9  # ohm
SP_SHUNT_NOISE = 10  # V, 1 sigma
N_SENSOR_PARAMS = 11

AMP_GAIN = 0
AMP_SUPPLY_V = 1
AMP_SUPPLY_A = 2
AMP_RESISTANCE = 3
N_AMP_PARAMS = 4

#: channels of the sensor chain (noise columns, filter states)
CH_POSITION = 0
CH_FORCE = 1
CH_CURRENT = 2
N_CHANNELS = 3


@numba.njit(cache=True)
def linearity_error_m(sp, reading_m):
    """Static end-point linearity error of the transducer at a reading (m)."""
    fs = sp[SP_POS_RANGE]
    r = reading_m / fs
    return fs * (sp[SP_LIN_A1] * math.sin(math.pi * r) + sp[SP_LIN_A2] * math.sin(2.0 * math.pi * r))


@numba.njit(cache=True)
def measure_position_m(sp, displacement_m, z):
    """Tared transducer output (m) for a true displacement (m) and a standard normal ``z``."""
    fs = sp[SP_POS_RANGE]
    r = sp[SP_POS_REST] + displacement_m
    r = r + linearity_error_m(sp, r) + sp[SP_POS_NOISE] * z
    if r < 0.0:
        r = 0.0
    elif r > fs:
        r = fs
    levels = sp[SP_ADC_LEVELS]
    if levels > 0.0:
        q = fs / levels
        r = math.floor(r / q + 0.5) * q
    return r - sp[SP_POS_TARE]


@numba.njit(cache=True)
def measure_force_N(sp, force_N, z):
    """Load-cell output (N) for a true force (N) and a standard normal ``z``."""
    f = force_N + sp[SP_LOAD_NOISE] * z
    rng = sp[SP_LOAD_RANGE]
    if f > rng:
        f = rng
    elif f < -rng:
        f = -rng
    return f


@numba.njit(cache=True)
def measure_current_A(sp, current_A, z):
    """Current from the shunt voltage (A) for a true current (A) and a standard normal ``z``."""
    v = current_A * sp[SP_SHUNT] + sp[SP_SHUNT_NOISE] * z  # 1 mV/A
    return v / sp[SP_SHUNT]


@numba.njit(cache=True)
def amplifier_output_V(ap, request_V):
    """Bundle voltage the power amplifier delivers for a requested bundle voltage (V).

    ``command = request / gain`` is the 0-3 V amplifier input; the output is
    ``gain * command`` limited by the supply voltage and by the supply current
    into the nominal bundle resistance, and never negative.
    """
    command = request_V / ap[AMP_GAIN]
    v = ap[AMP_GAIN] * command
    vmax = ap[AMP_SUPPLY_V]
    imax_v = ap[AMP_SUPPLY_A] * ap[AMP_RESISTANCE]
    if imax_v < vmax:
        vmax = imax_v
    if v > vmax:
        v = vmax
    if v < 0.0:
        v = 0.0
    return v


@numba.njit(cache=True)
def sensor_tick(sp, sos, zi, displacement_m, force_N, current_A, z0, z1, z2, out):
    """Measure and filter the three signals of one tick.

    Parameters
    ----------
    sp : sensor params; sos, zi : filter sections and states ``zi[channel, section, 2]``
    displacement_m, force_N, current_A : true values
    z0, z1, z2 : standard normal numbers for the three channels
    out : ndarray, shape (6,)
        Filled with ``[position, force, current]`` raw then filtered.
    """
    out[0] = measure_position_m(sp, displacement_m, z0)
    out[1] = measure_force_N(sp, force_N, z1)
    out[2] = measure_current_A(sp, current_A, z2)
    out[3] = sos_step(sos, zi[CH_POSITION], out[0])
    out[4] = sos_step(sos, zi[CH_FORCE], out[1])
    out[5] = sos_step(sos, zi[CH_CURRENT], out[2])


# ------------------------------------------------------------------ packing


def linearity_coefficients(seed: int, fraction: float) -> tuple[float, float]:
    """Seeded ``(a1, a2)`` of the linearity error with ``max |e| / FS = fraction``."""
    rng = np.random.default_rng([int(seed), 0x11AE])
    a = rng.standard_normal(2)
    r = np.linspace(0.0, 1.0, 2001)
    shape = a[0] * np.sin(np.pi * r) + a[1] * np.sin(2 * np.pi * r)
    peak = float(np.max(np.abs(shape)))
    if peak == 0.0 or fraction == 0.0:
        return 0.0, 0.0
    return float(a[0] * fraction / peak), float(a[1] * fraction / peak)


def sensor_params(config, seed: int | None = None, noise: bool = True) -> np.ndarray:
    """Flat sensor parameter array of ``config.sensors`` (seed: ``sensors.seed`` unless given).

    ``noise=False`` gives ideal sensors: no noise and no linearity error (the
    range clipping and the ADC quantization of ``sensors.adc_bits`` stay).
    """
    s = config.sensors
    seed = s.seed if seed is None else int(seed)
    sp = np.zeros(N_SENSOR_PARAMS)
    sp[SP_POS_RANGE] = s.position_range_m
    sp[SP_POS_REST] = s.position_rest_reading_m
    if noise:
        sp[SP_LIN_A1], sp[SP_LIN_A2] = linearity_coefficients(seed, s.position_linearity_fraction)
    sp[SP_POS_NOISE] = s.position_noise_m if noise else 0.0
    sp[SP_ADC_LEVELS] = float(2**s.adc_bits) if s.adc_bits > 0 else 0.0
    sp[SP_POS_TARE] = 0.0
    sp[SP_LOAD_RANGE] = s.load_cell_range_N
    sp[SP_LOAD_NOISE] = s.load_cell_accuracy_N / 3.0 if noise else 0.0
    sp[SP_SHUNT] = s.shunt_ohm
    sp[SP_SHUNT_NOISE] = s.current_noise_A * s.shunt_ohm if noise else 0.0
    # tare: the noise-free reading at rest
    sp[SP_POS_TARE] = measure_position_m(sp, 0.0, 0.0) + 0.0
    return sp


def amplifier_params(config) -> np.ndarray:
    """Flat amplifier parameter array of ``config.rig``."""
    ap = np.zeros(N_AMP_PARAMS)
    ap[AMP_GAIN] = config.rig.amplifier_gain
    ap[AMP_SUPPLY_V] = config.rig.supply_V
    ap[AMP_SUPPLY_A] = config.rig.supply_current_A
    ap[AMP_RESISTANCE] = config.bundle_resistance_ohm
    return ap


class SensorChain:
    """Amplifier-free sensor chain of one rig: three sensors and their filters.

    For the real-time simulated rig: ``reset(position_m, force_N, current_A)``
    starts the filters in steady state; ``read(position_m, force_N, current_A)``
    returns the filtered ``(position_m, force_N, current_A)`` of one tick.

    Parameters
    ----------
    config : Config
    seed : int, optional
        Seed of the noise and the linearity error (``config.sensors.seed``).
    noise : bool
        False: ideal sensors (no noise, no linearity error).
    """

    def __init__(self, config, seed: int | None = None, noise: bool = True) -> None:
        self.seed = config.sensors.seed if seed is None else int(seed)
        self.params = sensor_params(config, self.seed, noise)
        self.sos = butterworth_sos(
            config.sensors.filter_cutoff_Hz, config.sim.control_rate_Hz, config.sensors.filter_order
        )
        self.zi_unit = steady_state_zi(self.sos)
        self.zi = np.zeros((N_CHANNELS,) + self.zi_unit.shape)
        self._z = np.zeros(N_CHANNELS)
        self._out = np.zeros(2 * N_CHANNELS)
        self._rng = np.random.default_rng([self.seed, 0x5E45])
        self.reset()

    def reset(self, position_m: float = 0.0, force_N: float = 0.0, current_A: float = 0.0) -> None:
        """Restart the noise stream and start each filter in the steady state of the given values."""
        self._rng = np.random.default_rng([self.seed, 0x5E45])
        sos_reset(self.zi[CH_POSITION], self.zi_unit, measure_position_m(self.params, position_m, 0.0))
        sos_reset(self.zi[CH_FORCE], self.zi_unit, measure_force_N(self.params, force_N, 0.0))
        sos_reset(self.zi[CH_CURRENT], self.zi_unit, measure_current_A(self.params, current_A, 0.0))

    def read(self, position_m: float, force_N: float, current_A: float) -> tuple[float, float, float]:
        """One tick: the filtered ``(position_m, force_N, current_A)``."""
        self._rng.standard_normal(out=self._z)
        sensor_tick(self.params, self.sos, self.zi, float(position_m), float(force_N), float(current_A),
                    self._z[0], self._z[1], self._z[2], self._out)
        return float(self._out[3]), float(self._out[4]), float(self._out[5])

    @property
    def raw(self) -> tuple[float, float, float]:
        """The unfiltered readings of the last tick."""
        return float(self._out[0]), float(self._out[1]), float(self._out[2])
