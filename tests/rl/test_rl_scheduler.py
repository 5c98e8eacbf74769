"""The rl scheduler: loads a policy folder, refuses ones that do not fit, masks joiners."""

from __future__ import annotations

import json

import pytest

from tests.clirun import run_cli

torch = pytest.importorskip("torch")

import cohortsim as cs  # noqa: E402
from cohortsim.protocol.registry import SchedulerError, make_scheduler  # noqa: E402
from cohortsim.rl.bc import BCConfig, train_bc  # noqa: E402
from cohortsim.rl.checkpoint import load_policy, save_policy  # noqa: E402
from cohortsim.rl.dataset import valid_rows, winner_weights  # noqa: E402
from cohortsim.rl.networks import SharedActor  # noqa: E402
from cohortsim.rl.scheduler import RLScheduler  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM  # noqa: E402
from tests.rl.test_bc import _data  # noqa: E402


@pytest.fixture(scope="module")
def policy(tmp_path_factory):
    a = _data(duration=40.0)
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    train_bc(actor, a, valid_rows(a), winner_weights(a["winner"], 3), BCConfig(epochs=3),
             torch.Generator().manual_seed(0))
    folder = tmp_path_factory.mktemp("pol") / "bc"
    save_policy(folder, actor, {"profiles": ["husky", "jackal", "spot"], "phases": ["A"],
                                "scenario": "paper-3robots", "seed": 0})
    return folder


def test_policy_round_trip_and_deterministic_runs(policy):
    actor, card = load_policy(policy)
    assert card["phases"] == ["A"] and card["schema_version"] == 1
    a = cs.run("paper-3robots", RLScheduler(policy=str(policy)), seed=1, duration_s=30).to_dict()
    b = cs.run("paper-3robots", RLScheduler(policy=str(policy)), seed=1, duration_s=30).to_dict()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b and a["stages_executed"] > 0 and a["network"]["control_messages"] > 0


def test_a_joining_laptop_takes_the_most_similar_profile(policy):
    rl = RLScheduler(policy=str(policy))
    cs.World(cs.load_scenario("paper-4devices"), rl, seed=0)
    assert rl.masked == {"laptop": "husky"}  # as in the paper: similar compute to Husky


def test_checkpoints_that_do_not_fit_are_refused(policy, tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "actor.pt").write_bytes((policy / "actor.pt").read_bytes())
    card = json.loads((policy / "card.json").read_text())
    card["observation_fields"] = card["observation_fields"][:-1]
    (bad / "card.json").write_text(json.dumps(card))
    with pytest.raises(SchedulerError, match="observation_fields do not match"):
        make_scheduler("rl", policy=str(bad))
    p = run_cli("run", "-s", "rl", "-o", f"policy={bad}", "--duration", "5")
    assert p.returncode == 2 and "observation_fields" in p.stderr and "Traceback" not in p.stderr
    card["observation_fields"] = json.loads((policy / "card.json").read_text())["observation_fields"]
    card["schema_version"] = 99
    (bad / "card.json").write_text(json.dumps(card))
    with pytest.raises(SchedulerError, match="schema_version 99"):
        make_scheduler("rl", policy=str(bad))


def test_a_missing_policy_is_a_clear_error(tmp_path):
    with pytest.raises(SchedulerError, match="no policy at"):
        make_scheduler("rl", policy=str(tmp_path / "nothing"))


def test_the_shipped_policy_loads_and_its_card_tells_how_it_was_made():
    rl = make_scheduler("rl")
    card = rl.card
    assert card["scenario"] == "paper-3robots" and card["phases"] == ["A", "B", "C"]
    assert card["command"].startswith("cohortsim train paper-3robots") and f"--seed {card['seed']}" in card["command"]
    assert card["protocol_offer"] == "device"  # trained in the paper's regime
    assert card["held_out"]["A"]["held_out_agreement"] > 0.85  # the auction keeps most stages home
    held = card["held_out"]
    # measured (seeds 0-2, 70 min): Phase C 25.0 / 13.6 / 12.8 %, the auction 22.2 / 12.8 /
    # 13.9, the clone 16.8 / 7.4 / 21.7. Every robot holds its floor (the Baseline's success) and
    # the fleet gains a little on the auction, but the target of +5 points on every robot is not
    # met and Spot stays just under the auction (docs/rl-training.md)
    sc = cs.load_scenario("paper-3robots")
    success = {k: held[k]["eval"]["success"] for k in ("A", "C", "auction")}
    for robot, miss in sc.constraints.host_miss_rate.items():
        assert success["C"][robot] >= 100 * (1 - miss), robot
    assert sum(success["C"].values()) > sum(success["auction"].values()) + 2
    assert success["C"]["husky"] > success["auction"]["husky"] + 2
    assert success["C"]["spot"] < success["auction"]["spot"]
    kept = held["C"]["kept"]  # the best-feasible window's actor, not the last update's
    assert 10 <= kept["update"] < card["updates"] and kept["violation"] >= 0
    for dev, limit in cs.load_scenario("paper-3robots").constraints.energy_w.items():
        assert held["C"]["eval"]["compute_w"][dev] <= limit, dev
    assert "in_progress" not in card
    assert set(card["eval_seeds"]).isdisjoint(range(10_000, 20_000))
    world = cs.World(cs.with_changes(cs.load_scenario("paper-4devices"), {"duration_s": 5.0}), rl, seed=0)
    world.run()
    devices = cs.summarize(world).to_dict()["devices"]
    assert devices["laptop"]["policy_profile"] == "husky" and "policy_profile" not in devices["spot"]


@pytest.mark.parametrize("kind, needle", [
    ("text", "actor.pt is not a torch weights file (KeyError)"),
    ("empty", "actor.pt is not a torch weights file (EOFError, empty)"),
    ("folder", "actor.pt is not a file"),
    ("missing", "actor.pt missing"),
])
def test_a_broken_weights_file_is_one_line_naming_it(tmp_path, kind, needle):
    import shutil

    from tests.clirun import run_cli
    from tests.paths import ROOT

    folder = tmp_path / "p"
    shutil.copytree(ROOT / "policies" / "cohort-paper", folder)
    (folder / "actor.pt").unlink()
    if kind == "text":
        (folder / "actor.pt").write_text("hello")
    elif kind == "empty":
        (folder / "actor.pt").write_bytes(b"")
    elif kind == "folder":
        (folder / "actor.pt").mkdir()
    p = run_cli("run", "paper-3robots", "-s", "rl", "-o", f"policy={folder}", "--duration", "2")
    assert p.returncode == 2 and p.stderr.strip() == f"error: scheduler 'rl': policy {folder}: {needle}"
    assert "weights_only" not in p.stderr
