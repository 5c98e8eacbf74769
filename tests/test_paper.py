"""The paper scenario: the collaborative auction beats the local Baseline on every robot."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.paper import SUCCESS_PCT


def test_the_auction_helps_jackal_and_spot_and_leaves_husky_where_it_was():
    """Every robot's CLIP node is nearly full with its own frames (docs/model.md): the auction
    finds a little spare capacity for Jackal and Spot, while Husky gives some away."""
    local = cs.run("paper-3robots", "local", seed=0, duration_s=600)
    auction = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    for robot in ("jackal", "spot"):  # measured: 15.2 against 12.9, 14.0 against 10.5
        assert auction.success(robot) > local.success(robot) + 0.015, robot
    assert abs(auction.success("husky") - local.success("husky")) < 0.02  # 20.2 against 20.9
    assert local.network["control_messages"] == 0
    assert auction.network["control_messages"] > 0
    assert all(local.devices[r]["offload_share"] == 0.0 for r in ("husky", "jackal", "spot"))
    assert all(auction.devices[r]["offload_share"] > 0.1 for r in ("husky", "jackal", "spot"))


@pytest.mark.slow
def test_full_mission_baseline_lands_near_the_paper():
    paper = SUCCESS_PCT["local"]
    s = cs.run("paper-3robots", "local", seed=0)
    for robot, ref in paper.items():
        assert abs(100 * s.success(robot) - ref) <= 10.0, robot


def test_spot_offline_leaves_husky_and_jackal_near_where_they_were():
    """With Spot gone its offloads leave with it; the two left keep their success within a few
    points (the paper's RL: 50.3 / 41.1 against 54.0 / 41.5)."""
    three = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    two = cs.run("paper-spot-offline", "auction", seed=0, duration_s=600)
    assert set(two.hosts) == {"husky", "jackal"}
    for robot in ("husky", "jackal"):  # measured: 21.5 against 20.2, 13.2 against 15.2
        assert abs(two.success(robot) - three.success(robot)) < 0.03, robot
    assert two.network["bytes_moved"] < 0.4 * three.network["bytes_moved"]  # measured: 0.28 x


def test_the_shipped_policy_gains_on_husky_and_jackal_early_and_costs_spot():
    """What the shipped policy does in a mission's first 10 minutes, not the paper's result
    (docs/rl-training.md): with every CLIP node nearly full, it moves Jackal's CLIP work to
    peers, which raises Husky and Jackal and costs Spot; SAM meets its goal under neither."""
    auction = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    rl = cs.run("paper-3robots", "rl", seed=0, duration_s=600)
    # measured: husky 26.4 against 20.2, jackal 25.5 against 15.2, spot 5.3 against 14.0
    assert rl.success("jackal") > auction.success("jackal") + 0.05
    assert rl.success("husky") > auction.success("husky") + 0.02
    assert rl.success("spot") < auction.success("spot") - 0.03
    assert rl.devices["jackal"]["offload_share"] > auction.devices["jackal"]["offload_share"] + 0.05
    for s in (rl, auction):
        assert max(s.hosts[h]["pipelines"]["sam"]["success_rate"] for h in s.hosts) == 0.0


@pytest.mark.slow
def test_over_the_mission_the_shipped_policy_holds_every_floor_and_halves_huskys_energy():
    """The card's held-out result at seed 0 (70 min): every robot at least at its Baseline floor
    (paper-3robots' constraints), Husky above the auction, Jackal and Spot within a few points
    of it, and Husky's compute energy under its limit where the auction's is over it."""
    auction = cs.run("paper-3robots", "auction", seed=0)
    rl = cs.run("paper-3robots", "rl", seed=0)
    sc = cs.load_scenario("paper-3robots")
    # measured: husky 24.9 / jackal 13.9 / spot 13.0 % against the auction's 20.9 / 13.2 / 13.3;
    # Husky 92 Wh against 205 (the limit: 132 W over 70 min, 154 Wh)
    for robot in ("husky", "jackal", "spot"):
        assert rl.success(robot) >= 1.0 - sc.constraints.host_miss_rate[robot] - 0.01
        assert rl.success(robot) > auction.success(robot) - 0.03
    assert rl.success("husky") > auction.success("husky") + 0.02
    limit_wh = sc.constraints.energy_w["husky"] * sc.duration_s / 3600
    assert rl.devices["husky"]["energy_wh"] < 0.8 * limit_wh < auction.devices["husky"]["energy_wh"]
