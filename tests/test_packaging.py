"""The wheel carries devices/, scenarios/ and policies/ and works outside a checkout."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

from tests.paths import ROOT


def test_wheel_runs_outside_the_checkout(tmp_path):
    wheel_dir = tmp_path / "wheel"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(wheel_dir), str(ROOT)], check=True, capture_output=True)
    (wheel,) = wheel_dir.glob("cohortsim-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        zf.extractall(site)
    assert "cohortsim/_data/devices/husky.yaml" in names
    assert "cohortsim/_data/scenarios/paper/paper-3robots.yaml" in names
    code = ("import cohortsim as cs; from cohortsim.config.loading import data_dir; "
            "print(data_dir('devices')); s = cs.run('paper-3robots', 'local', duration_s=5); "
            "print(s.stages_executed > 0)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    out = subprocess.run([sys.executable, "-c", code],
                         cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
    lines = out.stdout.strip().splitlines()
    assert lines[0].startswith(str(site)), lines
    assert lines[1] == "True"
