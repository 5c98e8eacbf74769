"""The offer rule is the protocol's (``protocol.offer``), the same for every decision maker."""

from __future__ import annotations

import json

import pytest

import cohortsim as cs
from cohortsim.core.errors import ConfigError
from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.registry import make_scheduler
from cohortsim.schedulers.auction import AuctionScheduler
from tests.clirun import run_cli
from tests.paths import DATA

GOLDEN = json.loads((DATA / "protocol-golden.json").read_text())


def scenario(offer: str, base: str = "paper-3robots") -> cs.Scenario:
    return cs.with_changes(cs.load_scenario(base), {"protocol.offer": offer})


def offers_of(views) -> list[tuple[str, str, str, float, float]]:  # noqa: ANN001
    """(stage, offered processor, default processor, offered cost, best cost) per bidder."""
    out = []
    for v in views:
        stage = v.request.stage
        best = min(v.cost_on(p) for p in v.options)
        out.append((stage, v.placement.processor, v.device.placement[stage].processor,
                    v.cost_on(v.placement), best))
    return out


def spy(inner: Scheduler) -> Scheduler:
    """Wrap a scheduler so every call for bids it sees is recorded before it decides."""
    seen: list = []
    choose = inner.choose

    def recording_choose(request, bidders):  # noqa: ANN001, ANN202
        seen.extend(offers_of(bidders))
        return choose(request, bidders)

    inner.choose = recording_choose
    inner.seen = seen
    return inner


def check_rule(seen: list, offer: str) -> None:
    assert len(seen) > 100
    if offer == "device":
        assert all(p == default for _, p, default, _, _ in seen)
    else:
        assert all(cost == best for *_, cost, best in seen)
        # the rule bites: light CLIP stages are offered on an idle CPU some of the time
        assert any(p == "cpu" and default == "gpu" for _, p, default, _, _ in seen)


@pytest.mark.parametrize("offer", ["device", "processor"])
@pytest.mark.parametrize("name", ["auction", "ga", pytest.param("rl", marks=pytest.mark.torch)])
def test_every_scheduler_sees_the_scenarios_offers(name, offer):
    sched = spy(make_scheduler(name))
    cs.run(scenario(offer), sched, seed=0, duration_s=30)
    check_rule(sched.seen, offer)


@pytest.mark.heavy
@pytest.mark.parametrize("offer", ["device", "processor"])
def test_the_collector_and_the_env_see_the_same_offers(offer):
    pytest.importorskip("pettingzoo")
    from cohortsim.env.core import FleetSimulation
    from cohortsim.rl.dataset import RecordingScheduler

    rec = spy(RecordingScheduler(make_scheduler("auction")))
    cs.run(scenario(offer), rec, seed=0, duration_s=30)
    check_rule(rec.seen, offer)
    sim = FleetSimulation(cs.with_changes(scenario(offer), {"duration_s": 30.0}), seed=0)
    seen = []
    while (d := sim.next_decision()) is not None:
        seen.extend(offers_of(d.bidders))
        sim.resolve(0)
    check_rule(seen, offer)


@pytest.mark.heavy
@pytest.mark.parametrize("key", ["auction device", "auction processor", "ga device"])
def test_moving_the_rule_changed_no_result(key):
    """Recorded before the rule moved from the schedulers' cpu_offers option to the scenario, on
    the stage model (then the only one)."""
    sched, offer = key.split()
    d = cs.run(scenario(offer, "paper-3robots-stage"), sched, seed=0, duration_s=120).to_dict()
    got = {"stages": d["stages_executed"], "succ": {h: d["hosts"][h]["success_rate"] for h in d["hosts"]},
           "bytes": d["network"]["bytes_moved"],
           "energy": {k: v["energy_wh"] for k, v in d["devices"].items()}}
    assert got == GOLDEN[key]


def test_the_paper_scenarios_use_the_papers_rule():
    for name in ("paper-3robots", "paper-4devices", "paper-spot-offline", "paper-yolo-stress"):
        assert cs.load_scenario(name).protocol.offer == "device", name


def test_the_rule_lives_in_the_scenario_alone():
    """The schedulers' old ``cpu_offers`` option is gone: the rule is the scenario's."""
    with pytest.raises(TypeError):
        AuctionScheduler(cpu_offers=True)
    with pytest.raises(ConfigError, match=r"protocol\.offer"):
        cs.with_changes(cs.load_scenario("paper-3robots"), {"protocol.offer": "cheapest"})


def cli(*args: str):  # noqa: ANN202 - tests/clirun.Result
    return run_cli(*args)


@pytest.mark.torch  # the CLI imports the trainer
def test_set_reaches_the_scenario_and_bad_sets_exit_2(tmp_path):
    p = cli("run", "paper-3robots-stage", "-s", "auction", "--set", "protocol.offer=processor", "--duration", "60",
            "--json")
    assert p.returncode == 0, p.stderr
    processor = json.loads(p.stdout)
    device = cs.run("paper-3robots-stage", "auction", duration_s=60).to_dict()
    # under the stage model, with CPU offers the light CLIP stages leave the SAM-saturated GPUs
    # for idle CPUs
    assert processor["devices"]["husky"]["cpu_util"] > device["devices"]["husky"]["cpu_util"] + 0.05
    assert processor["hosts"]["husky"]["success_rate"] > device["hosts"]["husky"]["success_rate"] + 0.3
    bad = cli("run", "--set", "protocol.offer=cheapest", "--duration", "5")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.startswith("error: --set: protocol.offer:") and len(bad.stderr.splitlines()) == 1
    assert cli("compare", "--set", "network.nope=1", "--seeds", "1,").stderr == "error: --set: network.nope: unknown key\n"
    assert cli("compare", "--set", "network.nope.deeper=1", "--seeds", "1,").stderr == "error: --set: network.nope: unknown key\n"
    assert cli("baseline", "--set", "fleet.spott.initial_soc=0.5", "--out", str(tmp_path / "q.json")).returncode == 2
    assert not (tmp_path / "q.json").exists()
    assert "PATH=VALUE" in cli("train", "--out", str(tmp_path / "p"), "--set", "protocol.offer").stderr
    refused = cli("run", "-o", "cpu_offers=true", "--duration", "5")
    assert refused.returncode == 2 and "unknown option 'cpu_offers'" in refused.stderr
