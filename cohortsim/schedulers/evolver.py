"""A small, vectorised genetic algorithm over assignment vectors (gene = stage -> device).

``evolve`` minimises ``cost(pop) -> costs`` over integer matrices ``pop`` (individuals x genes)
whose entries are device indices, each gene restricted to the devices its row of ``allowed``
permits. Operators: tournament selection, uniform crossover, per-gene mutation to another
allowed device, and elitism. All draws come from the generator passed in, so a run is
deterministic under its seed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class EvolverSettings(BaseModel):
    """Evolution settings: the one home of these fields (``GAParams`` extends them)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    # upper bounds keep one planning point's work and memory bounded (a population of 10^8
    # would allocate gigabytes); the paper's GA uses 32 x 20
    population: int = Field(32, ge=4, le=10_000, description="Individuals per generation.")
    generations: int = Field(20, ge=1, le=10_000, description="Generations per planning point.")
    tournament: int = Field(3, ge=2, description="Tournament size for selection.")
    crossover_rate: float = Field(0.9, ge=0, le=1, description="Share of children made by uniform crossover.")
    mutation_rate: float = Field(0.05, ge=0, le=1, description="Per-gene mutation probability.")
    elite: int = Field(2, ge=0, description="Best individuals copied unchanged.")


def _random_allowed(allowed: np.ndarray, shape0: int, rng: np.random.Generator) -> np.ndarray:
    """A (shape0 x genes) matrix of uniformly drawn allowed devices per gene."""
    counts = allowed.sum(axis=1)  # allowed devices per gene (>= 1)
    order = np.argsort(~allowed, axis=1, kind="stable")  # allowed device indices first
    pick = (rng.random((shape0, allowed.shape[0])) * counts).astype(np.int64)
    return np.take_along_axis(order[None, :, :], pick[:, :, None], axis=2)[:, :, 0]


def evolve(cost: Callable[[np.ndarray], np.ndarray], allowed: np.ndarray, ops: EvolverSettings,
           rng: np.random.Generator, seeds: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Best assignment found and its cost.

    ``allowed`` is a boolean (genes x devices) matrix with at least one True per row;
    ``seeds`` are individuals placed in the first population (e.g. "everything local").
    """
    genes = allowed.shape[0]
    if genes == 0:
        return np.zeros(0, dtype=np.int64), float(cost(np.zeros((1, 0), dtype=np.int64))[0])
    if not allowed.any(axis=1).all():
        raise ValueError("every gene needs at least one allowed device")
    n = ops.population
    pop = _random_allowed(allowed, n, rng)
    if seeds is not None and len(seeds):
        k = min(len(seeds), n)
        pop[:k] = seeds[:k]
    costs = cost(pop)
    for _ in range(ops.generations):
        order = np.argsort(costs, kind="stable")
        elite = pop[order[: ops.elite]]
        m = n - len(elite)
        # tournament selection: the best of `tournament` random individuals, twice per child
        contenders = rng.integers(0, n, size=(2, m, ops.tournament))
        winners = np.take_along_axis(contenders, np.argmin(costs[contenders], axis=2)[..., None], axis=2)[..., 0]
        a, b = pop[winners[0]], pop[winners[1]]
        # uniform crossover on a crossover_rate share of the pairs
        mix = (rng.random((m, genes)) < 0.5) & (rng.random((m, 1)) < ops.crossover_rate)
        children = np.where(mix, b, a)
        # mutation: a gene jumps to a random allowed device
        mutate = rng.random((m, genes)) < ops.mutation_rate
        children = np.where(mutate, _random_allowed(allowed, m, rng), children)
        pop = np.concatenate([elite, children])
        costs = cost(pop)
    best = int(np.argmin(costs))
    return pop[best].copy(), float(costs[best])
