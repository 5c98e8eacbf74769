"""The quantile sketch against exact order statistics, and the summary's p95 against the run."""

from __future__ import annotations

import random

import numpy as np
import pytest

import cohortsim as cs
from cohortsim.kernel.sketch import QuantileSketch


@pytest.mark.parametrize("seed", range(3))
def test_sketch_quantiles_are_within_their_relative_accuracy(seed):
    rng = random.Random(seed)
    xs = [rng.lognormvariate(-1.0, 1.2) for _ in range(20_000)]
    sk = QuantileSketch(0.01)
    for x in xs:
        sk.add(x)
    for q in (0.0, 0.1, 0.5, 0.9, 0.95, 0.99, 1.0):
        exact = float(np.quantile(xs, q, method="lower"))  # the order statistic the sketch targets
        assert sk.quantile(q) == pytest.approx(exact, rel=0.01 + 1e-12), q
    assert sk.mean == pytest.approx(float(np.mean(xs)), rel=1e-12)
    assert sk.count == len(xs) and sk.quantile(1.0) <= sk.max * 1.01


def test_an_empty_sketch_and_zeros():
    sk = QuantileSketch()
    assert sk.quantile(0.5) == 0.0 and sk.mean == 0.0
    for x in (0.0, 0.0, 0.0, 2.0):
        sk.add(x)
    assert sk.quantile(0.5) == 0.0 and sk.quantile(1.0) == pytest.approx(2.0, rel=0.01)


@pytest.mark.heavy
def test_the_summary_latency_quantiles_match_the_runs_frames():
    world = cs.World(cs.load_scenario("paper-3robots"), "auction", seed=0)
    lat: dict[tuple[str, str], list[float]] = {}
    world.frame_hook = lambda src, frame, outcome, latency, ok: (
        outcome == "completed" and lat.setdefault((src.host.id, src.pipeline), []).append(latency))
    world.run(until=300.0)
    s = cs.summarize(world)
    for (host, pipe), xs in lat.items():
        p = s.hosts[host]["pipelines"][pipe]
        for key, q in (("latency_p50_s", 0.5), ("latency_p95_s", 0.95), ("latency_p99_s", 0.99)):
            exact = float(np.quantile(xs, q, method="lower"))
            assert p[key] == pytest.approx(exact, rel=0.0101), (host, pipe, key)
        assert p["latency_mean_s"] == pytest.approx(float(np.mean(xs)), rel=1e-9)


def test_the_largest_value_is_kept_exactly_even_below_one():
    sk = QuantileSketch()
    for x in (0.1, 0.25, 0.2):
        sk.add(x)
    assert sk.max == 0.25 and sk.count == 3
    assert QuantileSketch().max == 0.0
    one = QuantileSketch()
    one.add(2.0)
    assert one.quantile(0.5) == pytest.approx(2.0, rel=0.01) and one.quantile(0.0) > 0.0


def test_the_rate_over_the_trailing_window_leaves_out_its_left_edge():
    """A completion exactly one window ago is outside it: two completions 1 s apart with a 1 s
    window are a rate of 1 per second at the second, not 2."""
    from cohortsim.kernel.counters import PipelineStats

    stats = PipelineStats("h", "p", fps_goal=1.0, window_s=1.0, bin_s=10.0)
    stats.complete(1.0, 0.1, 5.0)
    stats.complete(2.0, 0.1, 5.0)
    assert stats.trailing_fps(2.0) == 1.0
    assert stats.trailing_fps(2.5) == 1.0 and stats.trailing_fps(3.0) == 0.0
