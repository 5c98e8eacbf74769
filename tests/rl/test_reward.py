"""The team reward's graded frame cost: hand-worked cases and its bookkeeping in a live world."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

import cohortsim as cs
from cohortsim.kernel.frames import Outcome
from cohortsim.kernel.world import World
from cohortsim.rl.reward import TeamReward, frame_cost


def _source(budget_s: float, fps_goal: float, trailing_fps: float) -> SimpleNamespace:
    stats = SimpleNamespace(fps_goal=fps_goal, trailing_fps=lambda now: trailing_fps)
    return SimpleNamespace(budget_s=budget_s, stats=stats, stage_path=SimpleNamespace(env=SimpleNamespace(now=9.0)))


@pytest.mark.parametrize(("outcome", "latency", "success", "fps", "expected"), [
    (Outcome.COMPLETED, 0.5, True, 4.0, 0.0),  # a success costs nothing
    (Outcome.DROPPED, math.nan, False, 4.0, 1.0),  # lost: the whole frame
    (Outcome.FAILED, math.nan, False, 4.0, 1.0),
    (Outcome.COMPLETED, 1.5, False, 4.0, 0.5),  # 50 % over its 1 s budget, goal met
    (Outcome.COMPLETED, 5.0, False, 4.0, 1.0),  # lateness is capped at 1
    (Outcome.COMPLETED, 0.9, False, 1.0, 0.75),  # on time at a quarter of the 4 FPS goal
    (Outcome.COMPLETED, 1.2, False, 3.0, 0.25),  # late 0.2 and short 0.25: the larger counts
])
def test_frame_cost_grades_how_far_a_frame_missed(outcome, latency, success, fps, expected):
    assert frame_cost(_source(1.0, 4.0, fps), outcome, latency, success) == pytest.approx(expected)


def test_graded_costs_add_up_and_lie_between_the_drops_and_the_misses():
    """Per host and per pipeline the graded costs sum to the fleet's; every miss costs at most 1
    and every drop exactly 1, so drops <= cost <= misses."""
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 60.0})
    world = World(sc, "auction", 0, base_dir=sc.base_dir)
    reward = TeamReward(world)
    world.run()
    cost = reward.cost
    ok, miss, _, by_host, by_pipe = reward.drain()
    dropped = sum(p.dropped + p.failed for p in world.collector.pipelines.values())
    assert ok > 100 and miss > 100
    assert sum(v[2] for v in by_host.values()) == pytest.approx(cost)
    assert sum(v[2] for v in by_pipe.values()) == pytest.approx(cost)
    assert dropped <= cost < miss
    assert dropped < cost  # some completed misses cost a part of a frame
    assert reward.cost == 0.0  # drained
