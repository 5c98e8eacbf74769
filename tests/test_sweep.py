"""Sweeps: validated up front, identical rows for any backend, resumable after a kill."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from cohortsim.core.errors import ConfigError
from cohortsim.experiments.sweep.rows import read_rows
from cohortsim.experiments.sweep.runner import run_sweep
from cohortsim.experiments.sweep.spec import load_sweep
from tests.clirun import run_cli

GRID = {
    "name": "grid",
    "base": "paper-3robots",
    "duration_s": 20.0,
    "schedulers": ["local", "auction"],
    "seeds": 2,
    "parameters": [
        {"path": "fleet.jackal.battery.capacity_wh", "values": [50.0, 270.0]},
        {"path": "network.path_loss.exponent", "random": {"low": 2.8, "high": 3.4, "count": 2}},
    ],
}


def _write(tmp_path: Path, spec: dict, name: str = "sweep.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(spec))
    return p


def _key_rows(path: Path) -> list[tuple]:
    return sorted(tuple(r.items()) for r in read_rows(path))


@pytest.mark.heavy  # starts Ray, whose workers would not run a mutant
def test_same_rows_for_jobs_1_jobs_2_and_ray(tmp_path):
    spec, base, resolved = load_sweep(_write(tmp_path, GRID))
    assert len(resolved) == 4
    run_sweep(spec, base, resolved, tmp_path / "j1.csv", jobs=1)
    run_sweep(spec, base, resolved, tmp_path / "j2.csv", jobs=2)
    one, two = _key_rows(tmp_path / "j1.csv"), _key_rows(tmp_path / "j2.csv")
    assert len(one) == 16 and one == two
    pytest.importorskip("ray")
    run_sweep(spec, base, resolved, tmp_path / "ray.csv", jobs=2, backend="ray")
    assert _key_rows(tmp_path / "ray.csv") == one


def test_random_values_are_seeded(tmp_path):
    a = load_sweep(_write(tmp_path, GRID, "a.yaml"))[2]
    b = load_sweep(_write(tmp_path, GRID, "b.yaml"))[2]
    c = load_sweep(_write(tmp_path, {**GRID, "seed": 9}, "c.yaml"))[2]
    assert [p for p, _ in a] == [p for p, _ in b] != [p for p, _ in c]


def test_killed_sweep_resumes_without_duplicates_or_gaps(tmp_path):
    spec_path = _write(tmp_path, {**GRID, "duration_s": 60.0})
    rows = tmp_path / "rows.csv"
    cmd = [sys.executable, "-m", "cohortsim", "sweep", str(spec_path), "--jobs", "1", "--out", str(rows)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        if rows.exists() and len(rows.read_text().splitlines()) >= 4:  # header + 3 rows
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = len(read_rows(rows))
    assert 3 <= partial < 16
    with rows.open("a") as fh:  # a row torn in half by the kill
        fh.write("3,auction,1,0.1.0,50.0")
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    keys = [(r["point"], r["scheduler"], r["seed"]) for r in read_rows(rows)]
    assert len(keys) == 16 and len(set(keys)) == 16
    assert f"{16 - partial} runs done, {partial} already" in p.stdout


@pytest.mark.parametrize("change,needle", [
    ({"parameters": [{"path": "fleet.jackal.battery.capacity_kwh", "values": [1.0]}]},
     "(fleet.jackal.battery.capacity_kwh=1.0): fleet.jackal.battery.capacity_kwh: unknown key"),
    ({"parameters": [{"path": "fleet.nosuch.initial_soc", "values": [0.5]}]},
     "fleet.nosuch: no element with id or name 'nosuch'"),
    ({"parameters": [{"path": "fleet.jackal.battery.capacity_wh", "values": [100.0, -5.0]}]},
     "fleet.jackal.battery.capacity_wh: must be > 0"),
    ({"schedulers": ["local", "aucton"]}, "did you mean 'auction'"),
    ({"parameters": [{"path": "network.path_loss.exponent"}]}, "exactly one of values or random"),
])
def test_bad_paths_and_values_are_reported_before_anything_runs(tmp_path, change, needle):
    path = _write(tmp_path, {**GRID, **change})
    with pytest.raises(ConfigError) as err:
        load_sweep(path)
    assert needle in str(err.value)
    p = run_cli("sweep", str(path), "--out", str(tmp_path / "rows.csv"))
    assert p.returncode == 2 and needle in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "rows.csv").exists()


def test_plot_sweep_draws_the_metric(tmp_path):
    spec, base, resolved = load_sweep(_write(tmp_path, GRID))
    run_sweep(spec, base, resolved, tmp_path / "rows.csv", jobs=2)
    p = run_cli("plot-sweep", str(tmp_path / "rows.csv"), "--metric", "jackal.clip.fps",
                "--param", "fleet.jackal.battery.capacity_wh")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "rows.png").stat().st_size > 5_000
    p = run_cli("plot-sweep", str(tmp_path / "rows.csv"), "--metric", "nosuch", "--param", "x")
    assert p.returncode == 2 and "not a column" in p.stderr
    # the figure is there now: drawn again only with --force, and nothing is touched before
    png = (tmp_path / "rows.png").read_bytes()
    again = ("plot-sweep", str(tmp_path / "rows.csv"), "--metric", "jackal.success_rate",
             "--param", "fleet.jackal.battery.capacity_wh")
    p = run_cli(*again)
    assert p.returncode == 2 and "pass --force" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert (tmp_path / "rows.png").read_bytes() == png
    p = run_cli(*again, "--force")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "rows.png").read_bytes() != png


def test_validate_knows_a_sweep_file_and_dry_run_lists_its_points(tmp_path):
    from tests.clirun import run_cli
    from tests.paths import ROOT

    sweep = ROOT / "sweeps" / "jackal-battery.yaml"
    p = run_cli("validate", str(sweep))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == (f"ok: sweep 'jackal-battery' on 'paper-3robots': 6 points x 2 schedulers x "
                                f"2 seeds = 24 runs ({sweep})")
    p = run_cli("sweep", str(sweep), "--dry-run", "--out", str(tmp_path / "rows.csv"))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert lines[0] == "point 0: fleet.jackal.battery.capacity_wh=10.0, network.path_loss.exponent=3.0"
    assert lines[5] == "point 5: fleet.jackal.battery.capacity_wh=270.0, network.path_loss.exponent=3.5"
    assert lines[6] == (f"jackal-battery: 6 points x 2 schedulers (local, auction) x 2 seeds [0, 1] = 24 runs "
                        f"of 600 s, rows to {tmp_path / 'rows.csv'}")
    assert not (tmp_path / "rows.csv").exists()
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: b\nbase: paper-3robots\nschedulers: [local]\nseeds: 1\n"
                   "parameters:\n  - {path: fleet.jackal.battery.nope, values: [1]}\n")
    p = run_cli("validate", str(bad))
    assert p.returncode == 2 and "fleet.jackal.battery.nope" in p.stderr


SWEPT = ["fleet.jackal.battery.capacity_wh", "network.path_loss.exponent"]


def _rows(seeds: int, exponents: list[float]) -> list[dict[str, str]]:
    """Rows in a rows file's column order: keys, version, two parameters, then metrics."""
    out = []
    for cap in (10.0, 270.0):
        for exp in exponents:
            for sched in ("local", "auction"):
                for seed in range(seeds):
                    out.append({"point": "0", "scheduler": sched, "seed": str(seed), "cohortsim_version": "x",
                                "fleet.jackal.battery.capacity_wh": str(cap), "network.path_loss.exponent": str(exp),
                                "sim_time_s": "60", "stages_executed": "5",
                                "jackal.clip.fps": str(cap / 100 + exp + seed)})
    return out


