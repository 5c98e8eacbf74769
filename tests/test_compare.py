"""``cohortsim compare`` and ``cohortsim plot``: JSON, figures, and independence from --jobs."""

from __future__ import annotations

import json
import math
import random

import pytest

import cohortsim as cs
from cohortsim.core.stats import mean_ci95
from cohortsim.experiments.compare import compare
from cohortsim.protocol.registry import SchedulerError
from tests.clirun import run_cli
from tests.paths import ROOT

FIGURES = ["success", "offload", "energy", "timeline-auction", "timeline-ga", "fleet-map", "channel"]


def _cli(*args: str):  # noqa: ANN202 - tests/clirun.Result
    return run_cli(*args)


def _strip(data: dict) -> dict:
    for runs in data["results"].values():
        for r in runs:
            r.pop("wall_time_s")
    return data


# --- the pieces one by one, fast, and first in this file so that a compare mutant meets them first ---

from cohortsim.experiments import compare as cmp  # noqa: E402


def _sprint(duration_s: float = 5.0):  # noqa: ANN202
    return cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": duration_s})


def _summary(host_rates: dict, dev: dict) -> dict:
    return {"hosts": {h: {"success_rate": s, "pipelines": p} for h, (s, p) in host_rates.items()},
            "devices": dev}


def _pipe(fps, p50, p95, rate, goal=10.0, budget=0.5):  # noqa: ANN001, ANN202
    return {"fps": fps, "latency_p50_s": p50, "latency_p95_s": p95, "success_rate": rate,
            "fps_goal": goal, "latency_budget_s": budget}


def _dev(offload, cpu, gpu, energy, soc):  # noqa: ANN001, ANN202
    return {"offload_share": offload, "cpu_util": cpu, "gpu_util": gpu, "energy_wh": energy, "soc_drop_pct": soc}


def _stand_in_rl(monkeypatch, policies=("shipped",)):  # noqa: ANN001, ANN202
    """``rl`` in compare's registry without torch: with no options its default policy is missing;
    ``policy=`` names one of ``policies`` or is missing too. Every other name is the real one."""
    real_make, real_resolve = cmp.make_scheduler, cmp.resolve_scheduler

    class RL(cs.Scheduler):
        name = "rl"

    def resolve(name):  # noqa: ANN001, ANN202
        return RL if name == "rl" else real_resolve(name)

    def make(name, **options):  # noqa: ANN001, ANN003, ANN202
        if name != "rl":
            return real_make(name, **options)
        policy = options.get("policy", "policies/default")
        if policy not in policies:
            raise SchedulerError(f"rl: no policy at {policy}")
        return RL()

    monkeypatch.setattr(cmp, "resolve_scheduler", resolve)
    monkeypatch.setattr(cmp, "make_scheduler", make)


def test_runnable_schedulers_skips_rl_without_a_policy_and_keeps_the_rest_in_order(monkeypatch):
    _stand_in_rl(monkeypatch)
    notes: list[str] = []
    assert cmp.runnable_schedulers(["local", "rl", "auction"], notice=notes.append) == ["local", "auction"]
    assert notes == ["rl skipped: rl: no policy at policies/default"]
    assert cmp.runnable_schedulers(["rl", "local"]) == ["local"]  # no notice asked for: none given
    notes.clear()
    given = {"rl": {"policy": "shipped"}}
    assert cmp.runnable_schedulers(["local", "rl"], given, notes.append) == ["local", "rl"] and notes == []
    assert cmp.runnable_schedulers(["local", "auction"], None, notes.append) == ["local", "auction"] and notes == []
    with pytest.raises(SchedulerError) as err:  # the user's own policy: an error, not a skip
        cmp.runnable_schedulers(["rl"], {"rl": {"policy": "missing"}}, notes.append)
    assert str(err.value) == "rl: no policy at missing" and notes == []


def test_runnable_schedulers_checks_names_and_the_chosen_ones_options_before_anything_runs(monkeypatch):
    _stand_in_rl(monkeypatch)
    with pytest.raises(SchedulerError, match="^unknown scheduler 'auctoin'"):
        cmp.runnable_schedulers(["local", "auctoin"])
    with pytest.raises(SchedulerError, match="ga"):
        cmp.runnable_schedulers(["local", "ga"], {"ga": {"populaton": 8}})
    with pytest.raises(ValueError, match="^options for ga, which is not compared$"):
        cmp.runnable_schedulers(["local"], {"ga": {"population": 8}})


