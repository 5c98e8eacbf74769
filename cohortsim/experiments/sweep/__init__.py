"""What-if sweeps: a validated sweep file, resumable row files, local or Ray execution."""

from cohortsim.experiments.sweep.runner import run_sweep
from cohortsim.experiments.sweep.spec import SweepSpec, load_sweep

__all__ = ["SweepSpec", "load_sweep", "run_sweep"]
