"""The QoS gate: passes against its own baseline, catches a degraded scheduler, refuses others."""

from __future__ import annotations

import json
from xml.etree import ElementTree as ET

from cohortsim.schedulers.auction import AuctionScheduler
from tests.clirun import run_cli


class JackalNeverOffloads(AuctionScheduler):
    """A deliberately degraded auction: Jackal keeps every one of its own stages."""

    name = "jackal-never-offloads"

    def bids(self, request, bidders):
        bids = super().bids(request, bidders)
        if request.host.id == "jackal":
            return [0.0 if b.is_host else 400.0 for b in bidders]
        return bids


def _cli(*args):  # noqa: ANN001, ANN202
    return run_cli(*args)


# --- fast checks of each piece, first in this file so that a gate mutant meets them first ---

import copy  # noqa: E402
import math  # noqa: E402

import pytest  # noqa: E402

from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.experiments import gate  # noqa: E402

METRICS = ("success_rate", "latency_p95_s", "energy_wh", "soc_drop_pct")


def _sprint(duration_s=5.0):  # noqa: ANN001, ANN202
    import cohortsim as cs

    return cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": duration_s})


@pytest.fixture(scope="module")
def sprint():
    sc = _sprint()
    return sc, gate.make_baseline(sc, {"auction": "auction"}, [0, 1], jobs=1)


def test_a_baseline_and_a_check_send_their_runs_where_they_are_told(sprint, monkeypatch):
    from cohortsim.experiments.compare import compare

    sc, base = sprint
    seen = []

    def compare_recording_backend(*args, **kw):  # noqa: ANN002, ANN003, ANN202 - runs here whatever it is told
        seen.append((kw["backend"], kw["ray_address"]))
        return compare(*args, **{**kw, "backend": "local", "ray_address": None})

    monkeypatch.setattr(gate, "compare", compare_recording_backend)
    gate.make_baseline(sc, {"auction": "auction"}, [0], jobs=1)
    here = gate.check(base, sc, gate.DEFAULT_TOLERANCE, jobs=1)
    assert here and not any(f.regressed for f in here)
    assert seen == [("local", None), ("local", None)]
    seen.clear()
    ray = gate.make_baseline(sc, {"auction": "auction"}, [0, 1], jobs=1, backend="ray", ray_address="ray://head:10001")
    assert ray["schedulers"] == base["schedulers"]  # the same baseline wherever its runs went
    assert gate.check(base, sc, gate.DEFAULT_TOLERANCE, jobs=1, backend="ray", ray_address="ray://head:10001") == here
    assert seen == [("ray", "ray://head:10001"), ("ray", "ray://head:10001")]


def test_robot_metrics_takes_each_hosts_worst_pipeline_and_its_devices_energy():
    summary = {"hosts": {"a": {"success_rate": 0.75, "pipelines": {"p": {"latency_p95_s": 0.2},
                                                                    "q": {"latency_p95_s": 0.9},
                                                                    "r": {"latency_p95_s": 0.4}}},
                         "b": {"success_rate": 1.0, "pipelines": {"p": {"latency_p95_s": 0.1}}}},
               "devices": {"a": {"energy_wh": 2.5, "soc_drop_pct": 3.0},
                           "b": {"energy_wh": 0.5, "soc_drop_pct": 0.25},
                           "edge": {"energy_wh": 9.0, "soc_drop_pct": 9.0}}}
    assert gate.robot_metrics(summary) == {
        "a": {"success_rate": 0.75, "latency_p95_s": 0.9, "energy_wh": 2.5, "soc_drop_pct": 3.0},
        "b": {"success_rate": 1.0, "latency_p95_s": 0.1, "energy_wh": 0.5, "soc_drop_pct": 0.25}}


def test_stats_are_the_mean_and_the_sample_standard_deviation():
    s = gate._stats([1.0, 2.0, 3.0, 5.0])
    assert s["values"] == [1.0, 2.0, 3.0, 5.0] and s["mean"] == 2.75
    assert s["std"] == pytest.approx(math.sqrt((1.75**2 + 0.75**2 + 0.25**2 + 2.25**2) / 3), rel=1e-12)
    assert gate._stats([4.0]) == {"values": [4.0], "mean": 4.0, "std": 0.0}
    assert gate._stats([2.0, 4.0])["std"] == pytest.approx(math.sqrt(2.0), rel=1e-12)


