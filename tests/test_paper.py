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


def test_spot_offline_keeps_husky_and_jackal_within_ten_points():
    three = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    two = cs.run("paper-spot-offline", "auction", seed=0, duration_s=600)
    assert set(two.hosts) == {"husky", "jackal"}
    for robot in ("husky", "jackal"):
        assert abs(two.success(robot) - three.success(robot)) <= 0.10, robot


def test_device_only_auction_option_reaches_the_cli():
    import json
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "cohortsim", "run", "-s", "auction", "-o",
                        "cpu_offers=false", "--duration", "60", "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    device_only = json.loads(p.stdout)
    full = cs.run("paper-3robots", "auction", duration_s=60).to_dict()
    # without CPU offers the light CLIP stages wait behind SAM on the GPUs
    assert device_only["devices"]["husky"]["cpu_util"] < full["devices"]["husky"]["cpu_util"]
