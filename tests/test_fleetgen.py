"""Synthetic fleets and neighbour-limited auctions (what keeps large fleets affordable)."""

from __future__ import annotations

import pytest
import yaml

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.experiments.fleetgen import generate_fleet
from tests.clirun import run_cli


def test_generated_fleet_is_valid_and_mixed():
    data = generate_fleet(30, seed=3)
    sc = validate_scenario(data)
    profiles = [m.profile for m in sc.fleet]
    assert profiles.count("husky") == profiles.count("jackal") == profiles.count("spot") == 10
    assert profiles.count("linux-laptop") == 3
    assert sc.network.max_bidders == 6 and sc.network.channels == 4
    assert all(m.mobility.kind == "random_waypoint" for m in sc.fleet if m.role == "host")
    assert generate_fleet(30, seed=3) == data and generate_fleet(30, seed=4) != data


@pytest.mark.source_only
def test_auctions_call_only_the_nearest_neighbours():
    sc = validate_scenario(generate_fleet(20, seed=1, duration_s=30.0))
    world = cs.World(sc, "auction", seed=0)
    sizes = []
    original = world.bid_window.call

    def spy(req):
        views, wait, msgs = original(req)
        sizes.append(len(views))
        return views, wait, msgs

    world.bid_window.call = spy
    world.run()
    assert sizes and max(sizes) <= 1 + 6  # the host and at most six neighbours
    s = cs.summarize(world)
    assert s.stages_executed > 0 and s.network["control_messages"] > 0


def test_fleet_command_writes_a_runnable_scenario(tmp_path):
    out = tmp_path / "f.yaml"
    p = run_cli("fleet", "--robots", "5", "--area", "80x60", "--duration", "20", "--out", str(out))
    assert p.returncode == 0, p.stderr
    data = yaml.safe_load(out.read_text())
    assert data["area"] == {"width_m": 80.0, "height_m": 60.0} and len(data["fleet"]) == 5
    s = cs.run(out, "auction")
    assert s.sim_time_s == 20.0
    p = run_cli("fleet", "--robots", "5", "--area", "big", "--out", str(out))
    assert p.returncode == 2 and "--area" in p.stderr