def test_plot_sweep_gives_a_second_parameter_its_own_panels_and_no_ci_for_one_seed():
    from cohortsim.plots.sweep import sweep_figure

    fig = sweep_figure(_rows(2, [3.0, 3.5]), "jackal.clip.fps", "fleet.jackal.battery.capacity_wh", SWEPT)
    assert len(fig.axes) == 2
    assert [ax.get_title() for ax in fig.axes] == ["network.path_loss.exponent = 3.0",
                                                    "network.path_loss.exponent = 3.5"]
    assert fig._suptitle.get_text().endswith("(mean and 95 % CI band over 2 seeds)")
    fig = sweep_figure(_rows(1, [3.0]), "jackal.clip.fps", "fleet.jackal.battery.capacity_wh", SWEPT)
    assert len(fig.axes) == 1 and fig._suptitle.get_text().endswith("(one seed: no confidence interval)")
    # the series are the per-level means: nothing of the other level is pooled in
    line = fig.axes[0].get_lines()[0]
    assert list(line.get_ydata()) == [0.1 + 3.0, 2.7 + 3.0]


def test_a_rerun_reuses_only_rows_whose_inputs_are_unchanged(tmp_path):
    """Rows are matched by a hash of their inputs, not by (point, scheduler, seed) alone: change
    a value or the duration and those rows are dropped and run again, and it says so."""
    small = {"name": "small", "base": "fault-sprint", "duration_s": 5.0, "schedulers": ["local"], "seeds": 1,
             "parameters": [{"path": "fleet.jackal.battery.capacity_wh", "values": [100.0, 150.0]}]}
    rows = tmp_path / "rows.csv"
    p = run_cli("sweep", str(_write(tmp_path, small)), "--out", str(rows), "--jobs", "1")
    assert p.returncode == 0 and p.stdout.strip().endswith("small: 2 runs done, 0 already in " + str(rows))
    first = {r["point"]: r for r in read_rows(rows)}
    again = dict(small, parameters=[{"path": "fleet.jackal.battery.capacity_wh", "values": [100.0, 200.0]}])
    p = run_cli("sweep", str(_write(tmp_path, again)), "--out", str(rows), "--jobs", "1")
    assert p.returncode == 0, p.stderr
    assert "1 rows in " + str(rows) + " were computed from other inputs" in p.stderr
    assert p.stdout.strip().endswith("small: 1 runs done, 1 already in " + str(rows))
    now = {r["point"]: r for r in read_rows(rows)}
    assert len(now) == 2 and now["0"] == first["0"]
    assert now["1"]["fleet.jackal.battery.capacity_wh"] == "200.0" and now["1"]["run_key"] != first["1"]["run_key"]
    longer = dict(again, duration_s=6.0)
    p = run_cli("sweep", str(_write(tmp_path, longer)), "--out", str(rows), "--jobs", "1")
    assert "2 rows in" in p.stderr and p.stdout.strip().endswith("2 runs done, 0 already in " + str(rows))
    assert {r["sim_time_s"] for r in read_rows(rows)} == {"6.0"}


