"""The paper scenario: the collaborative auction beats the local Baseline on every robot."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.paper import SUCCESS_PCT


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
    paper = SUCCESS_PCT["local"]
    s = cs.run("paper-3robots", "local", seed=0)
    for robot, ref in paper.items():
        assert abs(100 * s.success(robot) - ref) <= 10.0, robot


def test_spot_offline_frees_the_shared_gpus_for_husky_and_jackal():
    """Under the paper's rule every GPU is saturated by SAM; Spot's offloads leave with Spot."""
    three = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    two = cs.run("paper-spot-offline", "auction", seed=0, duration_s=600)
    assert set(two.hosts) == {"husky", "jackal"}
    for robot in ("husky", "jackal"):  # measured: 40.6 against 26.8, 40.6 against 22.7
        assert two.success(robot) > three.success(robot) + 0.05, robot
    assert two.network["bytes_moved"] < 0.7 * three.network["bytes_moved"]  # measured: 0.53 x


def test_the_shipped_policy_beats_the_auction_on_every_robot():
    auction = cs.run("paper-3robots", "auction", seed=1, duration_s=300)
    rl = cs.run("paper-3robots", "rl", seed=1, duration_s=300)
    for robot in ("husky", "jackal", "spot"):
        assert rl.success(robot) > auction.success(robot) + 0.2, robot
    # how: the SAM chain is given up so that CLIP runs on free GPUs (docs/rl-training.md)
    clip = [rl.hosts[h]["pipelines"]["clip"]["success_rate"] for h in rl.hosts]
    sam = [rl.hosts[h]["pipelines"]["sam"]["success_rate"] for h in rl.hosts]
    assert min(clip) > 0.8 and max(sam) < 0.1