def test_compare_hands_the_ray_backend_and_its_address_to_the_runs(monkeypatch):
    import sys
    import types

    monkeypatch.setitem(sys.modules, "ray", types.ModuleType("ray"))  # installed, never started here
    seen = []
    real_run_all = cmp.run_all

    def run_all(fn, tasks, *, jobs, on_result, backend, ray_address):  # noqa: ANN001, ANN202
        seen.append((jobs, len(tasks), backend, ray_address))
        return real_run_all(fn, tasks, jobs=1, on_result=on_result)

    monkeypatch.setattr(cmp, "run_all", run_all)
    c = cmp.compare(_sprint(), ["local"], [0, 1], jobs=3, duration_s=2, backend="ray", ray_address="ray://head:10001")
    assert seen == [(3, 2, "ray", "ray://head:10001")] and len(c.results["local"]) == 2
    with pytest.raises(ValueError, match=r"^backend must be local or ray \(got 'dask'\)$"):
        cmp.compare(_sprint(), ["local"], [0], backend="dask")
    assert len(seen) == 1


def test_the_table_averages_each_hosts_columns_over_the_seeds():
    run = [_summary({"r": (0.5, {"det": _pipe(8.0, 0.1, 0.3, 0.5), "seg": _pipe(2.0, 0.2, 0.4, 1.0, 3.0, 1.0)})},
                    {"r": _dev(0.25, 0.5, 0.125, 1.0, 2.0)}),
           _summary({"r": (1.0, {"det": _pipe(10.0, 0.3, 0.5, 1.0, 99.0), "seg": _pipe(4.0, 0.4, 0.6, 0.0)})},
                    {"r": _dev(0.75, 0.25, 0.375, 3.0, 4.0)})]
    solo = [_summary({"r": (0.25, {"det": _pipe(1.0, 1.0, 1.0, 0.25), "seg": _pipe(1.0, 1.0, 1.0, 0.25)})},
                     {"r": _dev(0.0, 1.0, 0.0, 0.5, 0.5)})]
    c = cmp.Comparison("s", [0, 1], {"a": run, "b": solo})
    a, b = c.table()
    succ, ci = mean_ci95([50.0, 100.0])
    assert a == {"host": "r", "scheduler": "a", "success_pct": succ, "success_ci95_pct": ci,
                 "pipelines": {"det": {"fps": 9.0, "latency_p50_s": 0.2, "latency_p95_s": 0.4, "success_rate": 0.75,
                                       "fps_goal": 10.0, "latency_budget_s": 0.5},
                               "seg": {"fps": 3.0, "latency_p50_s": pytest.approx(0.3), "latency_p95_s": 0.5,
                                       "success_rate": 0.5, "fps_goal": 3.0, "latency_budget_s": 1.0}},
                 "offload_pct": 50.0, "cpu_pct": 37.5, "gpu_pct": 25.0, "energy_wh": 2.0, "soc_drop_pct": 3.0}
    assert (b["scheduler"], b["success_pct"], b["offload_pct"], b["cpu_pct"]) == ("b", 25.0, 0.0, 100.0)
    assert math.isnan(b["success_ci95_pct"])
    assert c.to_dict() == {"scenario": "s", "seeds": [0, 1], "results": {"a": run, "b": solo}, "table": [a, b]}
    assert "set" not in cmp.Comparison("s", [0], {"b": solo}, sets=[]).to_dict()
    assert cmp.Comparison("s", [0], {"b": solo}, sets=("x=1",)).to_dict()["set"] == ["x=1"]


def test_a_comparison_writes_its_results_scenario_and_command_without_figures(tmp_path, monkeypatch):
    import yaml

    from cohortsim.config.loading import portable_dump

    monkeypatch.setattr("sys.argv", ["/bin/cohortsim", "compare", "fault-sprint"])
    sc = _sprint()
    c = cmp.compare(sc, ["local"], [0], jobs=1, sets=["duration_s=5"])
    assert (c.scenario, c.seeds, c.sets, c.resolved, c.names) == ("fault-sprint", [0], ["duration_s=5"], sc,
                                                                  {"local": "local"})
    out = tmp_path / "new" / "cmp"
    assert c.write(out, figures=False) == []
    assert json.loads((out / "results.json").read_text()) == json.loads(json.dumps(c.to_dict()))
    assert yaml.safe_load((out / "scenario.yaml").read_text()) == json.loads(json.dumps(portable_dump(sc)))
    assert list(yaml.safe_load((out / "scenario.yaml").read_text())) == list(portable_dump(sc))  # unsorted
    assert (out / "command.txt").read_text() == "cohortsim compare fault-sprint\n"
    c.resolved = None
    other = tmp_path / "other"
    c.write(other, figures=False)
    assert sorted(p.name for p in other.iterdir()) == ["command.txt", "results.json"]
    (page,) = c.write(other, figures=False, report=True)
    assert page == other / "report.html" and page.is_file()


