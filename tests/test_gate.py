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
