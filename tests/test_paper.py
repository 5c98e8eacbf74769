"""The paper scenario: the collaborative auction beats the local Baseline on every robot."""

from __future__ import annotations

import pytest

import cohortsim as cs


def test_auction_beats_local_on_every_robot():
    local = cs.run("paper-3robots", "local", seed=0, duration_s=600)
    auction = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    for robot in ("husky", "jackal", "spot"):
        assert auction.success(robot) > local.success(robot), robot
    assert local.network["control_messages"] == 0
    assert auction.network["control_messages"] > 0
    assert all(local.devices[r]["offload_share"] == 0.0 for r in ("husky", "jackal", "spot"))


@pytest.mark.slow
def test_full_mission_baseline_lands_near_the_paper():
    paper = {"husky": 21.21, "jackal": 11.6, "spot": 10.3}
    s = cs.run("paper-3robots", "local", seed=0)
    for robot, ref in paper.items():
        assert abs(100 * s.success(robot) - ref) <= 10.0, robot
