"""Named errors of smabundle.

Every error a user can cause derives from :class:`SmabundleError`; the CLI turns
it into one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations


class SmabundleError(Exception):
    """Base class of every user-facing error (bad input, bad configuration)."""


class ParameterError(SmabundleError, ValueError):
    """A parameter value is out of range, of the wrong type, or inconsistent.

    The message names the field, the value and what was expected, e.g.
    ``wire.austenite_start_C=80 must be below wire.austenite_finish_C=78``.
    """


class ConfigError(SmabundleError, ValueError):
    """A configuration file or ``--set`` override cannot be applied."""


class DesignError(SmabundleError, ValueError):
    """A controller or estimator design cannot be computed (shapes, definiteness, ...)."""


class RigFault(SmabundleError, RuntimeError):
    """A fault on a rig (real or simulated): the command was set to 0 V."""
