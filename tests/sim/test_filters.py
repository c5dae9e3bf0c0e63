"""The compiled Butterworth filter against scipy.signal."""

import numpy as np
import pytest
from scipy import signal

from smabundle.errors import ParameterError
from smabundle.params import PAPER
from smabundle.sim.filters import ButterworthFilter, butterworth_sos, sos_step


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_matches_sosfilt(order):
    x = np.random.default_rng(order).normal(size=500)
    f = ButterworthFilter(25.0, 200.0, order)
    got = np.array([f.step(v) for v in x])
    want = signal.sosfilt(signal.butter(order, 25.0, fs=200.0, output="sos"), x)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_cutoff_is_minus_3dB():
    sos = butterworth_sos(25.0, 200.0, 2)
    _, h = signal.sosfreqz(sos, worN=[25.0], fs=200.0)
    assert abs(h[0]) == pytest.approx(1 / np.sqrt(2), rel=1e-9)


def test_reset_steady_state_and_py_func():
    f = ButterworthFilter.from_config(PAPER)
    f.reset(3.5)
    assert f.step(3.5) == pytest.approx(3.5, rel=1e-12)
    zi = f.zi.copy()
    assert sos_step(f.sos, f.zi, 1.0) == pytest.approx(sos_step.py_func(f.sos, zi, 1.0), rel=1e-15)


def test_bad_cutoff():
    with pytest.raises(ParameterError, match="Nyquist"):
        butterworth_sos(100.0, 200.0)
    with pytest.raises(ParameterError, match="order"):
        butterworth_sos(25.0, 200.0, 0)
