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
