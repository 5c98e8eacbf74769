"""Sweeps: validated up front, identical rows for any backend, resumable after a kill."""

from __future__ import annotations

import logging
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
from tests.standin_ray import StandInRay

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


# --- the rows file and the runner, piece by piece: fast, and first for a sweep mutant ---

SMALL = {"name": "small", "base": "fault-sprint", "duration_s": 5.0, "schedulers": ["local", "auction"], "seeds": 1,
         "parameters": [{"path": "fleet.jackal.battery.capacity_wh", "values": [100.0, 150.0]}]}


def _summary() -> dict:
    import cohortsim as cs

    sc = cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 5.0})
    return sc, cs.run(sc, "local", 0).to_dict()


def test_a_row_flattens_the_summary_into_the_columns_of_the_header():
    from cohortsim.experiments.sweep.rows import flatten, metric_columns
    from cohortsim.metrics.catalogue import sweep_metrics

    sc, summary = _summary()
    row = flatten(summary)
    assert list(row) == metric_columns(sc)  # the same columns in the same order
    assert row["sim_time_s"] == summary["sim_time_s"] and row["stages_executed"] == summary["stages_executed"]
    host = next(iter(summary["hosts"]))
    pipe = next(iter(summary["hosts"][host]["pipelines"]))
    k = sweep_metrics("host")[0]
    assert row[f"{host}.{k}"] == summary["hosts"][host][k]
    k = sweep_metrics("pipeline")[-1]
    assert row[f"{host}.{pipe}.{k}"] == summary["hosts"][host]["pipelines"][pipe][k]
    dev = list(summary["devices"])[-1]
    k = sweep_metrics("device")[-1]
    assert row[f"{dev}.{k}"] == summary["devices"][dev][k]
    k = sweep_metrics("network")[0]
    assert row[f"network.{k}"] == summary["network"][k]
    cols = metric_columns(sc)
    assert cols[:2] == ["sim_time_s", "stages_executed"] and cols[-1] == f"network.{sweep_metrics('network')[-1]}"
    hosts = [m.id for m in sc.fleet if m.pipelines]
    others = [m.id for m in sc.fleet if not m.pipelines]
    assert others and not any(c.startswith(f"{o}.{sweep_metrics('host')[0]}") for o in others for c in cols)
    assert all(f"{h}.{sweep_metrics('host')[0]}" in cols for h in hosts)
    assert all(f"{m.id}.{k}" in cols for m in sc.fleet for k in sweep_metrics("device"))


def test_the_parameters_of_a_rows_file_sit_between_the_version_and_the_first_metric():
    from cohortsim.experiments.sweep.rows import parameter_columns

    head = ["point", "scheduler", "seed", "run_key", "cohortsim_version", "a.b", "c", "sim_time_s", "stages_executed"]
    assert parameter_columns(head) == ["a.b", "c"]
    assert parameter_columns(["point", "scheduler", "seed", "a", "sim_time_s"]) == ["a"]  # an older file
    assert parameter_columns(["point", "scheduler", "seed", "cohortsim_version", "a", "b"]) == ["a", "b"]
    assert parameter_columns(["point", "scheduler", "seed", "cohortsim_version", "sim_time_s"]) == []


def _rowfile(tmp_path, text=None):  # noqa: ANN001, ANN202
    from cohortsim.experiments.sweep.rows import RowFile

    path = tmp_path / "sub" / "rows.csv"
    if text is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return RowFile(path, ["point", "scheduler", "seed", "run_key", "x", "y"])


def test_a_new_rows_file_is_its_header_and_rows_append_as_exact_lines(tmp_path):
    rows = _rowfile(tmp_path).open()
    assert rows.path.read_text() == "point,scheduler,seed,run_key,x,y\n" and rows.done == {}
    rows.append({"point": 1, "scheduler": "local", "seed": 2, "run_key": "k1", "x": 0.1, "y": "a,b"})
    rows.append({"point": "0", "scheduler": "auction", "seed": "3", "run_key": "k2", "x": 1 / 3})
    assert rows.path.read_bytes() == (b"point,scheduler,seed,run_key,x,y\n1,local,2,k1,0.1,\"a,b\"\n"
                                      b"0,auction,3,k2,0.3333333333333333,\n")  # \n line ends, not csv's \r\n
    assert rows.done == {(1, "local", 2): "k1", (0, "auction", 3): "k2"}
    assert read_rows(rows.path) == [
        {"point": "1", "scheduler": "local", "seed": "2", "run_key": "k1", "x": "0.1", "y": "a,b"},
        {"point": "0", "scheduler": "auction", "seed": "3", "run_key": "k2", "x": "0.3333333333333333", "y": ""}]
    again = _rowfile(tmp_path).open()
    assert again.done == rows.done and again.path.read_text() == rows.path.read_text()
    again.drop({(1, "local", 2), (9, "ga", 9)})
    assert again.path.read_text() == "point,scheduler,seed,run_key,x,y\n0,auction,3,k2,0.3333333333333333,\n"
    assert again.done == {(0, "auction", 3): "k2"}


