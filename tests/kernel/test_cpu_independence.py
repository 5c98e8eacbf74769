"""The simulator's results do not depend on the CPU: the same lock gives the same bytes on any
machine. Another machine is emulated by the switches that make this one take another path:
torch's and OpenBLAS's thread counts, torch's scalar kernels (``ATEN_CPU_CAPABILITY=default``),
OpenBLAS's oldest x86 kernels (``OPENBLAS_CORETYPE=Prescott``) and NumPy without its AVX2/FMA
loops (``NPY_DISABLE_CPU_FEATURES=X86_V3``). The ``rl`` case covers the deployed policy's NumPy
forward pass and its load through torch. (Training is another matter: torch's float results
differ across CPUs in the last digits, so training is reproducible on one machine only.)"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.golden import run_case
from tests.paths import ROOT

CASES = (("paper-3robots", "rl", 0, 30.0), ("fault-sprint", "auction", 1, 60.0))
SCRIPT = ("import json, sys\nfrom tests.golden import run_case\n"
          "print(json.dumps([run_case(*c) for c in json.loads(sys.argv[1])]))")


def _other_paths() -> dict[str, str]:
    env = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "ATEN_CPU_CAPABILITY": "default",
           "OPENBLAS_CORETYPE": "Prescott"}
    from numpy._core._multiarray_umath import __cpu_features__

    if __cpu_features__.get("X86_V3"):  # only a feature this CPU has can be switched off
        env["NPY_DISABLE_CPU_FEATURES"] = "X86_V3"
    return env


@pytest.mark.parametrize("setting", ["scalar-paths", "two-threads"])
def test_a_run_gives_the_same_bytes_on_another_cpu_path(setting):
    extra = _other_paths() if setting == "scalar-paths" else {"OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}
    env = {k: v for k, v in os.environ.items() if k not in extra} | extra | {"PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(CASES)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    here = json.dumps([run_case(*c) for c in CASES])
    assert done.stdout.strip() == here  # JSON writes each float's shortest exact repr