def test_a_baseline_holds_every_labels_runs_per_robot_and_seed(sprint, monkeypatch):
    from cohortsim.config.fingerprint import fingerprint
    from cohortsim.core.version import __version__
    from cohortsim.experiments.compare import compare

    sc, _ = sprint
    calls, jobs = [], []

    def compare_recording_jobs(*args, **kw):  # noqa: ANN002, ANN003, ANN202
        jobs.append(kw["jobs"])
        return compare(*args, **kw)

    monkeypatch.setattr(gate, "compare", compare_recording_jobs)
    base = gate.make_baseline(sc, {"old": "auction", "new": "local"}, [0, 1], jobs=1,
                              progress=lambda d, n: calls.append((d, n)))
    assert jobs == [1]  # the runs go to as many processes as asked
    assert calls[-1] == (4, 4)  # two schedulers x two seeds, auction once though two labels could share it
    assert {k: v for k, v in base.items() if k != "schedulers"} == {
        "kind": "cohortsim-qos-baseline", "schema_version": 1, "cohortsim_version": __version__,
        "scenario": "fault-sprint", "scenario_fingerprint": fingerprint(sc), "duration_s": 5.0, "seeds": [0, 1]}
    assert list(base["schedulers"]) == ["old", "new"]
    runs = compare(sc, ["auction", "local"], [0, 1], jobs=1).results
    for label, impl in (("old", "auction"), ("new", "local")):
        entry = base["schedulers"][label]
        assert entry["scheduler"] == impl and list(entry["robots"]) == ["husky", "jackal", "spot"]
        per_seed = [gate.robot_metrics(s) for s in runs[impl]]
        for robot, metrics in entry["robots"].items():
            assert list(metrics) == list(METRICS)
            for m, stats in metrics.items():
                assert stats == gate._stats([ps[robot][m] for ps in per_seed]), (label, robot, m)
    shared = gate.make_baseline(sc, {"a": "auction", "b": "auction"}, [0], jobs=1)
    assert shared["schedulers"]["a"]["robots"] == shared["schedulers"]["b"]["robots"]
    gate.read_baseline(base, "qos.json")


def _refused(data, source="qos.json"):  # noqa: ANN001, ANN202
    with pytest.raises(ConfigError) as info:
        gate.read_baseline(data, source)
    return info.value


@pytest.mark.parametrize("data", [[], "qos", {"kind": "cohortsim-sweep"}, {}])
def test_a_file_of_another_kind_is_refused_in_one_line(data):
    err = _refused(data, "x.json")
    assert err.problems == ["x.json: not a cohortsim QoS baseline (kind != 'cohortsim-qos-baseline')"]


def test_a_baseline_of_another_schema_version_or_with_a_bad_field_names_the_file(sprint):
    _, base = sprint
    other = copy.deepcopy(base)
    other["schema_version"] = 2
    assert _refused(other, "old.json").problems == [
        "old.json: schema_version 2 is not 1, the version this cohortsim reads: a QoS baseline written by "
        "another version"]
    bad = copy.deepcopy(base)
    bad["duration_s"] = -5.0
    err = _refused(bad, "neg.json")
    assert err.source == "neg.json" and err.problems == ["duration_s: must be > 0 (got -5.0)"]


def test_every_problem_of_a_baseline_is_named_at_once(sprint):
    _, base = sprint
    bad = copy.deepcopy(base)
    bad["seeds"] = [3, 3]
    husky = bad["schedulers"]["auction"]["robots"]["husky"]
    del husky["energy_wh"], husky["success_rate"]
    husky["soc_drop_pct"]["values"].append(0.5)
    err = _refused(bad)
    assert err.source == "qos.json"
    assert err.problems == [
        "seeds: [3, 3] repeats a seed (each seed is one paired run)",
        "schedulers.auction.robots.husky: success_rate, energy_wh missing (a baseline gates success_rate, "
        "latency_p95_s, energy_wh, soc_drop_pct)",
        "schedulers.auction.robots.husky.soc_drop_pct.values: 3 values for 2 seeds (one per seed)"]
    assert str(err).startswith("qos.json: seeds: [3, 3] repeats a seed")


