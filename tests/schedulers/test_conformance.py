"""The plugin conformance check catches the usual mistakes and passes the built-ins."""

from __future__ import annotations

import random

import pytest

import cohortsim as cs
from cohortsim.experiments.conformance import check_scheduler


class UsesGlobalRandom(cs.Scheduler):
    name = "global-random"

    def bids(self, request, bidders):
        return [random.random() for _ in bidders]


class OutOfRange(cs.Scheduler):
    name = "out-of-range"

    def choose(self, request, bidders):
        return len(bidders)


class OwnStream(cs.Scheduler):
    name = "own-stream"

    def bids(self, request, bidders):
        return [self.ctx.rng.random() for _ in bidders]


@pytest.mark.parametrize("name", ["local", "auction", "ga"])
def test_builtins_conform(name):
    assert check_scheduler(name, duration_s=20.0) == []


def test_conformance_flags_global_randomness_and_bad_indices():
    assert check_scheduler(OwnStream, duration_s=20.0) == []
    problems = check_scheduler(UsesGlobalRandom, duration_s=20.0)
    assert any("global `random`" in p for p in problems)
    assert any("not deterministic" in p for p in problems)
    assert any("returned" in p and "bidders" in p for p in check_scheduler(OutOfRange, duration_s=10.0))
