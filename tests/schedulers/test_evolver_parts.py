"""The evolver's parts: draws only of allowed devices, the seeds in the first population, each
operator on its own (selection, crossover, mutation), and the edge cases it refuses or skips."""

from __future__ import annotations

import numpy as np
import pytest

from cohortsim.schedulers.evolver import EvolverSettings, _random_allowed, evolve


def test_each_draw_is_the_kth_allowed_device_in_fleet_order_in_a_large_fleet():
    """A uniform draw u over a gene's c allowed devices picks the floor(u c)-th of them in fleet
    order; with 40 devices (past the size where numpy's default sort is still stable) too."""
    rng = np.random.default_rng(3)
    allowed = rng.random((5, 40)) < 0.4
    allowed[:, 7] = True
    got = _random_allowed(allowed, 50, np.random.default_rng(11))
    u = np.random.default_rng(11).random((50, 5))
    for i in range(50):
        for g in range(5):
            devices = np.flatnonzero(allowed[g])
            assert got[i, g] == devices[int(u[i, g] * len(devices))], (i, g)


def test_no_genes_hands_the_cost_an_index_matrix():
    table = np.ones((0, 3))

    def cost(pop):  # noqa: ANN001, ANN202 - a cost that indexes by the assignment, as the GA's does
        return 2.5 + table[np.arange(pop.shape[1]), pop].sum(axis=1)

    plan, c = evolve(cost, np.zeros((0, 3), bool), EvolverSettings(), np.random.default_rng(0))
    assert plan.tolist() == [] and c == 2.5


def test_among_equally_good_plans_the_first_found_is_kept():
    """Elites are taken in cost order, ties in population order: of the plans that tie for the
    lowest cost, the GA keeps the first it drew, whatever the population's size (40 here, past
    the size where a sort that is not stable reorders ties)."""
    genes, devices = 6, 3
    allowed = np.ones((genes, devices), bool)
    worse = np.ones(genes, dtype=np.int64)  # a seed that costs 1

    def cost(pop):  # noqa: ANN001, ANN202 - only gene 0 counts: every plan with it on device 0 costs 0
        return (pop[:, 0] != 0).astype(float)

    for s in range(8):
        first = _random_allowed(allowed, 40, np.random.default_rng(s))  # evolve's first draw
        first[0] = worse
        want = first[np.flatnonzero(cost(first) == 0.0)[0]]
        plan, c = evolve(cost, allowed, EvolverSettings(population=40, generations=5, mutation_rate=0.0),
                         np.random.default_rng(s), seeds=worse[None, :])
        assert c == 0.0 and plan.tolist() == want.tolist(), s


def test_random_draws_are_uniform_over_each_genes_allowed_devices():
    allowed = np.array([[True, False, True, False], [False, False, False, True], [True, True, True, True]])
    pop = _random_allowed(allowed, 4000, np.random.default_rng(1))
    assert pop.shape == (4000, 3) and pop.dtype == np.int64
    assert set(pop[:, 0]) == {0, 2} and set(pop[:, 1]) == {3} and set(pop[:, 2]) == {0, 1, 2, 3}
    for g, devices in ((0, [0, 2]), (2, [0, 1, 2, 3])):
        share = np.bincount(pop[:, g], minlength=4)[devices] / 4000
        assert share == pytest.approx([1 / len(devices)] * len(devices), abs=0.03)


def test_the_defaults():
    s = EvolverSettings()
    assert (s.population, s.generations, s.tournament, s.crossover_rate, s.mutation_rate, s.elite) == (
        32, 20, 3, 0.9, 0.05, 2)


def test_no_genes_costs_the_empty_plan_and_a_gene_without_devices_is_refused():
    seen = []

    def cost(pop):  # noqa: ANN001, ANN202
        seen.append(pop.shape)
        return np.array([7.5])

    plan, c = evolve(cost, np.zeros((0, 3), bool), EvolverSettings(), np.random.default_rng(0))
    assert plan.shape == (0,) and plan.dtype == np.int64 and c == 7.5 and seen == [(1, 0)]
    with pytest.raises(ValueError) as err:
        evolve(cost, np.array([[True, False], [False, False]]), EvolverSettings(), np.random.default_rng(0))
    assert str(err.value) == "every gene needs at least one allowed device"


def _table_cost(table):  # noqa: ANN001, ANN202
    return lambda pop: table[np.arange(pop.shape[1]), pop].sum(axis=1)