def _validate_problems(data, sc, **kw):  # noqa: ANN001, ANN202
    with pytest.raises(ConfigError) as info:
        gate.validate_baseline(data, sc, "qos.json", **kw)
    return info.value


def test_a_baseline_of_another_duration_scenario_or_fleet_is_refused(sprint):
    from cohortsim.config.fingerprint import fingerprint

    sc, base = sprint
    gate.validate_baseline(base, sc, "qos.json")
    assert _validate_problems({"kind": "x"}, sc).problems == [
        "qos.json: not a cohortsim QoS baseline (kind != 'cohortsim-qos-baseline')"]
    repeated = copy.deepcopy(base)
    repeated["seeds"] = [1, 1]
    err = _validate_problems(repeated, sc)  # read_baseline's checks, naming the file
    assert err.source == "qos.json" and err.problems == ["seeds: [1, 1] repeats a seed (each seed is one paired run)"]
    err = _validate_problems(base, _sprint(7.5))
    assert err.problems == ["qos.json: baseline was recorded over 5 s and this check would run 7.5 s; drop "
                            "--duration (the check uses the baseline's) or record a baseline of that duration"]
    other = copy.deepcopy(base)
    other["scenario_fingerprint"] = "0123456789abcdef"
    err = _validate_problems(other, sc)
    assert err.problems == [f"qos.json: baseline was recorded for scenario 'fault-sprint' (fingerprint "
                            f"0123456789abcdef), not for 'fault-sprint' as configured here (fingerprint "
                            f"{fingerprint(sc)})"]
    two = copy.deepcopy(base)
    two["schedulers"]["b"] = copy.deepcopy(two["schedulers"]["auction"])
    robots = two["schedulers"]["auction"]["robots"]
    robots["rover"] = robots.pop("spot")
    robots["drone"] = robots.pop("husky")
    two["schedulers"]["b"]["scheduler"] = "mymod:Sched"
    err = _validate_problems(two, sc)
    assert err.source == "qos.json"
    assert err.problems == [
        "schedulers.auction.robots: husky, spot missing (every robot of 'fault-sprint' is gated: husky, "
        "jackal, spot)",
        "schedulers.auction.robots: rover, drone is not a robot of 'fault-sprint' (its robots: husky, jackal, spot)",
        "schedulers.b.scheduler: 'mymod:Sched' is a plugin (module:Class) named in a file; cohortsim imports "
        "it, and so runs its code, only with --allow-plugins"]
    only = copy.deepcopy(base)
    only["schedulers"]["auction"]["scheduler"] = "tests.test_gate:JackalNeverOffloads"
    assert _validate_problems(only, sc).problems[0].startswith("schedulers.auction.scheduler: 'tests.test_gate")
    gate.validate_baseline(only, sc, "qos.json", allow_plugins=True)  # imported, and it is there
    gate.validate_baseline(only, sc, "qos.json", replaced={"auction"})
    unknown = copy.deepcopy(base)
    unknown["schedulers"]["auction"]["scheduler"] = "nosuch"
    assert _validate_problems(unknown, sc, replaced={"other"}).problems[0].startswith(
        "schedulers.auction.scheduler: ")


def test_a_finding_describes_itself_in_one_line():
    f = gate.Finding("auction", "jackal", "latency_p95_s", 0.123456, 0.2, 0.076544, 0.01, 0.0123456, True)
    assert f.describe() == ("auction/jackal latency_p95_s: 0.1235 -> 0.2 (paired mean change +0.07654, "
                            "tolerance 0.01235)")


