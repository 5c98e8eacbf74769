"""The collector held back during a run: frozen setup and rare passes inside, all restored after,
even when the run raises; a world's run leaves the collector as it found it."""

from __future__ import annotations

import gc

import pytest

import cohortsim as cs
from cohortsim.core.collector import RUN_THRESHOLD, relaxed_collector


def test_inside_the_setup_is_frozen_and_passes_are_rare_and_after_both_are_restored() -> None:
    before = gc.get_threshold()
    with relaxed_collector():
        assert gc.get_threshold() == RUN_THRESHOLD
        assert gc.get_freeze_count() > 0  # what existed is set aside
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    with pytest.raises(RuntimeError, match="boom"), relaxed_collector():
        raise RuntimeError("boom")
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0


def test_the_collector_still_runs_by_itself_inside_and_frees_cycles() -> None:
    class Node:
        pass

    with relaxed_collector():
        passes = gc.get_stats()[0]["collections"]
        freed = gc.get_stats()[0]["collected"]
        for _ in range(2 * RUN_THRESHOLD[0]):  # cyclic garbage, more than a young pass's worth
            a, b = Node(), Node()
            a.other, b.other = b, a
        del a, b
        assert gc.get_stats()[0]["collections"] > passes  # no gc.collect() here: it ran on its own
        assert gc.get_stats()[0]["collected"] > freed


def test_a_worlds_run_leaves_the_collector_as_it_found_it() -> None:
    before = gc.get_threshold()
    seen = []
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 5.0})
    world = cs.World(sc, "local", seed=0)
    world.run(progress=lambda now: seen.append(gc.get_threshold()), chunks=2)
    assert seen == [RUN_THRESHOLD, RUN_THRESHOLD]
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