def test_a_comparison_draws_its_figures_unless_told_not_to(tmp_path, monkeypatch):
    import cohortsim.plots

    drawn = []

    def write_all(data, out):  # noqa: ANN001, ANN202
        drawn.append((data, out))
        return [out / "success.png"]

    monkeypatch.setattr(cohortsim.plots, "write_all", write_all)
    c = cmp.compare(_sprint(), ["local"], [0], jobs=1)
    assert c.write(tmp_path) == [tmp_path / "success.png"]
    ((data, out),) = drawn
    assert out == tmp_path and json.dumps(data) == json.dumps(c.to_dict())  # NaN intervals: compared as text
    assert c.write(tmp_path, figures=False) == [] and len(drawn) == 1


def test_run_files_and_keys_name_what_a_run_was_computed_from():
    from cohortsim.core.version import __version__

    assert cmp.run_file_name("auction", 0) == "auction-seed0.json"
    assert cmp.run_file_name("my.mod:Class", 12) == "my.mod_Class-seed12.json"
    sc = _sprint()
    key = cmp.run_key(sc, "auction", 1)
    assert len(key) == 64 and int(key, 16) >= 0
    assert key == cmp.run_key(_sprint(), "auction", 1, {}) == cmp.run_key(sc, "auction", 1, None)
    others = {cmp.run_key(_sprint(6.0), "auction", 1), cmp.run_key(sc, "local", 1), cmp.run_key(sc, "auction", 2),
              cmp.run_key(sc, "auction", 1, {"energy_weight": 0.5})}
    assert key not in others and len(others) == 4
    from pathlib import Path

    # options given through the API need not be JSON: they are keyed by their text
    assert cmp.run_key(sc, "p:S", 1, {"file": Path("a.npz")}) == cmp.run_key(sc, "p:S", 1, {"file": "a.npz"})
    assert cmp.run_key(sc, "p:S", 1, {"file": Path("a.npz")}) != cmp.run_key(sc, "p:S", 1, {"file": Path("b.npz")})
    import hashlib

    from cohortsim.config.fingerprint import resolved_inputs
    text = json.dumps([resolved_inputs(sc), "auction", {}, 1, __version__], sort_keys=True, default=str)
    assert key == hashlib.sha256(text.encode()).hexdigest()


def _count_runs(monkeypatch):  # noqa: ANN001, ANN202
    ran = []
    real = cmp._one

    def one(args):  # noqa: ANN001, ANN202
        ran.append((args[1], args[2], args[3]))
        return real(args)

    monkeypatch.setattr(cmp, "_one", one)
    return ran


def test_stored_runs_are_read_back_and_the_rest_computed_with_progress(tmp_path, monkeypatch):
    sc = _sprint()
    runs = tmp_path / "runs"
    ran = _count_runs(monkeypatch)
    calls = []
    first = cmp.compare(sc, ["local", "auction"], [0, 1], jobs=1, runs_dir=runs,
                        progress=lambda d, n: calls.append((d, n)), options={"auction": {"energy_weight": 0.5}})
    assert calls == [(0, 4), (1, 4), (2, 4), (3, 4), (4, 4)]
    assert ran == [("local", 0, {}), ("local", 1, {}), ("auction", 0, {"energy_weight": 0.5}),
                   ("auction", 1, {"energy_weight": 0.5})]
    assert sorted(p.name for p in runs.iterdir()) == ["auction-seed0.json", "auction-seed1.json",
                                                      "local-seed0.json", "local-seed1.json"]
    doc = json.loads((runs / "auction-seed1.json").read_text())
    assert doc == {"key": cmp.run_key(sc, "auction", 1, {"energy_weight": 0.5}),
                   "summary": first.results["auction"][1]}
    assert [r["seed"] for r in first.results["local"]] == [0, 1] and list(first.results) == ["local", "auction"]
    (runs / "local-seed1.json").unlink()
    notices, calls, ran[:] = [], [], []
    again = cmp.compare(sc, ["local", "auction"], [0, 1], jobs=1, runs_dir=runs, notice=notices.append,
                        progress=lambda d, n: calls.append((d, n)), options={"auction": {"energy_weight": 0.5}})
    assert ran == [("local", 1, {})] and calls == [(3, 4), (4, 4)] and notices == []
    assert again.results["auction"] == first.results["auction"]  # read back as stored
    notices, ran[:] = [], []
    changed = cmp.compare(sc, ["auction"], [0], jobs=1, runs_dir=runs, notice=notices.append)
    assert ran == [("auction", 0, {})]
    assert notices == [f"{runs / 'auction-seed0.json'}: computed from other inputs (the scenario, a profile, the "
                       "options or the release changed); computed again"]
    assert changed.results["auction"][0]["seed"] == 0
    cmp.compare(sc, ["local"], [0], jobs=1, runs_dir=runs)  # no notice asked for: none given, no error
    cmp.compare(sc, ["local"], [0], jobs=1)  # no progress asked for


