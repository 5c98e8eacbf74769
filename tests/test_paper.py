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


def test_the_shipped_policy_favours_jackal_and_gives_spot_up():
    """What the shipped policy does, not the paper's result (docs/rl-training.md): with every
    CLIP node nearly full, it moves Jackal's CLIP work to peers, which raises Jackal and costs
    Spot; SAM meets its goal under neither."""
    auction = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    rl = cs.run("paper-3robots", "rl", seed=0, duration_s=600)
    # measured: jackal 25.3 against 15.2, spot 10.1 against 14.0
    assert rl.success("jackal") > auction.success("jackal") + 0.05
    assert rl.success("spot") < auction.success("spot")
    assert rl.devices["jackal"]["offload_share"] > auction.devices["jackal"]["offload_share"] + 0.1
    for s in (rl, auction):
        assert max(s.hosts[h]["pipelines"]["sam"]["success_rate"] for h in s.hosts) == 0.0


@pytest.mark.slow
def test_over_the_mission_the_shipped_policy_beats_the_auction_on_the_fleet_but_not_on_spot():
    """The card's held-out result at seed 0 (70 min): more of the fleet's frames succeed than
    under the auction, Husky and Jackal gain, Spot loses."""
    auction = cs.run("paper-3robots", "auction", seed=0)
    rl = cs.run("paper-3robots", "rl", seed=0)
    robots = ("husky", "jackal", "spot")
    assert sum(rl.success(r) for r in robots) > sum(auction.success(r) for r in robots) + 0.15
    assert rl.success("jackal") > auction.success("jackal") + 0.1
    assert rl.success("spot") < auction.success("spot")