def _fake_collect(monkeypatch, new):  # noqa: ANN001, ANN202
    """``check`` without running anything: the rerun's values are ``new`` (label -> robot -> metric)."""
    asked = []

    def collect(scenario, schedulers, seeds, jobs, progress=None, backend="local", ray_address=None):  # noqa: ANN001, ANN202
        asked.append((dict(schedulers), list(seeds), jobs, progress))
        return {label: new[label] for label in schedulers}

    monkeypatch.setattr(gate, "_collect", collect)
    return asked


def _base(values):  # noqa: ANN001, ANN202
    """A baseline of one label 'a' (scheduler auction), seeds 0 and 1: robot -> metric -> values."""
    return {"seeds": [0, 1], "schedulers": {"a": {"scheduler": "auction", "robots": {
        r: {m: gate._stats(v) for m, v in ms.items()} for r, ms in values.items()}}}}


def test_check_compares_paired_means_against_each_metrics_tolerance(monkeypatch):
    base = {"r": {"success_rate": [0.9, 0.8], "latency_p95_s": [-2.0, -2.0], "energy_wh": [10.0, 30.0],
                  "soc_drop_pct": [5.0, 7.0]}}
    new = {"a": {"r": {"success_rate": [0.8, 0.6], "latency_p95_s": [-1.0, -1.4], "energy_wh": [11.0, 31.0],
                       "soc_drop_pct": [5.5, 7.5]}}}
    asked = _fake_collect(monkeypatch, new)
    tol = {"success_rate": 0.1, "latency_p95_s": 0.25, "energy_wh": 0.05, "soc_drop_pct": 0.5}
    report = object()
    findings = gate.check(_base(base), None, tol, jobs=3, progress=report)
    assert asked == [({"a": "auction"}, [0, 1], 3, report)]
    got = {f.metric: f for f in findings}
    assert list(got) == list(METRICS) and all(f.scheduler == "a" and f.robot == "r" for f in findings)
    s = got["success_rate"]  # paired drop 0.15 > 0.1
    assert (s.base, s.new, s.delta, s.limit, s.regressed) == pytest.approx((0.85, 0.7, -0.15, 0.1, True))
    assert s.spread == pytest.approx(math.sqrt(0.005), rel=1e-9)
    lat = got["latency_p95_s"]  # relative to |mean| = 2: rise 0.8 > 0.5
    assert (lat.delta, lat.limit, lat.regressed) == pytest.approx((0.8, 0.5, True))
    en = got["energy_wh"]  # rise 1.0 is exactly 5 % of 20: not beyond the tolerance
    assert (en.delta, en.limit, en.spread, en.regressed) == (1.0, 1.0, 0.0, False)
    soc = got["soc_drop_pct"]  # absolute: 0.5 points is exactly the tolerance
    assert (soc.delta, soc.limit, soc.regressed) == (0.5, 0.5, False)
    tol["soc_drop_pct"] = 0.4999
    assert [f.metric for f in gate.check(_base(base), None, tol) if f.regressed] == [
        "success_rate", "latency_p95_s", "soc_drop_pct"]
    assert asked[-1][2:] == (None, None)


def test_a_baseline_with_fewer_values_than_the_rerun_is_an_error_not_a_partial_check(monkeypatch):
    values = {"success_rate": [1.0], "latency_p95_s": [1.0], "energy_wh": [1.0], "soc_drop_pct": [1.0]}
    _fake_collect(monkeypatch, {"a": {"r": {m: [1.0, 0.0] for m in values}}})
    with pytest.raises(ValueError, match="zip"):
        gate.check(_base({"r": values}), None, gate.DEFAULT_TOLERANCE)


def test_a_better_rerun_is_no_regression_and_a_drop_of_exactly_the_tolerance_passes(monkeypatch):
    base = {"r": {"success_rate": [0.5, 0.5], "latency_p95_s": [1.0, 1.0], "energy_wh": [1.0, 1.0],
                  "soc_drop_pct": [1.0, 1.0]}}
    better = {"a": {"r": {"success_rate": [0.9, 0.9], "latency_p95_s": [0.1, 0.1], "energy_wh": [0.1, 0.1],
                          "soc_drop_pct": [0.0, 0.0]}}}
    _fake_collect(monkeypatch, better)
    assert not any(f.regressed for f in gate.check(_base(base), None, gate.DEFAULT_TOLERANCE))
    edge = {"a": {"r": {"success_rate": [0.25, 0.25], "latency_p95_s": [1.0, 1.0], "energy_wh": [1.0, 1.0],
                        "soc_drop_pct": [1.0, 1.0]}}}
    _fake_collect(monkeypatch, edge)
    (f, *_) = gate.check(_base(base), None, {**gate.DEFAULT_TOLERANCE, "success_rate": 0.25})
    assert (f.delta, f.limit, f.regressed) == (-0.25, 0.25, False)