def test_a_seed_individual_is_in_the_first_population_and_kept_by_elitism():
    table = np.ones((6, 4))
    best = np.array([3, 1, 0, 2, 2, 1])
    table[np.arange(6), best] = 0.0  # one assignment costs 0, every other more
    first = []

    def cost(pop):  # noqa: ANN001, ANN202
        first.append(pop.copy())
        return _table_cost(table)(pop)

    ops = EvolverSettings(population=4, generations=1, elite=1, mutation_rate=1.0)
    seeds = np.array([best, [0] * 6, [1] * 6, [2] * 6, [3] * 6])
    plan, c = evolve(cost, np.ones((6, 4), bool), ops, np.random.default_rng(5), seeds=seeds)
    assert np.array_equal(first[0], seeds[:4])  # at most a population's worth of seeds
    assert np.array_equal(plan, best) and c == 0.0
    plan, c = evolve(cost, np.ones((6, 4), bool), ops, np.random.default_rng(5), seeds=seeds[:1])
    assert np.array_equal(first[-2][0], best) and c == 0.0
    plan, _ = evolve(cost, np.ones((6, 4), bool), ops, np.random.default_rng(5), seeds=seeds[:0])  # empty: ignored
    assert first[-2].shape == (4, 6)


def test_the_returned_plan_is_the_last_populations_best_and_a_copy():
    table = np.random.default_rng(2).random((5, 3))
    pops = []

    def cost(pop):  # noqa: ANN001, ANN202
        pops.append(pop)
        return _table_cost(table)(pop)

    plan, c = evolve(cost, np.ones((5, 3), bool), EvolverSettings(population=6, generations=3),
                     np.random.default_rng(0))
    last = pops[-1]
    costs = _table_cost(table)(last)
    assert c == costs.min() and np.array_equal(plan, last[np.argmin(costs)])
    plan[:] = -1
    assert (last >= 0).all()
    assert len(pops) == 4  # the first population and one per generation


def test_without_crossover_and_mutation_children_are_tournament_winners():
    """Each child copies the better of its tournament: with a tournament as large as the
    population drawn often enough, every child is the best individual."""
    table = np.random.default_rng(4).random((4, 5))
    pops = []

    def cost(pop):  # noqa: ANN001, ANN202
        pops.append(pop.copy())
        return _table_cost(table)(pop)

    ops = EvolverSettings(population=10, generations=1, tournament=60, crossover_rate=0.0, mutation_rate=0.0,
                          elite=0)
    evolve(cost, np.ones((4, 5), bool), ops, np.random.default_rng(3))
    first, second = pops
    best = first[np.argmin(_table_cost(table)(first))]
    assert all(np.array_equal(row, best) for row in second)


def test_the_elite_are_the_best_in_cost_order_and_the_rest_come_from_the_population():
    table = np.random.default_rng(6).random((5, 4))
    pops = []

    def cost(pop):  # noqa: ANN001, ANN202
        pops.append(pop.copy())
        return _table_cost(table)(pop)

    ops = EvolverSettings(population=12, generations=1, elite=3, crossover_rate=0.0, mutation_rate=0.0)
    evolve(cost, np.ones((5, 4), bool), ops, np.random.default_rng(8))
    first, second = pops
    order = np.argsort(_table_cost(table)(first), kind="stable")
    assert np.array_equal(second[:3], first[order[:3]])
    assert len(second) == 12
    rows = {tuple(r) for r in first}
    assert all(tuple(r) in rows for r in second[3:])  # no crossover, no mutation: copies only


def test_crossover_mixes_genes_of_two_parents_and_mutation_only_picks_allowed_devices():
    allowed = np.zeros((40, 6), bool)
    allowed[:, 4:] = True  # only devices 4 and 5
    allowed[0, :] = True
    pops = []

    def cost(pop):  # noqa: ANN001, ANN202
        pops.append(pop.copy())
        return np.zeros(len(pop))

    start = np.tile(np.array([4] * 40), (8, 1))
    start[4:] = 5
    ops = EvolverSettings(population=8, generations=1, elite=0, crossover_rate=1.0, mutation_rate=0.0, tournament=2)
    evolve(cost, allowed, ops, np.random.default_rng(9), seeds=start)
    children = pops[1]
    mixed = [r for r in children if len(set(r)) == 2]
    assert mixed and all(set(r) <= {4, 5} for r in children)  # uniform crossover of a 4-parent and a 5-parent
    ops = EvolverSettings(population=8, generations=1, elite=0, crossover_rate=0.0, mutation_rate=1.0)
    evolve(cost, allowed, ops, np.random.default_rng(9), seeds=start)
    assert set(np.unique(pops[-1][:, 1:])) <= {4, 5} and len(set(pops[-1][:, 0])) > 2  # every gene redrawn
