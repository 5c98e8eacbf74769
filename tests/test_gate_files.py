"""The QoS gate's files, pinned field by field: the JUnit report a CI reads, and the checks
that refuse a baseline naming other robots or an unrequested plugin."""

from __future__ import annotations

import copy
from xml.etree import ElementTree as ET

import pytest

import cohortsim as cs
from cohortsim.core.errors import ConfigError
from cohortsim.experiments.gate import Finding, junit_xml, make_baseline, validate_baseline


def _finding(robot: str, regressed: bool) -> Finding:
    return Finding("auction", robot, "success_rate", 0.5, 0.4 if regressed else 0.5,
                   -0.1 if regressed else 0.0, 0.01, 0.02, regressed)


def test_the_junit_report_has_a_case_per_check_and_a_failure_per_regression():
    found = [_finding("husky", False), _finding("jackal", True)]
    text = junit_xml(found, suite="qos")
    assert text.startswith("<?xml version='1.0' encoding='")
    root = ET.fromstring(text.split("?>", 1)[1])
    assert root.tag == "testsuite"
    assert root.attrib == {"name": "qos", "tests": "2", "failures": "1", "errors": "0"}
    cases = root.findall("testcase")
    assert [c.attrib for c in cases] == [{"classname": "qos.auction.husky", "name": "success_rate"},
                                         {"classname": "qos.auction.jackal", "name": "success_rate"}]
    assert cases[0].find("failure") is None
    failure = cases[1].find("failure")
    assert failure.attrib == {"message": found[1].describe(), "type": "QoSRegression"}
    assert failure.text == found[1].describe() == (
        "auction/jackal success_rate: 0.5 -> 0.4 (paired mean change -0.1, tolerance 0.02)")
    assert ET.fromstring(junit_xml([]).split("?>", 1)[1]).attrib["name"] == "cohortsim-qos"


@pytest.fixture(scope="module")
def sprint_baseline():
    sc = cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 5.0})
    return sc, make_baseline(sc, {"auction": "auction"}, [0], jobs=1)


def _problems(data, sc, **kw) -> list[str]:
    with pytest.raises(ConfigError) as info:
        validate_baseline(data, sc, "qos.json", **kw)
    return info.value.problems


def test_a_baseline_must_gate_every_robot_of_the_scenario_and_no_other(sprint_baseline):
    sc, base = sprint_baseline
    validate_baseline(base, sc, "qos.json")  # its own baseline passes
    hosts = [m.id for m in sc.fleet if m.role == "host"]
    bad = copy.deepcopy(base)
    robots = bad["schedulers"]["auction"]["robots"]
    robots["rover"] = robots.pop(hosts[-1])
    assert _problems(bad, sc) == [
        f"schedulers.auction.robots: {hosts[-1]} missing (every robot of 'fault-sprint' is gated: "
        f"{', '.join(hosts)})",
        f"schedulers.auction.robots: rover is not a robot of 'fault-sprint' (its robots: {', '.join(hosts)})"]


def test_a_plugin_named_in_a_baseline_is_imported_only_when_asked(sprint_baseline):
    sc, base = sprint_baseline
    plug = copy.deepcopy(base)
    plug["schedulers"]["auction"]["scheduler"] = "nosuchmod:Sched"
    assert _problems(plug, sc) == [
        "schedulers.auction.scheduler: 'nosuchmod:Sched' is a plugin (module:Class) named in a file; "
        "cohortsim imports it, and so runs its code, only with --allow-plugins"]
    validate_baseline(plug, sc, "qos.json", replaced={"auction"})  # the command line replaces it
    imported = _problems(plug, sc, allow_plugins=True)  # asked: it is imported, and is not there
    assert len(imported) == 1 and imported[0].startswith("schedulers.auction.scheduler: ")
    assert "nosuchmod" in imported[0]