def test_a_stored_run_is_reused_only_when_it_fits(tmp_path):
    sc = _sprint()
    good = cmp.compare(sc, ["local"], [0], jobs=1).results["local"][0]
    key = cmp.run_key(sc, "local", 0)
    path = tmp_path / "r.json"
    assert cmp._read_run(path, key) == (None, None)
    for text, why in (("{", "unreadable"), ("[" * 100_000, "unreadable"), ("[]", "not a stored run"),
                      (json.dumps({"key": key}), "not a stored run"),
                      (json.dumps({"key": key, "summary": [1]}), "not a stored run"),
                      (json.dumps({"key": "x", "summary": good}), "computed from other inputs (the scenario, a "
                       "profile, the options or the release changed)")):
        path.write_text(text)
        assert cmp._read_run(path, key) == (None, why), text[:40]
    bad = dict(good)
    del bad["devices"]
    path.write_text(json.dumps({"key": key, "summary": bad}))
    stored, why = cmp._read_run(path, key)
    assert stored is None and why.startswith("its summary does not fit (") and "devices" in why
    path.write_text(json.dumps({"key": key, "summary": {**good, "schema_version": 1}}))
    assert cmp._read_run(path, key) == (None, f"its summary does not fit ({path}: schema_version 1 is not 2, the "
                                              "version this cohortsim reads: a run summary written by another version)")
    path.write_text(json.dumps({"key": key, "summary": good}))
    assert cmp._read_run(path, key) == (good, None)
    path.unlink()
    path.mkdir()
    assert cmp._read_run(path, key) == (None, "unreadable")


def test_bad_options_fail_before_anything_runs_and_runs_go_into_new_folders(tmp_path):
    sc = _sprint()
    calls = []
    with pytest.raises(SchedulerError, match="population: must be >= 4"):
        cmp.compare(sc, ["local", "ga"], [0], jobs=1, options={"ga": {"population": 2}},
                    progress=lambda d, n: calls.append((d, n)), runs_dir=tmp_path / "r")
    assert calls == [] and not (tmp_path / "r").exists()
    deep = tmp_path / "a" / "b" / "runs"
    cmp.compare(sc, ["local"], [0], jobs=1, runs_dir=deep)
    assert [p.name for p in deep.iterdir()] == ["local-seed0.json"]


def test_options_for_a_scheduler_not_compared_and_two_of_one_name_are_refused():
    sc = _sprint()
    with pytest.raises(ValueError) as info:
        cmp.compare(sc, ["local"], [0], jobs=1, options={"local": {}, "ga": {}, "auction": {}})
    assert str(info.value) == "options for auction, ga, which is not compared"
    assert cmp._labels(["local", "auction"], {}) == {"local": "local", "auction": "auction"}
    with pytest.raises(SchedulerError) as info:
        cmp._labels(["local", "tests.test_compare:LocalAgain"], {})
    assert str(info.value) == ("schedulers local, tests.test_compare:LocalAgain are all named 'local'; give a "
                               "plugin its own `name` to compare them")


def test_a_ctrl_c_says_how_many_runs_finished_and_where_they_were_kept(tmp_path):
    from cohortsim.core.workers import Interrupted

    sc = _sprint()

    def stop_after(n):  # noqa: ANN001, ANN202
        def progress(done, total):  # noqa: ANN001, ANN202
            if done >= n:
                raise KeyboardInterrupt
        return progress

    with pytest.raises(Interrupted) as info:
        cmp.compare(sc, ["local"], [0, 1, 2], jobs=1, progress=stop_after(1))
    assert (info.value.done, info.value.total) == (0, 3)  # the run was stored, its count interrupted
    assert info.value.line() == ("interrupted: 0 of 3 runs finished; nothing kept (give --out to keep finished "
                                 "runs and resume)")
    runs = tmp_path / "runs"
    cmp.compare(sc, ["local"], [0], jobs=1, runs_dir=runs)
    with pytest.raises(Interrupted) as info:
        cmp.compare(sc, ["local"], [0, 1, 2], jobs=1, runs_dir=runs, progress=stop_after(3))
    assert (info.value.done, info.value.total) == (2, 3)
    assert info.value.kept == f"2 kept in {runs}; run the same command again to resume"