def test_check_reruns_replacements_by_label_and_refuses_unknown_labels(monkeypatch):
    values = {"success_rate": [1.0, 1.0], "latency_p95_s": [1.0, 1.0], "energy_wh": [1.0, 1.0],
              "soc_drop_pct": [1.0, 1.0]}
    base = _base({"r": values})
    base["schedulers"]["b"] = copy.deepcopy(base["schedulers"]["a"])
    asked = _fake_collect(monkeypatch, {"a": {"r": values}, "b": {"r": values}})
    gate.check(base, None, gate.DEFAULT_TOLERANCE, schedulers={"b": "mod:New"})
    assert asked[-1][0] == {"a": "auction", "b": "mod:New"}
    gate.check(base, None, gate.DEFAULT_TOLERANCE, schedulers={})
    assert asked[-1][0] == {"a": "auction", "b": "auction"}
    with pytest.raises(ConfigError) as info:
        gate.check(base, None, gate.DEFAULT_TOLERANCE, schedulers={"z": "local", "c": "ga", "b": "local"})
    assert info.value.problems == ["--schedulers: c, z not in the baseline (it has a, b)"]


def test_the_junit_report_counts_cases_and_failures():
    from xml.etree import ElementTree as ET

    ok = gate.Finding("a", "r", "energy_wh", 1.0, 1.0, 0.0, 0.0, 0.05, False)
    bad = gate.Finding("a", "s", "success_rate", 0.5, 0.4, -0.1, 0.0, 0.02, True)
    text = gate.junit_xml([ok, bad, bad])
    decl, body = text.split("?>\n", 1)
    assert decl.startswith("<?xml version='1.0' encoding='") and body.startswith("<testsuite ")
    root = ET.fromstring(text.split("?>", 1)[1])
    assert root.attrib == {"name": "cohortsim-qos", "tests": "3", "failures": "2", "errors": "0"}
    assert [(c.get("classname"), c.get("name")) for c in root] == [
        ("cohortsim-qos.a.r", "energy_wh"), ("cohortsim-qos.a.s", "success_rate"), ("cohortsim-qos.a.s", "success_rate")]
    assert root[0].find("failure") is None
    failure = root[1].find("failure")
    assert failure.attrib == {"message": bad.describe(), "type": "QoSRegression"} and failure.text == bad.describe()
    assert len(list(root[1])) == 1
    assert ET.fromstring(gate.junit_xml([], suite="s").split("?>", 1)[1]).attrib == {
        "name": "s", "tests": "0", "failures": "0", "errors": "0"}


def test_gate_passes_on_itself_fails_on_a_regression_and_refuses_other_scenarios(tmp_path):
    qos = tmp_path / "qos.json"
    p = _cli("baseline", "--schedulers", "auction", "--seeds", "2", "--duration", "120",
             "--out", str(qos))
    assert p.returncode == 0, p.stderr
    base = json.loads(qos.read_text())
    jackal = base["schedulers"]["auction"]["robots"]["jackal"]["success_rate"]
    assert len(jackal["values"]) == 2 and jackal["std"] >= 0

    junit = tmp_path / "ok.xml"
    p = _cli("check", "--baseline", str(qos), "--junit", str(junit))
    assert p.returncode == 0, p.stderr + p.stdout
    suite = ET.parse(junit).getroot()
    assert suite.get("tests") == "12" and suite.get("failures") == "0"

    junit = tmp_path / "bad.xml"
    p = _cli("check", "--baseline", str(qos), "--junit", str(junit),
             "--schedulers", "auction=tests.test_gate:JackalNeverOffloads")
    assert p.returncode == 1
    assert "regression: auction/jackal success_rate" in p.stderr
    assert "husky success_rate" not in p.stderr
    failed = [c for c in ET.parse(junit).getroot() if c.find("failure") is not None]
    assert ("cohortsim-qos.auction.jackal", "success_rate") in {(c.get("classname"), c.get("name")) for c in failed}

    p = _cli("check", "paper-4devices", "--baseline", str(qos))
    assert p.returncode == 2 and "recorded for scenario 'paper-3robots'" in p.stderr
    p = _cli("check", "--baseline", str(qos), "--duration", "60")
    assert p.returncode == 2
    assert p.stderr.strip() == (f"error: {qos}: baseline was recorded over 120 s and this check would run "
                                "60 s; drop --duration (the check uses the baseline's) or record a "
                                "baseline of that duration")


