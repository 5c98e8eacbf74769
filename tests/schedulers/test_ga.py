"""The genetic algorithm: finds a brute-force optimum, is deterministic, validates options."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import cohortsim as cs
from cohortsim.protocol.registry import SchedulerError, make_scheduler
from cohortsim.schedulers.evolver import EvolverSettings, evolve


def _tiny_problem():
    """7 stages on 3 devices: per-assignment costs plus a congestion term (load squared)."""
    rng = np.random.default_rng(42)
    base = rng.uniform(1.0, 5.0, size=(7, 3))
    allowed = np.ones((7, 3), dtype=bool)
    allowed[2, 0] = False  # stage 2 cannot run on device 0
    allowed[5, 2] = False

    def cost(pop: np.ndarray) -> np.ndarray:
        g = np.arange(pop.shape[1])
        c = base[g, pop].sum(axis=1)
        loads = np.stack([(pop == d).sum(axis=1) for d in range(3)], axis=1)
        c = c + 0.8 * (loads**2).sum(axis=1)
        return np.where(allowed[g, pop].all(axis=1), c, np.inf)

    return cost, allowed


def test_ga_finds_the_brute_force_optimum():
    cost, allowed = _tiny_problem()
    every = np.array(list(itertools.product(range(3), repeat=7)))
    brute = cost(every)
    best_cost = brute.min()
    ops = EvolverSettings(population=30, generations=40)
    best, found = evolve(cost, allowed, ops, np.random.default_rng(0))
    assert found == pytest.approx(best_cost)
    assert allowed[np.arange(7), best].all()


def test_ga_is_deterministic_under_the_seed():
    cost, allowed = _tiny_problem()
    ops = EvolverSettings(population=12, generations=5)
    a = evolve(cost, allowed, ops, np.random.default_rng(7))
    b = evolve(cost, allowed, ops, np.random.default_rng(7))
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    s1 = cs.run("paper-3robots", "ga", seed=4, duration_s=60).to_dict()
    s2 = cs.run("paper-3robots", "ga", seed=4, duration_s=60).to_dict()
    s1.pop("wall_time_s"), s2.pop("wall_time_s")
    assert s1 == s2


def test_ga_plans_periodically_and_never_adapts_between_plans():
    ga = make_scheduler("ga", interval_s=20.0)
    world = cs.World(cs.load_scenario("paper-3robots"), ga, seed=0)
    world.run(until=59.0)
    assert ga.plans_made == 3  # t = 0, 20, 40
    assert len(ga.plan) == 3 * 2 * 4 * 3  # hosts x pipelines x slots x stages


def test_ga_beats_local_on_the_paper_scenario():
    local = cs.run("paper-3robots", "local", seed=0, duration_s=300)
    ga = cs.run("paper-3robots", "ga", seed=0, duration_s=300)
    assert sum(ga.success(r) for r in ga.hosts) > sum(local.success(r) for r in local.hosts)


def test_ga_options_are_validated():
    with pytest.raises(SchedulerError, match="population: must be >= 4"):
        make_scheduler("ga", population=2)
    with pytest.raises(SchedulerError, match="bogus: unknown key"):
        make_scheduler("ga", bogus=1)
    with pytest.raises(SchedulerError, match="elite must be smaller"):
        make_scheduler("ga", population=4, elite=4)
