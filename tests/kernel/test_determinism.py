"""Determinism and common random numbers."""

from __future__ import annotations

import json

import pytest

import cohortsim as cs


def _doc(summary) -> str:
    d = summary.to_dict()
    d.pop("wall_time_s")
    return json.dumps(d, sort_keys=True)


@pytest.mark.heavy
def test_same_seed_gives_identical_summary():
    a = cs.run("paper-3robots", "auction", seed=5, duration_s=120)
    b = cs.run("paper-3robots", "auction", seed=5, duration_s=120)
    assert _doc(a) == _doc(b)


@pytest.mark.heavy
def test_different_seeds_differ():
    a = cs.run("paper-3robots", "auction", seed=5, duration_s=120)
    b = cs.run("paper-3robots", "auction", seed=6, duration_s=120)
    assert _doc(a) != _doc(b)


def _arrivals(scenario, scheduler):
    world = cs.World(cs.load_scenario(scenario) if isinstance(scenario, str) else scenario, scheduler, seed=2)
    log = []
    world.arrival_hook = lambda host, pipe, t: log.append((host, pipe, t))
    world.run(until=90.0)
    return log, world


def test_changing_the_scheduler_leaves_arrivals_failures_and_shadowing_identical():
    sc = cs.load_scenario("fault-storm")
    local, wl = _arrivals(sc, "local")
    auction, wa = _arrivals(sc, "auction")
    assert len(local) > 1000
    assert local == auction
    # random failures come from the devices' own streams, not from the scheduler's
    assert [e for e in wl.events if "random" in e[2]] == [e for e in wa.events if "random" in e[2]]
    # shadowing is a function of time per link, whoever asked for it
    pairs = [("husky", "jackal"), ("jackal", "spot")]
    for a, b in pairs:
        key = (a, b) if a < b else (b, a)
        sl, sa = wl.network._shadowing(key), wa.network._shadowing(key)
        assert sl.at(95.5) == sa.at(95.5)


def test_streams_are_keyed_by_name_not_by_order():
    from cohortsim.core.rng import Streams

    s = Streams(11)
    first = s.py("arrivals", "husky", "clip").random()
    s.py("something", "else").random()
    assert Streams(11).py("arrivals", "husky", "clip").random() == first
    assert Streams(12).py("arrivals", "husky", "clip").random() != first
