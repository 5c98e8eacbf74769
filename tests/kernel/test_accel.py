"""The optional compiled accelerator (``cohortsim.core.accel``, ``make accel``): when it is used,
when it is refused, and the goldens run compiled, bit for bit."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cohortsim.core import accel

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def stamp(tmp_path, monkeypatch):
    """A stamp file of our own, matching today's sources, with every module 'compiled'."""
    path = tmp_path / "_accel.json"
    monkeypatch.setattr(accel, "STAMP", path)
    monkeypatch.setattr(accel, "_compiled", lambda module: True)

    def write(**changes: object) -> Path:
        doc = {"python": accel.python_tag(), "mypy": "9.9", "sources": accel.digest(), **changes}
        path.write_text(json.dumps(doc))
        return path
    return write


def test_a_matching_build_is_used(stamp):
    stamp()
    assert accel.decide({}) == (True, f"compiled: {len(accel.ACCELERATED)} modules (mypyc 9.9)")


@pytest.mark.parametrize("value, pure", [("1", True), ("yes", True), ("0", False), ("", False)])
def test_cohortsim_pure_asks_for_the_source(stamp, value, pure):
    stamp()
    use, why = accel.decide({"COHORTSIM_PURE": value})
    assert use is not pure
    assert why.startswith("pure: COHORTSIM_PURE is set" if pure else "compiled: ")


def test_no_build_means_the_source(monkeypatch, tmp_path):
    monkeypatch.setattr(accel, "STAMP", tmp_path / "none.json")
    assert accel.decide({}) == (False, "pure: no compiled build (make accel builds one when a C "
                                       "compiler is there)")


def test_one_edited_module_sends_every_module_to_the_source(stamp):
    sources = accel.digest()
    sources["cohortsim.kernel.frames"] = "0" * 64
    stamp(sources=sources)
    use, why = accel.decide({})
    assert not use
    assert why == ("pure: cohortsim/kernel/frames.py changed since the build (1 module(s)); "
                   "make accel rebuilds it")


def test_a_build_for_another_python_or_module_list_is_refused(stamp):
    stamp(python="cpython-99 .so")
    assert accel.decide({})[1].startswith("pure: the build is for cpython-99 .so, not ")
    stamp(sources={"cohortsim.kernel.frames": "x"})
    assert accel.decide({})[1].startswith("pure: the build compiled other modules")


def test_an_unreadable_stamp_or_a_missing_module_is_refused(stamp, monkeypatch):
    stamp().write_text("{not json")
    assert accel.decide({}) == (False, "pure: _accel.json is unreadable; make accel rebuilds it")
    stamp()
    monkeypatch.setattr(accel, "_compiled", lambda module: module != "cohortsim.models.device")
    assert accel.decide({}) == (False, "pure: cohortsim.models.device has no compiled module; "
                                       "make accel rebuilds it")


def test_every_accelerated_module_has_a_source_and_the_hot_path_is_listed():
    assert all(accel.source_path(m).is_file() for m in accel.ACCELERATED)
    for hot in ("cohortsim.kernel.frames", "cohortsim.models.device", "cohortsim.protocol.auction"):
        assert hot in accel.ACCELERATED
    # user code subclasses the scheduler contract: a compiled class could not be subclassed
    assert "cohortsim.protocol.contract" not in accel.ACCELERATED


@pytest.mark.source_only
def test_the_suite_runs_the_source():
    import cohortsim.kernel.frames as frames
    assert frames.__file__.endswith(".py")
    assert accel.state().startswith("pure: ")


def _current_build() -> bool:
    return accel.decide({})[0]


@pytest.mark.skipif(not _current_build(), reason=f"no current compiled build ({accel.decide({})[1]})")
def test_the_goldens_match_bit_for_bit_when_compiled():
    """The short kernel golden and the micro golden (every record of seven short runs), in a
    process that imports the compiled modules."""
    env = {**os.environ, "COHORTSIM_PURE": "0"}
    probe = subprocess.run([sys.executable, "-c", "import cohortsim.kernel.frames as f, cohortsim.core.accel as a;"
                            "print(f.__file__, a.state())"], cwd=ROOT, env=env, capture_output=True, text=True)
    assert ".so " in probe.stdout and " compiled: " in probe.stdout, probe.stdout + probe.stderr
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                           "tests/kernel/test_kernel_short_golden.py", "tests/kernel/test_micro_golden.py"],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:]


@pytest.mark.slow
@pytest.mark.skipif(not _current_build(), reason=f"no current compiled build ({accel.decide({})[1]})")
def test_the_whole_kernel_golden_matches_when_compiled():
    env = {**os.environ, "COHORTSIM_PURE": "0"}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                           "-m", "slow or not slow", "tests/kernel/test_kernel_golden.py"],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:]


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_build_accel_says_what_it_does_without_mypy(tmp_path):
    """Without mypy the build is skipped in one line and exits 0 (cohortsim runs as source)."""
    fake = tmp_path / "mypy"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('no mypy here')\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    done = subprocess.run([sys.executable, str(ROOT / "tools" / "build_accel.py")], env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0
    assert done.stdout == ("build_accel: mypy is not installed (the 'accel' extra); cohortsim runs "
                           "as pure Python\n")