def test_a_comparison_folder_is_claimed_locked_and_written(tmp_path, monkeypatch):
    from cohortsim.core.workers import Interrupted

    out = tmp_path / "cmp"
    c = cmp.compare(_sprint(), ["local"], [0, 1], jobs=1, duration_s=4, out_dir=out, figures=False)
    assert c.resolved.duration_s == 4.0 and c.results["local"][0]["sim_time_s"] == 4.0
    assert sorted(p.name for p in out.iterdir()) == [".cohortsim", ".cohortsim.lock", "command.txt", "results.json",
                                                     "runs", "scenario.yaml"]
    assert (out / ".cohortsim").read_text() == "comparison\n"
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["local-seed0.json", "local-seed1.json"]
    c = cmp.compare(_sprint(), ["local"], [0], jobs=1, out_dir=tmp_path / "page", figures=False, report=True)
    assert (tmp_path / "page" / "report.html").is_file()
    jobs, calls = [], []
    real_run_all = cmp.run_all

    def run_all(fn, tasks, *, jobs: int | None, on_result, backend, ray_address):  # noqa: ANN001, ANN202
        jobs_seen.append(jobs)
        assert (backend, ray_address) == ("local", None)
        return real_run_all(fn, tasks, jobs=jobs, on_result=on_result)

    jobs_seen = jobs
    monkeypatch.setattr(cmp, "run_all", run_all)
    c = cmp.compare(_sprint(), ["local", "auction"], [0], jobs=1, out_dir=tmp_path / "opts", figures=False,
                    progress=lambda d, n: calls.append((d, n)), options={"auction": {"energy_weight": 0.5}})
    assert jobs == [1] and calls == [(0, 2), (1, 2), (2, 2)]
    c = cmp.compare(_sprint(), ["local"], [0], jobs=1, out_dir=tmp_path / "sets", figures=False, sets=["x=1"])
    assert c.sets == ["x=1"] and json.loads((tmp_path / "sets" / "results.json").read_text())["set"] == ["x=1"]
    stored = json.loads((tmp_path / "opts" / "runs" / "auction-seed0.json").read_text())
    assert stored["key"] == cmp.run_key(c.resolved, "auction", 0, {"energy_weight": 0.5})
    with pytest.raises(ValueError, match="^options for ga, which is not compared$"):
        cmp.compare(_sprint(), ["local"], [0], jobs=1, out_dir=tmp_path / "opts", options={"ga": {}})

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "x").write_text("mine")
    with pytest.raises(cs.ConfigError, match="is not empty and was not written by cohortsim as a comparison folder"):
        cmp.compare(_sprint(), ["local"], [0], jobs=1, out_dir=mine)
    cmp.compare(_sprint(), ["local"], [0], jobs=1, out_dir=mine, force=True, figures=False)
    assert (mine / "x").read_text() == "mine" and (mine / "results.json").is_file()

    def interrupted(self, out, report=False, figures=True):  # noqa: ANN001, ANN202
        raise KeyboardInterrupt

    monkeypatch.setattr(cmp.Comparison, "write", interrupted)
    with pytest.raises(Interrupted) as info:
        cmp.compare(_sprint(), ["local"], [0, 1], jobs=1, out_dir=out)
    assert (info.value.done, info.value.total) == (2, 2)
    assert info.value.line() == (f"interrupted: 2 of 2 runs finished; all 2 kept in {out / 'runs'}; run the same "
                                 "command again to write results.json and the figures")


class LocalAgain(cs.Scheduler):
    name = "local"



