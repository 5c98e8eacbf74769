"""Each service-time sampler against its formula: mean and variance of z -> time, z ~ N(0, 1)."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from cohortsim.config.distributions import Deterministic, Empirical, Exponential, LogNormal
from cohortsim.models.compute import Sampler

N = 200_000


def _draws(sampler: Sampler, seed: int = 0, n: int = N) -> list[float]:
    rng = random.Random(seed)
    return [sampler(rng.gauss(0.0, 1.0)) for _ in range(n)]


@pytest.mark.parametrize(("mean", "cv"), [(0.2, 0.3), (1.5, 1.0)])
def test_lognormal_has_the_asked_mean_and_cv(mean, cv):
    x = _draws(Sampler(LogNormal(kind="lognormal", mean_s=mean, cv=cv)))
    assert statistics.fmean(x) == pytest.approx(mean, rel=0.015)
    assert statistics.pstdev(x) / statistics.fmean(x) == pytest.approx(cv, rel=0.05)
    # the median of a log-normal is mean / sqrt(1 + cv^2)
    assert statistics.median(x) == pytest.approx(mean / math.sqrt(1 + cv**2), rel=0.01)


def test_exponential_has_mean_and_sd_equal():
    x = _draws(Sampler(Exponential(kind="exponential", mean_s=0.4)))
    assert statistics.fmean(x) == pytest.approx(0.4, rel=0.01)
    assert statistics.pstdev(x) == pytest.approx(0.4, rel=0.02)
    assert min(x) > 0.0


def test_deterministic_and_cv_zero_are_constant():
    assert set(_draws(Sampler(Deterministic(kind="deterministic", value_s=0.07)), n=1000)) == {0.07}
    # exactly the mean: exp(log(0.1)) is 0.10000000000000002, so no log-normal of zero spread
    for mean in (0.3, 0.1, 0.05):
        assert set(_draws(Sampler(LogNormal(kind="lognormal", mean_s=mean, cv=0.0)), n=1000)) == {mean}


def test_empirical_resamples_uniformly():
    samples = [0.1, 0.2, 0.4, 0.8]
    x = _draws(Sampler(Empirical(kind="empirical", samples_s=samples)))
    assert set(x) == set(samples)
    for v in samples:
        assert x.count(v) / N == pytest.approx(0.25, abs=0.005)


def test_the_same_z_gives_the_same_quantile_on_every_device():
    # common random numbers: a higher z is a longer service time under every distribution
    fast = Sampler(LogNormal(kind="lognormal", mean_s=0.1, cv=0.5))
    slow = Sampler(Exponential(kind="exponential", mean_s=1.0))
    zs = [-2.0, -0.5, 0.0, 0.7, 2.5]
    for s in (fast, slow):
        out = [s(z) for z in zs]
        assert out == sorted(out)


def test_the_mean_of_each_kind_is_its_own_formula():
    from cohortsim.config.distributions import mean_of

    assert mean_of(Empirical(kind="empirical", samples_s=[0.1, 0.2, 0.6])) == pytest.approx(0.3, rel=1e-12)
    assert mean_of(Deterministic(kind="deterministic", value_s=0.07)) == 0.07
    assert mean_of(LogNormal(kind="lognormal", mean_s=0.2, cv=0.5)) == 0.2
