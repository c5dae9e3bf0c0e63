"""The paper's experiments (Section 6) on the simulated rig, their metrics and targets."""

from .paper import EXPERIMENTS, ExperimentRun, result_metrics, run_experiment
from .targets import evaluate, targets

__all__ = ["EXPERIMENTS", "ExperimentRun", "evaluate", "result_metrics", "run_experiment", "targets"]
