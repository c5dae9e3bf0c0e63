"""Monte Carlo robustness sweeps: sample the plant's parameters, run the batch engine, summarize."""

from .runner import SweepResult, run_sweep
from .sampling import ALIASES, Vary, draw_samples, parse_vary
from .stats import summarize

__all__ = ["ALIASES", "SweepResult", "Vary", "draw_samples", "parse_vary", "run_sweep", "summarize"]