def test_gate_bad_input_exits_2(tmp_path):
    p = _cli("check", "--baseline", str(tmp_path / "missing.json"))
    assert p.returncode == 2 and "baseline not found" in p.stderr
    (tmp_path / "x.json").write_text("{\"kind\": \"something\"}")
    p = _cli("check", "--baseline", str(tmp_path / "x.json"))
    assert p.returncode == 2 and "not a cohortsim QoS baseline" in p.stderr
    p = _cli("check", "--baseline", str(tmp_path / "x.json"), "--tolerance", "speed=3")
    assert p.returncode == 2 and "--tolerance" in p.stderr


def _robot_entry(d):
    return d["schedulers"]["auction"]["robots"]["husky"]


BAD_BASELINES = {  # what was changed in a good baseline -> the one line that names it
    "nan value": (lambda d: _robot_entry(d)["energy_wh"]["values"].__setitem__(0, float("nan")),
                  "schedulers.auction.robots.husky.energy_wh.values[0]: must be a finite number (got nan)"),
    "-inf mean": (lambda d: _robot_entry(d)["energy_wh"].__setitem__("mean", float("-inf")),
                  "schedulers.auction.robots.husky.energy_wh.mean: must be a finite number (got -inf)"),
    "robot deleted": (lambda d: d["schedulers"]["auction"]["robots"].pop("husky"),
                      "schedulers.auction.robots: husky missing (every robot of 'fault-sprint' is gated"),
    "robot renamed": (lambda d: d["schedulers"]["auction"]["robots"].__setitem__(
        "robbie", d["schedulers"]["auction"]["robots"].pop("husky")), "robbie is not a robot of 'fault-sprint'"),
    "values short": (lambda d: _robot_entry(d)["success_rate"]["values"].pop(),
                     "schedulers.auction.robots.husky.success_rate.values: 1 values for 2 seeds (one per seed)"),
    "values empty": (lambda d: _robot_entry(d)["success_rate"].__setitem__("values", []),
                     "success_rate.values: must have at least 1 item"),
    "metric removed": (lambda d: _robot_entry(d).pop("soc_drop_pct"), "husky: soc_drop_pct missing"),
    "no seeds": (lambda d: d.__setitem__("seeds", []), "seeds: must have at least 1 item (got [])"),
    "negative seed": (lambda d: d.__setitem__("seeds", [-1, 1]), "seeds[0]: must be >= 0 (got -1)"),
    "repeated seed": (lambda d: d.__setitem__("seeds", [0, 0]), "seeds: [0, 0] repeats a seed"),
    "duration as text": (lambda d: d.__setitem__("duration_s", "5"), "duration_s: must be a number (got '5')"),
    "plugin in the file": (lambda d: d["schedulers"]["auction"].__setitem__("scheduler", "nosuchmodule:X"),
                           "'nosuchmodule:X' is a plugin (module:Class) named in a file; cohortsim imports "
                           "it, and so runs its code, only with --allow-plugins"),
}


