"""Fakes for the loop tests: a first-order rig on the fake clock, a proportional controller."""

import math

from smabundle.rt.backends.base import Backend, Sample


class FakeRig(Backend):
    """Position relaxes to ``gain * voltage`` with time constant ``tau_s`` on the fake clock.

    ``faults`` maps a read number to a callable ``(sample) -> sample`` (inject bad values),
    ``latency`` maps a read number to extra seconds the read takes (advances the clock).
    Every write is recorded with the read count at which it happened.
    """

    name = "fake"

    def __init__(self, clock, gain_m_per_V=1e-4, tau_s=0.5, faults=None, latency=None, raise_at=None):
        self.clock = clock
        self.gain = gain_m_per_V
        self.tau = tau_s
        self.faults = faults or {}
        self.latency = latency or {}
        self.raise_at = raise_at or {}
        self.reads = 0
        self.writes = []  # (reads so far, voltage)
        self.opened = self.closed = 0
        self.voltage = 0.0
        self.position = 0.0
        self._t = None

    def open(self):
        self.opened += 1
        self._t = self.clock.now()

    def read(self):
        t = self.clock.now()
        dt = t - self._t
        self._t = t
        target = self.gain * self.voltage
        self.position = target + (self.position - target) * math.exp(-dt / self.tau)
        n = self.reads
        self.reads += 1
        if n in self.raise_at:
            raise self.raise_at[n]
        s = Sample(self.position + 1e-9 * (n % 7), 48.95 + 1e-6 * (n % 5), self.voltage / 11.0 + 1e-6 * (n % 3))
        if n in self.faults:
            s = self.faults[n](s)
        if n in self.latency:
            self.clock.advance(self.latency[n])
        return s

    def write(self, voltage_V):
        self.voltage = voltage_V
        self.writes.append((self.reads, voltage_V))

    def close(self):
        self.closed += 1


class PController:
    def __init__(self, kp_V_per_m=20000.0, bias_V=0.0):
        self.kp = kp_V_per_m
        self.bias = bias_V
        self.calls = 0

    def reset(self):
        self.calls = 0

    def step(self, position_m, reference_m):
        self.calls += 1
        return self.bias + self.kp * (reference_m - position_m)


class ScriptedController:
    """Returns the given voltages in turn (then the last one)."""

    def __init__(self, values):
        self.values = list(values)
        self.i = 0

    def reset(self):
        self.i = 0

    def step(self, position_m, reference_m):
        v = self.values[min(self.i, len(self.values) - 1)]
        self.i += 1
        if isinstance(v, BaseException):
            raise v
        return v
