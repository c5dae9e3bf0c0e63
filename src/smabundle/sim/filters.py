"""IIR Butterworth filters on the sensor signals (Section 4: 25 Hz cutoff at 200 Hz).

The coefficients come from ``scipy.signal.butter(order, cutoff, fs=rate,
output="sos")``; the filtering is :func:`sos_step`, a compiled direct-form-II
transposed update of one sample through every second-order section, which the
compiled closed loop calls directly (same code as :class:`ButterworthFilter`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..errors import ParameterError


def butterworth_sos(cutoff_Hz: float, sample_rate_Hz: float, order: int = 2) -> np.ndarray:
    """Second-order sections of a digital low-pass Butterworth filter.

    Parameters
    ----------
    cutoff_Hz : float
        -3 dB frequency, Hz; must lie below the Nyquist frequency.
    sample_rate_Hz : float
        Sample rate, Hz (200 Hz for the paper's real-time loop).
    order : int
        Filter order (the paper: "2nd order or higher"); default 2.

    Returns
    -------
    ndarray, shape (ceil(order / 2), 6)
    """
    from scipy.signal import butter

    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ParameterError(f"filter order={order!r} must be a whole number >= 1")
    for name, value in (("cutoff_Hz", cutoff_Hz), ("sample_rate_Hz", sample_rate_Hz)):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ParameterError(f"filter {name}={value!r} must be a positive number of Hz")
    if cutoff_Hz >= sample_rate_Hz / 2:
        raise ParameterError(
            f"filter cutoff_Hz={cutoff_Hz!r} must be below the Nyquist frequency "
            f"{sample_rate_Hz / 2:g} Hz of sample_rate_Hz={sample_rate_Hz!r}"
        )
    return np.ascontiguousarray(butter(int(order), cutoff_Hz, btype="low", fs=sample_rate_Hz, output="sos"))


def steady_state_zi(sos: np.ndarray) -> np.ndarray:
    """Section states of a unit constant input in steady state (``scipy.signal.sosfilt_zi``)."""
    from scipy.signal import sosfilt_zi

    return np.ascontiguousarray(sosfilt_zi(sos))


@numba.njit(cache=True)
def sos_reset(zi, zi_unit, value):
    """Set the section states to the steady state of a constant input ``value``."""
    for i in range(zi.shape[0]):
        zi[i, 0] = zi_unit[i, 0] * value
        zi[i, 1] = zi_unit[i, 1] * value


@numba.njit(cache=True)
def sos_step(sos, zi, x):
    """Filter one sample through the cascade of second-order sections, in place.

    Direct form II transposed per section (as ``scipy.signal.sosfilt``)::

        y = b0 x + z0;  z0 = b1 x - a1 y + z1;  z1 = b2 x - a2 y

    Parameters
    ----------
    sos : ndarray, shape (S, 6)
        ``[b0, b1, b2, a0 = 1, a1, a2]`` per section.
    zi : ndarray, shape (S, 2)
        Section states, updated.
    x : float
        The input sample.

    Returns
    -------
    float
        The output sample.
    """
    y = x
    for i in range(sos.shape[0]):
        xi = y
        y = sos[i, 0] * xi + zi[i, 0]
        zi[i, 0] = sos[i, 1] * xi - sos[i, 4] * y + zi[i, 1]
        zi[i, 1] = sos[i, 2] * xi - sos[i, 5] * y
    return y


class ButterworthFilter:
    """A low-pass Butterworth filter for one signal, one sample per :meth:`step`.

    Parameters
    ----------
    cutoff_Hz, sample_rate_Hz, order
        See :func:`butterworth_sos`.

    Examples
    --------
    >>> f = ButterworthFilter(25.0, 200.0)
    >>> f.reset(1.0)
    >>> round(f.step(1.0), 12)
    1.0
    """

    def __init__(self, cutoff_Hz: float = 25.0, sample_rate_Hz: float = 200.0, order: int = 2) -> None:
        self.sos = butterworth_sos(cutoff_Hz, sample_rate_Hz, order)
        self.zi_unit = steady_state_zi(self.sos)
        self.zi = np.zeros_like(self.zi_unit)

    @classmethod
    def from_config(cls, config) -> "ButterworthFilter":
        """The sensor filter of ``config.sensors`` at ``config.sim.control_rate_Hz``."""
        return cls(config.sensors.filter_cutoff_Hz, config.sim.control_rate_Hz, config.sensors.filter_order)

    def reset(self, value: float = 0.0) -> None:
        """Start in the steady state of a constant input ``value`` (no start-up transient)."""
        sos_reset(self.zi, self.zi_unit, float(value))

    def step(self, x: float) -> float:
        """Filter one sample."""
        return sos_step(self.sos, self.zi, float(x))
