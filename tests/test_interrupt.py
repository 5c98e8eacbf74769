"""Ctrl-C on long commands, as a terminal sends it: SIGINT to the whole process group. The
command stops within seconds, keeps what finished, says so in one line, exits 130, and a rerun
resumes. Also the plain progress lines written when stderr is not a terminal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import cohortsim as cs
from tests.paths import ROOT

pytestmark = pytest.mark.heavy

COMPARE = ["compare", "paper-3robots", "--schedulers", "local,auction", "--seeds", "6", "--jobs", "2",
           "--duration", "1200"]  # runs of about a second each: long enough to stop mid-way


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, NO_COLOR="1", PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-m", "cohortsim", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # its own group: killpg is the terminal's Ctrl-C


def _wait_for(cond, timeout_s: float = 90.0) -> None:  # noqa: ANN001
    end = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > end:
            raise AssertionError("timed out waiting")
        time.sleep(0.05)


def _interrupt(proc: subprocess.Popen, times: int = 1) -> tuple[int, str, float]:
    t0 = time.monotonic()
    for _ in range(times):
        os.killpg(proc.pid, signal.SIGINT)
        time.sleep(0.05)
    _, err = proc.communicate(timeout=30)
    return proc.returncode, err, time.monotonic() - t0


@pytest.mark.slow  # starting Ray and a first run: about half a minute
def test_ctrl_c_on_compare_on_ray_keeps_finished_runs(tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "cmp"
    proc = _start([*COMPARE, "--backend", "ray", "--out", str(out)], tmp_path)
    _wait_for(lambda: len(list((out / "runs").glob("*.json"))) >= 1 if (out / "runs").is_dir() else False,
              timeout_s=180)
    rc, err, took = _interrupt(proc)
    assert rc == 130 and took < 10.0, (rc, took, err)
    kept = len(list((out / "runs").glob("*.json")))
    assert err.strip().splitlines()[-1] == (f"interrupted: {kept} of 12 runs finished; {kept} kept in "
                                            f"{out / 'runs'}; run the same command again to resume"), err
    assert "Traceback" not in err and "INFO" not in err  # Ray's start-up notes are kept quiet
    _wait_for(lambda: subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True).returncode != 0, 20)


@pytest.mark.parametrize("times", [pytest.param(1, marks=pytest.mark.slow), 2])  # one Ctrl-C: a minute
def test_ctrl_c_on_compare_keeps_finished_runs_and_a_rerun_resumes(tmp_path, times):
    out = tmp_path / "cmp"
    proc = _start([*COMPARE, "--out", str(out)], tmp_path)
    _wait_for(lambda: len(list((out / "runs").glob("*.json"))) >= 1 if (out / "runs").is_dir() else False)
    rc, err, took = _interrupt(proc, times)
    assert rc == 130 and took < 5.0, (rc, took, err)
    last = err.strip().splitlines()[-1]
    kept = len(list((out / "runs").glob("*.json")))
    assert 1 <= kept < 12
    assert last == (f"interrupted: {kept} of 12 runs finished; {kept} kept in {out / 'runs'}; "
                    "run the same command again to resume"), err
    assert "Traceback" not in err and not (out / "results.json").exists()
    # no worker is left behind
    _wait_for(lambda: subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True).returncode != 0, 10)
    if times == 2:
        return  # the second Ctrl-C changed nothing; the resume is checked once
    kept_runs = sorted(f.stem for f in (out / "runs").glob("*.json"))
    again = subprocess.run([sys.executable, "-m", "cohortsim", *COMPARE, "--out", str(out), "--json"],
                           cwd=tmp_path, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert again.returncode == 0, again.stderr
    resumed = json.loads(again.stdout)
    assert [len(resumed["results"][s]) for s in ("local", "auction")] == [6, 6]
    # the runs read back are the runs a fresh process makes (the others were just computed)
    for stem in kept_runs:
        sched, seed = stem.rsplit("-seed", 1)
        fresh = cs.run("paper-3robots", sched, seed=int(seed), duration_s=1200.0).to_dict()
        got = dict(resumed["results"][sched][int(seed)])
        fresh.pop("wall_time_s"), got.pop("wall_time_s")
        assert got == json.loads(json.dumps(fresh)), stem


def test_ctrl_c_on_compare_without_out_says_nothing_was_kept(tmp_path):
    proc = _start(COMPARE, tmp_path)
    time.sleep(3.0)  # imports done, the first runs under way
    assert proc.poll() is None
    rc, err, took = _interrupt(proc)
    assert rc == 130 and took < 5.0
    assert err.strip().splitlines()[-1].endswith(
        "runs finished; nothing kept (give --out to keep finished runs and resume)"), err


@pytest.mark.slow  # 17 s; compare's Ctrl-C test stays in the default suite
def test_ctrl_c_on_sweep_keeps_its_rows_and_a_rerun_finishes_them(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\nbase: paper-3robots\nduration_s: 400\nschedulers: [local]\nseeds: 3\n"
                    "parameters:\n  - {path: fleet.jackal.battery.capacity_wh, values: [100, 150, 200, 250]}\n")
    rows = tmp_path / "rows.csv"
    proc = _start(["sweep", str(spec), "--jobs", "2", "--out", str(rows)], tmp_path)
    _wait_for(lambda: rows.is_file() and len(rows.read_text().splitlines()) >= 2)
    rc, err, took = _interrupt(proc)
    assert rc == 130 and took < 5.0, err
    kept = len(rows.read_text().splitlines()) - 1
    assert err.strip().splitlines()[-1] == (
        f"interrupted: {kept} of 12 runs finished; {kept} rows kept in {rows}; run the same command again to resume")
    again = subprocess.run([sys.executable, "-m", "cohortsim", "sweep", str(spec), "--jobs", "2", "--out", str(rows)],
                           cwd=tmp_path, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert again.returncode == 0, again.stderr
    assert again.stdout.strip().endswith(f"s: {12 - kept} runs done, {kept} already in {rows}")
    assert len(rows.read_text().splitlines()) == 13


def test_progress_without_a_terminal_is_a_plain_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "cohortsim", "compare", "fault-sprint", "--schedulers",
                           "local", "--seeds", "2", "--jobs", "1", "--duration", "5"],
                          cwd=tmp_path, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[0] == "compare: 0/2 runs (0 %), 0s elapsed"
    assert lines[-1].startswith("compare: 2/2 runs (100 %), ") and "ETA" not in lines[-1]


def test_plain_progress_counts_the_rate_from_the_first_call_and_adds_the_note():
    import io

    from cohortsim.cli.progress import RunProgress

    buf = io.StringIO()
    bar = RunProgress("train", 10, unit="updates", stream=buf, every_s=0.0)
    bar.update(4)  # a resume: four were done before
    bar.update(5, "success 0.50")
    bar.update(10)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "train: 4/10 updates (40 %), 0s elapsed"  # no rate yet: no ETA
    assert lines[1].startswith("train: 5/10 updates (50 %), success 0.50, 0s elapsed, ETA ")
    assert lines[2] == "train: 10/10 updates (100 %), 0s elapsed"


def test_a_pool_whose_manager_thread_stays_blocked_is_noted_so_the_process_exits_promptly():
    """A worker terminated while writing its result can leave the pool's manager thread
    waiting for ever; `_stop` notes it (the CLI then ends with os._exit) instead of hanging."""
    import threading

    from cohortsim.core import workers

    release = threading.Event()

    class _Pool:  # the parts of a ProcessPoolExecutor that _stop uses
        _processes: dict = {}
        _executor_manager_thread = threading.Thread(target=release.wait, daemon=True)

        def shutdown(self, wait: bool, cancel_futures: bool) -> None:
            pass

    pool = _Pool()
    pool._executor_manager_thread.start()
    before = list(workers._STUCK)
    try:
        workers._stop(pool, join_s=0.05)
        assert workers.left_blocked()
    finally:
        release.set()
        pool._executor_manager_thread.join()
        workers._STUCK[:] = before
    assert not workers.left_blocked()
