"""The nonlinear SMA bundle plant: Eq. (2), (4)-(5), (13), (30)-(36).

Scalar physics (numba, pure functions of floats) live in
:mod:`~smabundle.plant.thermal`, :mod:`~smabundle.plant.phase` and
:mod:`~smabundle.plant.mechanics`; :mod:`~smabundle.plant.bundle` composes them
for ``G`` wire groups sharing one load (:func:`pack`, :func:`bundle_substep`) and
provides the stateful :class:`Plant`.
"""

from .bundle import (
    PackedBundle,
    Plant,
    PlantOutputs,
    bundle_current_A,
    bundle_outputs,
    bundle_power_W,
    bundle_substep,
    check_voltage,
    group_counts,
    group_step,
    pack,
    rest_state,
    run_substeps,
    total_wire_force_N,
    whole_steps,
)

__all__ = [
    "PackedBundle",
    "Plant",
    "PlantOutputs",
    "bundle_current_A",
    "bundle_outputs",
    "bundle_power_W",
    "bundle_substep",
    "check_voltage",
    "group_counts",
    "group_step",
    "pack",
    "rest_state",
    "run_substeps",
    "total_wire_force_N",
    "whole_steps",
]
