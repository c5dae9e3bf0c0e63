"""smabundle: model, control and run shape-memory-alloy wire-bundle actuators.

The system of Lee & Mavroidis (2002), "Analytical dynamic model and experimental
robust and optimal control of shape-memory-alloy bundle actuators".
"""

from .errors import ConfigError, DesignError, ParameterError, RigFault, SmabundleError
from .params import PAPER, Config, resolve_config

__all__ = [
    "PAPER",
    "Config",
    "ConfigError",
    "DesignError",
    "ParameterError",
    "RigFault",
    "SmabundleError",
    "resolve_config",
]

__version__ = "0.1.0"
