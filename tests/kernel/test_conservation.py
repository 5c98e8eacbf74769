"""Conservation of frames on every bundled scenario, and failures that are re-auctioned."""

from __future__ import annotations

from collections import Counter

import pytest

import cohortsim as cs
from cohortsim.kernel.world import ConservationError


@pytest.mark.heavy
@pytest.mark.parametrize("name", sorted(cs.bundled_scenarios()))
@pytest.mark.parametrize("scheduler", ["local", "auction"])
def test_every_bundled_scenario_conserves_frames(name, scheduler):
    # counted independently of the kernel's own counters: every frame's end through the frame
    # hook, and the frames still in flight from the hosts' holdings
    world = cs.World(cs.load_scenario(name), scheduler)
    ends: Counter[tuple[str, str, str]] = Counter()
    world.frame_hook = lambda src, frame, outcome, latency, ok: ends.update(
        [(src.host.id, src.pipeline, outcome)])
    world.run(until=150.0)
    s = cs.summarize(world)
    for src in world.sources:
        p = s.hosts[src.host.id]["pipelines"][src.pipeline]
        flying = sum(f.source is src for f in world.holdings.hosted_by(src.host))
        key = (src.host.id, src.pipeline)
        assert p["generated"] == (ends[(*key, "completed")] + ends[(*key, "dropped")]
                                  + ends[(*key, "failed")] + flying) > 0
        assert (p["completed"], p["dropped"], p["failed"], p["in_flight"]) == (
            ends[(*key, "completed")], ends[(*key, "dropped")], ends[(*key, "failed")], flying)
        assert p["successes"] <= p["completed"] - p["deadline_misses"]


def test_a_lost_frame_is_a_conservation_error():
    world = cs.World(cs.load_scenario("paper-3robots"), "local", seed=0)
    world.run(until=10.0)
    world.sources[0].stats.completed -= 1  # pretend the kernel dropped a frame on the floor
    with pytest.raises(ConservationError, match="husky/clip"):
        world.check_conservation()


@pytest.mark.heavy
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
