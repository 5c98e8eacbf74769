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


def _norm(name):
    """A distribution's name as PEP 503 compares it."""
    import re

    return re.sub(r"[-_.]+", "-", name).lower()


def _pins(path):
    pins = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"{path.name}: {line!r} is not a name==version pin"
            pins[_norm(name)] = version
    return pins


def _closure(extras):
    """The installed distributions cohortsim needs with ``extras``, transitive ones included."""
    from importlib import metadata

    from packaging.requirements import Requirement

    seen, todo = {}, [("cohortsim", set(extras))]
    while todo:
        name, wanted = todo.pop()
        dist = metadata.distribution(name)
        for text in dist.requires or []:
            req = Requirement(text)
            if req.marker and not any(req.marker.evaluate({"extra": e}) for e in wanted or {""}):
                continue
            key = _norm(req.name)
            if key not in seen or not req.extras <= seen[key][1]:
                extra = req.extras | (seen[key][1] if key in seen else set())
                seen[key] = (metadata.distribution(req.name).version, extra)
                todo.append((req.name, extra))
    return {k: v for k, (v, _) in seen.items()}


def test_the_lock_pins_every_package_the_suite_installs_and_keeps_the_hand_picked_pins():
    """constraints.txt is the full lock: every package `make test` installs (cohortsim's
    requirements with the Makefile's extras, transitively) is pinned there at the version the
    suite runs on, so a dependency added without `make lock` fails here."""
    import re

    from tests.paths import ROOT

    lock = _pins(ROOT / "constraints.txt")
    extras = re.search(r"^EXTRAS := (\S+)$", (ROOT / "Makefile").read_text(), re.M).group(1).split(",")
    needed = _closure(extras)
    assert {"numpy", "simpy", "pydantic", "torch", "ray", "pydantic-core"} <= set(needed)
    off = {n: (v, lock.get(n)) for n, v in needed.items() if lock.get(n) != v.split("+")[0]}
    assert not off, f"installed (version, locked version): {off}; run `make lock`"
    for name, version in _pins(ROOT / "constraints.in").items():
        assert lock[name] == version, name