def test_a_baseline_is_checked_in_full_before_anything_runs(tmp_path):
    """Bad data in qos.json is bad input (exit 2, one line naming the field), never a pass and
    never a traceback; the gate's three exit codes are 0 pass, 1 regression, 2 bad input."""
    import copy

    qos = tmp_path / "qos.json"
    assert _cli("baseline", "fault-sprint", "--seeds", "2", "--duration", "5", "--jobs", "1",
                "--out", str(qos)).returncode == 0
    good = json.loads(qos.read_text())
    for name, (change, needle) in BAD_BASELINES.items():
        bad = copy.deepcopy(good)
        change(bad)
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(bad))  # NaN and -Infinity as Python's json writes them
        p = _cli("check", "fault-sprint", "--baseline", str(path), "--jobs", "1")
        assert p.returncode == 2 and needle in p.stderr, (name, p.returncode, p.stderr)
        assert "Traceback" not in p.stderr and p.stdout == "", name  # refused before any run
    p = _cli("check", "fault-sprint", "--baseline", str(qos), "--jobs", "1")
    assert p.returncode == 0 and "pass: 12 checks" in p.stdout, p.stderr


def test_a_baseline_recorded_with_another_profile_is_refused(tmp_path):
    """The fingerprint covers what the scenario names by reference: the same scenario file with an
    edited device profile is another configuration, and its baseline is refused."""
    import yaml

    from tests.paths import ROOT

    prof = yaml.safe_load((ROOT / "devices" / "jackal.yaml").read_text())
    (tmp_path / "my-jackal.yaml").write_text(yaml.safe_dump(prof))
    sc = yaml.safe_load((ROOT / "scenarios" / "stress" / "fault-sprint.yaml").read_text())
    for m in sc["fleet"]:
        if m["id"] == "jackal":
            m["profile"] = "my-jackal.yaml"
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    qos = tmp_path / "qos.json"
    args = ("--duration", "5", "--jobs", "1")
    assert _cli("baseline", str(tmp_path / "s.yaml"), "--seeds", "1", *args, "--out", str(qos)).returncode == 0
    prof["power"]["gpu_peak_w"] = prof["power"]["gpu_peak_w"] + 1.0
    (tmp_path / "my-jackal.yaml").write_text(yaml.safe_dump(prof))
    p = _cli("check", str(tmp_path / "s.yaml"), "--baseline", str(qos), "--jobs", "1")
    assert p.returncode == 2 and "baseline was recorded for scenario 'fault-sprint' (fingerprint" in p.stderr


def test_every_gated_metric_fails_when_worse_beyond_tolerance_and_passes_when_as_much_better():
    """Each metric in its catalogue direction: the baseline is shifted so that the rerun looks
    worse (or better) by twice the tolerance; only the worse one is a regression, and only on
    that metric."""
    import copy

    import cohortsim as cs
    from cohortsim.experiments.gate import DEFAULT_TOLERANCE, GATED, RELATIVE, check, make_baseline

    sc = cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 5.0})
    base = make_baseline(sc, {"auction": "auction"}, [0, 1], jobs=1)
    assert not any(f.regressed for f in check(base, sc, DEFAULT_TOLERANCE, jobs=1))
    expected = {"success_rate": True, "latency_p95_s": False, "energy_wh": False, "soc_drop_pct": False}
    assert {m: GATED[m].higher_is_better for m in GATED} == expected
    for m, higher_better in expected.items():
        for worse in (True, False):
            shifted = copy.deepcopy(base)
            for stats in (r[m] for r in shifted["schedulers"]["auction"]["robots"].values()):
                step = 2 * DEFAULT_TOLERANCE[m] * (abs(stats["mean"]) if m in RELATIVE else 1.0) + 1e-6
                # the rerun is worse when the baseline was better: higher for a higher-is-better metric
                sign = 1.0 if higher_better == worse else -1.0
                stats["values"] = [v + sign * step for v in stats["values"]]
                stats["mean"] += sign * step
            findings = check(shifted, sc, DEFAULT_TOLERANCE, jobs=1)
            bad = {(f.robot, f.metric) for f in findings if f.regressed}
            robots = set(base["schedulers"]["auction"]["robots"])
            assert bad == ({(r, m) for r in robots} if worse else set()), (m, worse, bad)