def test_resuming_drops_a_torn_last_line_and_refuses_a_foreign_file(tmp_path):
    head = "point,scheduler,seed,run_key,x,y\n"
    good = head + "0,local,0,k,1.5,\n"
    for torn in ("1,local,0,k,2.", "1,local,0,k,2.5\n", "1,local,0,k,2.5,,,\n"):
        rows = _rowfile(tmp_path, good + torn + "2,local,0,k,3.5,\n").open()
        assert rows.path.read_text() == good and rows.done == {(0, "local", 0): "k"}, torn
    rows = _rowfile(tmp_path, good + "1,local,0,k,2.")  # the kill tore the last line
    assert rows.open() is rows and rows.path.read_text() == good and rows.done == {(0, "local", 0): "k"}
    assert sorted(p.name for p in rows.path.parent.iterdir()) == ["rows.csv"]
    for text, empty in (("", "; it is empty"), ("point,scheduler\n", ""), ("point,scheduler,seed,run_key,x,y", "")):
        rows = _rowfile(tmp_path, text)
        with pytest.raises(ConfigError) as err:
            rows.open()
        assert err.value.problems == [f"{rows.path}: not this sweep's rows file (its header differs{empty}); use "
                                      "another --out, or move it away to start afresh"]
        assert rows.path.read_text() == text
    rows = _rowfile(tmp_path, head + "0,local,zero-point-five-seeds-of-text,k,1,\n")
    with pytest.raises(ConfigError) as err:
        rows.open()
    assert err.value.problems == [f"{rows.path}: line 2: point and seed must be whole numbers (got '0', "
                                  "'zero-point-five-seed'); the file was edited"]
    rows = _rowfile(tmp_path, head + "0,local,1,k,1,\n" + "one-more-point-than-twenty,local,1,k,1,\n")
    with pytest.raises(ConfigError) as err:
        rows.open()
    assert err.value.problems[0].startswith(f"{rows.path}: line 3: point and seed must be whole numbers "
                                            "(got 'one-more-point-than-', '1')")


def test_a_rows_file_larger_than_a_scenario_file_may_be_is_read(tmp_path):
    key = "k" * 100_000
    text = "point,scheduler,seed,run_key,x,y\n" + "".join(f"{i},local,0,{key},1,\n" for i in range(90))
    assert len(text) > 8 * 1024 * 1024  # over the limit of the files a user writes by hand
    rows = _rowfile(tmp_path, text).open()
    assert len(rows.done) == 90 and rows.done[(89, "local", 0)] == key


def _small(tmp_path, **over):  # noqa: ANN001, ANN202
    spec = tmp_path / "small.yaml"
    spec.write_text(yaml.safe_dump({**SMALL, **over}))
    return load_sweep(spec)


def test_the_plan_is_every_point_scheduler_and_seed_with_its_key(tmp_path):
    from cohortsim.experiments.compare import run_key
    from cohortsim.experiments.sweep.rows import metric_columns
    from cohortsim.experiments.sweep.runner import columns_for, plan

    spec, base, resolved = _small(tmp_path, seeds=[4, 2])
    assert columns_for(spec, base) == ["point", "scheduler", "seed", "run_key", "cohortsim_version",
                                       "fleet.jackal.battery.capacity_wh", *metric_columns(base)]
    tasks = plan(spec, resolved)
    assert [(t[0], t[3], t[4]) for t in tasks] == [(0, "local", 4), (0, "local", 2), (0, "auction", 4),
                                                   (0, "auction", 2), (1, "local", 4), (1, "local", 2),
                                                   (1, "auction", 4), (1, "auction", 2)]
    assert tasks[5][1] == {"fleet.jackal.battery.capacity_wh": 150.0} and tasks[5][2] is resolved[1][1]
    assert all(t[5] == run_key(t[2], t[3], t[4]) for t in tasks)