def test_a_rows_file_that_is_not_the_sweeps_is_refused_and_left_as_it_was(tmp_path):
    spec = _write(tmp_path, dict(GRID, duration_s=5.0))
    for text in ("", "my,own,data\n1,2,3\n"):
        rows = tmp_path / "rows.csv"
        rows.write_text(text)
        p = run_cli("sweep", str(spec), "--out", str(rows))
        assert p.returncode == 2 and "not this sweep's rows file" in p.stderr, p.stderr
        assert rows.read_text() == text
    from cohortsim.experiments.sweep.runner import columns_for

    cols = columns_for(*load_sweep(spec)[:2])
    rows.write_text(",".join(cols) + "\n" + ",".join(["x", "local", "0"] + ["1"] * (len(cols) - 3)) + "\n")
    p = run_cli("sweep", str(spec), "--out", str(rows))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: {rows}: line 2: point and seed must be whole numbers (got 'x', '0'); the file was edited")


def test_a_second_sweep_on_one_rows_file_is_refused(tmp_path):
    from cohortsim.core import atomic

    spec, rows = _write(tmp_path, dict(GRID, duration_s=5.0)), tmp_path / "rows.csv"
    with atomic.locked_file(rows):
        p = run_cli("sweep", str(spec), "--out", str(rows))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: --out {rows}: another cohortsim command is writing it; wait for it to finish, or "
        "choose another file")
    assert not rows.exists()
