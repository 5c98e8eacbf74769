"""The GA's elitism: with at least one elite the best cost never worsens from one generation to
the next; without it, on the same problem and seed, it does (so this test can tell the two)."""

from __future__ import annotations

import numpy as np

from cohortsim.schedulers.evolver import EvolverSettings, evolve


def _best_per_generation(elite: int) -> list[float]:
    rng = np.random.default_rng(7)
    table = np.random.default_rng(3).random((30, 5))  # cost of gene g on device d
    bests: list[float] = []

    def cost(pop: np.ndarray) -> np.ndarray:
        c = table[np.arange(pop.shape[1]), pop].sum(axis=1)
        bests.append(float(c.min()))
        return c

    ops = EvolverSettings(population=8, generations=40, tournament=2, crossover_rate=0.9,
                          mutation_rate=0.4, elite=elite)
    _, best = evolve(cost, np.ones((30, 5), dtype=bool), ops, rng)
    assert best == bests[-1] or elite == 0
    return bests


def test_the_best_cost_never_worsens_with_elites_and_does_without():
    kept = _best_per_generation(elite=1)
    assert all(b <= a for a, b in zip(kept, kept[1:], strict=False)), kept
    assert kept[-1] < kept[0]  # and it improves
    lost = _best_per_generation(elite=0)
    assert any(b > a for a, b in zip(lost, lost[1:], strict=False))