def test_a_sweep_writes_each_row_once_and_a_rerun_skips_or_redoes_them(tmp_path):
    from cohortsim import __version__
    from cohortsim.experiments.sweep.runner import plan

    spec, base, resolved = _small(tmp_path)
    out = tmp_path / "rows.csv"
    calls, stale = [], []
    assert run_sweep(spec, base, resolved, out, jobs=1, progress=lambda d, n: calls.append((d, n)),
                     stale=stale.append) == (4, 0)
    assert calls == [(0, 4), (1, 4), (2, 4), (3, 4), (4, 4)] and stale == []
    rows = read_rows(out)
    tasks = plan(spec, resolved)
    assert [(r["point"], r["scheduler"], r["seed"], r["run_key"]) for r in rows] == [
        (str(t[0]), t[3], str(t[4]), t[5]) for t in tasks]
    assert {r["cohortsim_version"] for r in rows} == {__version__}
    assert [r["fleet.jackal.battery.capacity_wh"] for r in rows] == ["100.0", "100.0", "150.0", "150.0"]
    assert {r["sim_time_s"] for r in rows} == {"5.0"}
    calls = []
    assert run_sweep(spec, base, resolved, out, jobs=1, progress=lambda d, n: calls.append((d, n))) == (0, 4)
    assert calls == [(4, 4)]
    spec2, base2, resolved2 = _small(tmp_path, parameters=[{"path": "fleet.jackal.battery.capacity_wh",
                                                             "values": [100.0, 175.0]}])
    calls = []
    assert run_sweep(spec2, base2, resolved2, out, jobs=1, progress=lambda d, n: calls.append((d, n)),
                     stale=stale.append) == (2, 2)
    assert stale == [2] and calls == [(2, 4), (3, 4), (4, 4)]
    assert sorted(r["fleet.jackal.battery.capacity_wh"] for r in read_rows(out)) == ["100.0", "100.0", "175.0",
                                                                                     "175.0"]
    spec3, base3, resolved3 = _small(tmp_path, schedulers=["local"], parameters=spec2.model_dump()["parameters"])
    assert run_sweep(spec3, base3, resolved3, out, jobs=1) == (0, 2)  # no stale callback asked: none called
    assert len(read_rows(out)) == 2
    with pytest.raises(ValueError) as err:
        run_sweep(spec, base, resolved, tmp_path / "other.csv", backend="dask")
    assert str(err.value) == "backend must be local or ray (got 'dask')"


def test_a_local_sweep_runs_on_as_many_processes_as_asked(tmp_path, monkeypatch):
    from cohortsim.experiments.sweep import runner

    spec, base, resolved = _small(tmp_path)
    asked = []
    real = runner.run_all

    def run_all(fn, tasks, *, jobs, on_result, backend, ray_address):  # noqa: ANN001, ANN202
        asked.append((jobs, len(tasks), backend, ray_address))
        return real(fn, tasks, jobs=1, on_result=on_result)

    monkeypatch.setattr(runner, "run_all", run_all)
    run_sweep(spec, base, resolved, tmp_path / "rows.csv", jobs=3)
    assert asked == [(3, 4, "local", None)]


def test_a_ctrl_c_in_a_sweep_says_how_many_rows_were_kept(tmp_path):
    from cohortsim.core.workers import Interrupted

    spec, base, resolved = _small(tmp_path)
    out = tmp_path / "rows.csv"
    run_sweep(spec, base, resolved[:1], out, jobs=1)  # the first point's two rows are there already

    def progress(done, total):  # noqa: ANN001, ANN202
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        run_sweep(spec, base, resolved, out, jobs=1, progress=progress)
    assert (info.value.done, info.value.total) == (3, 4)
    assert info.value.kept == f"3 rows kept in {out}; run the same command again to resume"
    assert len(read_rows(out)) == 3


def test_a_row_names_its_run_and_point_and_fits_the_row_schema(tmp_path):
    import cohortsim as cs
    from cohortsim import __version__
    from cohortsim.experiments.sweep.rows import flatten
    from cohortsim.experiments.sweep.runner import _execute

    sc, _ = _summary()
    row = _execute((3, {"a.b": 1.5}, sc, "local", 2, "key"))
    assert list(row)[:6] == ["point", "scheduler", "seed", "run_key", "cohortsim_version", "a.b"]
    summary = cs.run(sc, "local", 2).to_dict()  # the row's own seed
    assert row == {"point": 3, "scheduler": "local", "seed": 2, "run_key": "key", "cohortsim_version": __version__,
                   "a.b": 1.5, **flatten(summary)}
    assert flatten(summary) != flatten(cs.run(sc, "local", 0).to_dict())


