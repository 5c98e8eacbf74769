"""What-if sweeps: a validated sweep file, resumable row files, local or Ray execution."""

from cohortsim.sweep.runner import run_sweep
from cohortsim.sweep.spec import SweepSpec, load_sweep

__all__ = ["SweepSpec", "load_sweep", "run_sweep"]
