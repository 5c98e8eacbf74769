"""Conservation of frames on every bundled scenario, and failures that are re-auctioned."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.kernel.world import ConservationError


@pytest.mark.parametrize("name", sorted(cs.bundled_scenarios()))
@pytest.mark.parametrize("scheduler", ["local", "auction"])
def test_every_bundled_scenario_conserves_frames(name, scheduler):
    s = cs.run(name, scheduler, duration_s=150)
    for host in s.hosts.values():
        for p in host["pipelines"].values():
            assert p["generated"] == p["completed"] + p["dropped"] + p["failed"] + p["in_flight"]
            assert p["generated"] > 0
            assert 0.0 <= p["success_rate"] <= 1.0
            assert p["successes"] <= p["completed"] - p["deadline_misses"]


def test_a_lost_frame_is_a_conservation_error():
    world = cs.World(cs.load_scenario("paper-3robots"), "local", seed=0)
    world.run(until=10.0)
    world.sources[0].stats.completed -= 1  # pretend the kernel dropped a frame on the floor
    with pytest.raises(ConservationError, match="husky/clip"):
        world.check_conservation()


def test_failure_mid_stage_is_reauctioned_and_nothing_vanishes():
    s = cs.run("fault-storm", "auction", trace=True)
    lost = [r for r in s.trace if r["outcome"] == "lost"]
    assert lost, "the scenario crashes devices that hold work"
    done = {(r["frame_id"], r["stage"]) for r in s.trace if r["outcome"] == "done"}
    reran = sum((r["frame_id"], r["stage"]) in done for r in lost)
    assert reran >= 0.9 * len(lost)  # the rest belong to frames that failed with their host
    kinds = {e[2] for e in s.events}
    assert {"fail:fail", "join", "leave", "fail:random"} <= kinds
    assert s.devices["laptop"]["stages_run"] > 0  # the late joiner took work