class _FakeRay(StandInRay):
    """Each task runs when it is got; the ``stop_at``-th get raises KeyboardInterrupt."""

    def __init__(self, initialized: bool = False, stop_at: int | None = None) -> None:
        super().__init__(initialized)
        self.stop_at = stop_at

    def submitted(self, task) -> tuple:  # noqa: ANN001
        return task[0], task[3], task[4]  # the point, the scheduler, the seed

    def wait(self, pending, num_returns, timeout=None):  # noqa: ANN001, ANN201
        self.calls.append(("wait", len(pending), num_returns))
        return pending[:1], pending[1:]

    def cancel(self, ref, force=False):  # noqa: ANN001, ANN201
        self.calls.append(("cancel", ref.task[0]))

    def get(self, ref):  # noqa: ANN001, ANN201
        fn, task = ref.fn, ref.task
        if self.stop_at is not None and sum(c[0] == "get" for c in self.calls) == self.stop_at:
            raise KeyboardInterrupt
        self.calls.append(("get", task[0]))
        return fn(task)


def test_the_ray_backend_asks_ray_for_each_run_and_stores_rows_as_they_come(tmp_path, monkeypatch):
    from cohortsim.core.workers import Interrupted

    spec, base, resolved = _small(tmp_path)
    ray = _FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    calls = []
    out = tmp_path / "ray.csv"
    assert run_sweep(spec, base, resolved, out, jobs=3, backend="ray", progress=lambda d, n: calls.append((d, n))) == (4, 0)
    quiet = {"log_to_driver": False, "include_dashboard": False, "logging_level": logging.ERROR}
    assert ray.calls[0] == ("init", {**quiet, "num_cpus": 3})
    assert [c for c in ray.calls if c[0] == "submit"] == [("submit", 0, "local", 0), ("submit", 0, "auction", 0),
                                                          ("submit", 1, "local", 0), ("submit", 1, "auction", 0)]
    assert [c for c in ray.calls if c[0] == "wait"] == [("wait", 4, 1), ("wait", 3, 1), ("wait", 2, 1), ("wait", 1, 1)]
    assert ray.calls[-1] == ("shutdown",) and calls == [(0, 4), (1, 4), (2, 4), (3, 4), (4, 4)]
    local = tmp_path / "local.csv"
    run_sweep(spec, base, resolved, local, jobs=1)
    assert _key_rows(out) == _key_rows(local)

    ray = _FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    run_sweep(spec, base, resolved, tmp_path / "a.csv", backend="ray", ray_address="ray://head:10001")
    assert ray.calls[0] == ("init", {**quiet, "address": "ray://head:10001"})
    ray = _FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    run_sweep(spec, base, resolved, tmp_path / "b.csv", backend="ray")  # no jobs: Ray's own count
    assert ray.calls[0] == ("init", quiet)
    ray = _FakeRay(initialized=True)  # the caller's Ray: used, and left running
    monkeypatch.setitem(sys.modules, "ray", ray)
    run_sweep(spec, base, resolved, tmp_path / "c.csv", backend="ray", jobs=2)
    assert not [c for c in ray.calls if c[0] in ("init", "shutdown")]

    ray = _FakeRay(stop_at=2)
    monkeypatch.setitem(sys.modules, "ray", ray)
    stopped = tmp_path / "stopped.csv"
    with pytest.raises(Interrupted) as info:
        run_sweep(spec, base, resolved, stopped, backend="ray", jobs=1)
    assert (info.value.done, info.value.total) == (2, 4)
    assert info.value.kept == f"2 rows kept in {stopped}; run the same command again to resume"
    assert len(read_rows(stopped)) == 2 and ray.calls[-1] == ("shutdown",)


def test_the_ray_backend_without_ray_installed_says_how_to_get_it(tmp_path, monkeypatch):
    spec, base, resolved = _small(tmp_path)
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ValueError) as err:
        run_sweep(spec, base, resolved, tmp_path / "rows.csv", backend="ray")
    assert str(err.value) == "--backend ray needs the ray extra: pip install 'cohortsim[ray]'"


@pytest.mark.slow  # starts Ray; compare's Ray test stays in the default suite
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