@pytest.mark.torch  # the rl scheduler
def test_compare_writes_json_and_every_figure(tmp_path):
    out = tmp_path / "cmp"
    p = _cli("compare", "paper-3robots", "--schedulers", "local,auction,ga,rl", "--seeds", "2",
             "--duration", "30", "--jobs", "2", "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    assert "rl skipped" not in p.stderr  # the shipped policy is found
    data = json.loads(p.stdout)
    assert data["scenario"] == "paper-3robots" and data["seeds"] == [0, 1]
    assert list(data["results"]) == ["local", "auction", "ga", "rl"]
    assert all(len(runs) == 2 for runs in data["results"].values())
    assert data["results"]["auction"][1]["seed"] == 1
    rows = data["table"]
    assert {(r["host"], r["scheduler"]) for r in rows} == {
        (h, s) for h in ("husky", "jackal", "spot") for s in ("local", "auction", "ga", "rl")}
    for stem in FIGURES:
        for ext in ("png", "svg"):
            f = out / f"{stem}.{ext}"
            assert f.is_file() and f.stat().st_size > 5_000, f
    assert (out / "success.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob("fleet-map-*.png"))  # no events here: one map serves every scheduler
    assert json.loads((out / "results.json").read_text())["seeds"] == [0, 1]


def test_plot_draws_the_figures_of_a_comparison_made_without_them(tmp_path):
    out = tmp_path / "cmp"
    assert run_cli(*FAST, "--out", str(out)).returncode == 0
    assert not list(out.glob("*.png"))
    p = _cli("plot", str(out))
    assert p.returncode == 0, p.stderr
    assert {f.stem for f in out.glob("*.png")} == {"success", "offload", "energy", "timeline-local",
                                                  "fleet-map-local", "channel"}


def test_results_are_identical_for_any_number_of_jobs():
    sc = cs.load_scenario("paper-3robots")
    one = compare(sc, ["local", "auction"], [3, 4], jobs=1, duration_s=40).to_dict()
    two = compare(sc, ["local", "auction"], [3, 4], jobs=2, duration_s=40).to_dict()
    assert _strip(one) == _strip(two)


@pytest.mark.parametrize("args,msg", [
    (["--seeds", "0"], "--seeds"),
    (["--seeds", "1,1"], "distinct"),
    (["--schedulers", "local,nosuch"], "unknown scheduler 'nosuch'"),
    (["--duration", "-1"], "--duration"),
])
def test_bad_compare_flags_exit_2(args, msg, tmp_path):
    p = _cli("compare", "paper-3robots", *args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and msg in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "o").exists()


def test_plot_refuses_a_folder_without_results(tmp_path):
    p = _cli("plot", str(tmp_path))
    assert p.returncode == 2 and "results.json" in p.stderr


def _t_tail(t: float, dof: int) -> float:
    """P(|T| > t) for Student's t, by Simpson's rule on the density (no table involved)."""
    c = math.gamma((dof + 1) / 2) / (math.sqrt(dof * math.pi) * math.gamma(dof / 2))
    steps = 4000
    h = t / steps
    f = [c * (1 + (i * h) ** 2 / dof) ** (-(dof + 1) / 2) for i in range(steps + 1)]
    inner = h / 3 * (f[0] + f[-1] + 4 * sum(f[1:-1:2]) + 2 * sum(f[2:-1:2]))
    return 1.0 - 2.0 * inner


def test_the_t_table_gives_two_sided_95_percent_for_every_dof():
    for n in range(2, 32):
        values = [0.0] * (n - 1) + [1.0]
        mean, half = mean_ci95(values)
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
        t = half / (sd / math.sqrt(n))
        # the table's three decimals move the tail by far less than 0.0005
        assert _t_tail(t, n - 1) == pytest.approx(0.05, abs=5e-4), n
    assert mean_ci95([3.0]) == (3.0, pytest.approx(math.nan, nan_ok=True))


def test_the_interval_covers_the_true_mean_95_percent_of_the_time():
    rng = random.Random(7)
    for n in (2, 3, 5):
        hits = 0
        for _ in range(4000):
            mean, half = mean_ci95([rng.gauss(10.0, 2.0) for _ in range(n)])
            hits += abs(mean - 10.0) <= half
        assert hits / 4000 == pytest.approx(0.95, abs=0.012), n


def test_compare_gives_each_scheduler_its_own_options(tmp_path):
    from tests.clirun import run_cli

    p = run_cli("compare", "fault-sprint", "--schedulers", "local,ga", "--seeds", "1", "--duration", "5",
                "--jobs", "1", "-o", "ga.population=8", "-o", "ga.generations=3", "--json")
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    assert [r["scheduler"] for r in data["results"]["ga"]] == ["ga"]
    p = run_cli("compare", "fault-sprint", "--schedulers", "local,ga", "-o", "auction.x=1")
    assert p.returncode == 2 and "SCHEDULER one of local, ga (got 'auction.x=1')" in p.stderr
    p = run_cli("compare", "fault-sprint", "--schedulers", "local,ga", "-o", "ga.nope=1")
    assert p.returncode == 2 and p.stderr.strip() == (
        "error: scheduler 'ga': nope: unknown key (its options: population, generations, tournament, "
        "crossover_rate, mutation_rate, elite, interval_s, horizon_s, slots_per_pipeline, miss_weight, energy_weight)")
    p = run_cli("compare", "fault-sprint", "--schedulers", "local,auction", "-o", "auction.nope=1")
    assert p.returncode == 2 and p.stderr.strip() == (
        "error: scheduler 'auction': unknown option 'nope' (its options: energy_weight, offload_penalty_s)")
    a = compare(cs.load_scenario("fault-sprint"), ["ga"], [0], jobs=1, duration_s=5.0,
                options={"ga": {"population": 8}})
    b = compare(cs.load_scenario("fault-sprint"), ["ga"], [0], jobs=1, duration_s=5.0)
    assert a.results["ga"][0]["hosts"] != b.results["ga"][0]["hosts"]  # the option took effect


FAST = ("compare", "fault-sprint", "--schedulers", "local", "--seeds", "2", "--duration", "5", "--jobs", "1",
        "--no-figures")  # figures cost most of a short compare; test_compare_writes_json_and_every_figure draws them


def test_a_folder_of_yours_is_never_written_into_without_force(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.json").write_text("my own results")
    for args in (FAST, ("run", "fault-sprint", "--duration", "5", "--no-figures")):
        p = run_cli(*args, "--out", str(mine))
        assert p.returncode == 2 and "is not empty and was not written by cohortsim as a" in p.stderr, p.stderr
        assert (mine / "results.json").read_text() == "my own results"
        assert sorted(f.name for f in mine.iterdir()) == ["results.json"]
    p = run_cli(*FAST, "--out", str(mine), "--force")
    assert p.returncode == 0 and json.loads((mine / "results.json").read_text())["scenario"] == "fault-sprint"
    assert not list(mine.glob("*.png")) and f"`cohortsim plot {mine}` draws them" in p.stdout  # --no-figures
    # a comparison folder is not a run folder, nor the other way round
    assert run_cli("run", "fault-sprint", "--duration", "5", "--no-figures", "--out", str(mine)).returncode == 2
    older = tmp_path / "older"  # a comparison folder of a release before the mark
    (older / "runs").mkdir(parents=True)
    (older / "command.txt").write_text("cohortsim compare fault-sprint --out older\n")
    (older / "results.json").write_text("{}")
    assert run_cli(*FAST, "--out", str(older)).returncode == 0 and (older / ".cohortsim").is_file()
    run_dir = tmp_path / "run"
    assert run_cli("run", "fault-sprint", "--duration", "5", "--no-figures", "--out", str(run_dir)).returncode == 0
    assert run_cli("run", "fault-sprint", "--duration", "5", "--no-figures", "--out", str(run_dir)).returncode == 0  # its own


def _timeless(doc):
    """A result without its wall-clock times, which a run computed again cannot repeat."""
    if isinstance(doc, dict):
        return {k: _timeless(v) for k, v in doc.items() if k != "wall_time_s"}
    return [_timeless(v) for v in doc] if isinstance(doc, list) else doc


def test_a_stored_run_that_does_not_fit_is_computed_again_and_said_so(tmp_path):
    out = tmp_path / "cmp"
    assert run_cli(*FAST, "--out", str(out)).returncode == 0
    first = json.loads((out / "results.json").read_text())
    stored = out / "runs" / "local-seed1.json"
    doc = json.loads(stored.read_text())
    for tamper, why in ((lambda d: d.__setitem__("summary", {}), "its summary does not fit"),
                        (lambda d: d["summary"].pop("devices"), "its summary does not fit"),
                        (lambda d: d.__setitem__("key", "0" * 64), "computed from other inputs")):
        bad = json.loads(json.dumps(doc))
        tamper(bad)
        stored.write_text(json.dumps(bad))
        p = run_cli(*FAST, "--out", str(out))
        assert p.returncode == 0, p.stderr
        assert f"notice: {stored}: {why}" in p.stderr and "computed again" in p.stderr
        assert _timeless(json.loads((out / "results.json").read_text())) == _timeless(first)
        assert _timeless(json.loads(stored.read_text())["summary"]) == _timeless(doc["summary"])


def test_two_commands_on_one_output_folder_do_not_both_run(tmp_path):
    from cohortsim.core import atomic
    from cohortsim.core.errors import ConfigError

    out = tmp_path / "cmp"
    with atomic.locked(out):  # another cohortsim holds it
        p = run_cli(*FAST, "--out", str(out))
        assert p.returncode == 2 and p.stderr.strip() == (
            f"error: --out {out}: another cohortsim command is writing there; wait for it to finish, "
            "or choose another folder")
        with pytest.raises(ConfigError), atomic.locked(out):
            pass
    assert run_cli(*FAST, "--out", str(out)).returncode == 0  # free again


def test_a_plugin_is_shown_and_stored_by_its_name(tmp_path, monkeypatch):
    """A plugin's ``name`` is what the table, the figures, the run files and results.json call
    it, as in ``run``; two compared schedulers of one name are refused before anything runs."""
    (tmp_path / "namedplug.py").write_text(
        "import cohortsim as cs\n\n"
        "class QueueBids(cs.Scheduler):\n    name = 'queue-bids'\n\n"
        "    def bids(self, request, bidders):\n        return [b.queue for b in bidders]\n\n"
        "class Same(QueueBids):\n    name = 'queue-bids'\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 5.0})
    out = tmp_path / "cmp"
    result = compare(sc, ["local", "namedplug:QueueBids"], [0], jobs=1, out_dir=out)
    assert list(result.results) == ["local", "queue-bids"]
    assert {r["scheduler"] for r in result.table()} == {"local", "queue-bids"}
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["local-seed0.json", "queue-bids-seed0.json"]
    assert (out / "timeline-queue-bids.png").is_file()
    assert list(json.loads((out / "results.json").read_text())["results"]) == ["local", "queue-bids"]
    with pytest.raises(SchedulerError, match="namedplug:QueueBids, namedplug:Same are all named 'queue-bids'"):
        compare(sc, ["namedplug:QueueBids", "namedplug:Same"], [0], jobs=1)


@pytest.mark.torch  # the rl scheduler
def test_rl_without_a_policy_is_skipped_but_rl_given_a_policy_runs(tmp_path, monkeypatch):
    """With no default policy, rl is left out with a notice; asked for with its own
    ``policy`` option it is kept, and the folder it names is what it loads."""
    from cohortsim.experiments.compare import runnable_schedulers
    from cohortsim.rl import scheduler as rl_scheduler

    shipped = ROOT / "policies" / "cohort-paper"
    monkeypatch.setattr(rl_scheduler, "DEFAULT_POLICY", "no-such-policy")
    notes: list[str] = []
    assert runnable_schedulers(["local", "rl"], notice=notes.append) == ["local"]
    assert len(notes) == 1 and notes[0].startswith("rl skipped: ")
    notes.clear()
    assert runnable_schedulers(["local", "rl"], {"rl": {"policy": str(shipped)}}, notes.append) == ["local", "rl"]
    assert notes == []
    with pytest.raises(SchedulerError):  # the user's own policy option: an error, not a skip
        runnable_schedulers(["rl"], {"rl": {"policy": str(tmp_path / "missing")}}, notes.append)


def test_a_bad_option_is_refused_before_the_comparison_folder_is_made(tmp_path):
    out = tmp_path / "cmp"
    with pytest.raises(SchedulerError, match="ga"):
        compare(cs.load_scenario("paper-3robots"), ["local", "ga"], [0], duration_s=5,
                   options={"ga": {"populaton": 8}}, out_dir=out)
    assert not out.exists()


@pytest.mark.parametrize("command", [
    ["compare", "fault-sprint", "--duration", "5"],
    ["baseline", "fault-sprint", "--duration", "5", "--out", "{tmp}/qos.json"],
    ["check", "fault-sprint", "--baseline", "{tmp}/qos.json"],
    ["sweep", "sweeps/offer-rule.yaml", "--out", "{tmp}/rows.csv"],
    ["train", "fault-sprint", "--out", "{tmp}/policy"],
])
def test_every_command_with_a_backend_refuses_an_unknown_one_before_anything_runs(tmp_path, command):
    from tests.config.test_bad_input import assert_bad, cli

    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    res = cli(*args, "--backend", "dask")
    assert_bad(res, "--backend must be local or ray (got 'dask')", located=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.heavy
def test_compare_on_ray_gives_the_local_results(tmp_path):
    pytest.importorskip("ray")
    sc = cs.load_scenario("fault-sprint")
    local = compare(sc, ["local", "auction"], [0, 1], jobs=2, duration_s=20).to_dict()
    ray = compare(sc, ["local", "auction"], [0, 1], jobs=2, duration_s=20, backend="ray").to_dict()
    assert _strip(ray) == _strip(local)


def test_a_rerun_into_the_folder_leaves_no_figure_of_the_earlier_comparison(tmp_path):
    """What an earlier comparison drew and this one did not (a scheduler no longer compared,
    per-scheduler fleet maps now one map) goes; this one's figures and the user's files stay."""
    from cohortsim.experiments.compare import _drop_stale_figures

    old = ["timeline-ga", "timeline-auction", "fleet-map-local", "fleet-map-auction", "channel", "success"]
    for stem in old:
        for ext in ("png", "svg"):
            (tmp_path / f"{stem}.{ext}").write_text("figure")
    (tmp_path / "notes.png").write_text("mine")
    written = [tmp_path / f"{stem}.{ext}" for stem in ("timeline-auction", "fleet-map", "success")
               for ext in ("png", "svg")]
    for p in written:
        p.write_text("new")
    _drop_stale_figures(tmp_path, written)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fleet-map.png", "fleet-map.svg", "notes.png", "success.png", "success.svg",
        "timeline-auction.png", "timeline-auction.svg"]
