"""``mean_ci95``, the interval of the tables, figures and gate, at values worked by hand."""

from __future__ import annotations

import math

import pytest

from cohortsim.core.stats import mean_ci95


def test_the_mean_and_half_width_by_hand():
    mean, half = mean_ci95([])
    assert math.isnan(mean) and math.isnan(half)  # no value: neither
    mean, half = mean_ci95([3.0])
    assert mean == 3.0 and math.isnan(half)  # one value: a mean, no interval
    # two values 1 and 3: mean 2, sample variance (1 + 1) / 1 = 2, so sqrt(2 / 2) = 1 and the
    # half-width is t(0.975, 1 dof) itself
    assert mean_ci95([1.0, 3.0]) == (2.0, 12.706)
    # 2, 4, 6, 8: mean 5, variance (9 + 1 + 1 + 9) / 3 = 20 / 3, sqrt(20 / 12) = 1.2909944...
    mean, half = mean_ci95((2.0, 4.0, 6.0, 8.0))
    assert mean == 5.0 and half == pytest.approx(3.182 * math.sqrt(20 / 12), rel=1e-15)


def test_each_sample_size_gets_its_t_value_and_the_normal_past_30_dof():
    scipy_stats = pytest.importorskip("scipy.stats")
    for n in range(2, 41):
        values = [0.0] * (n - 1) + [float(n)]  # mean 1; squares (n - 1) * 1 + (n - 1) ** 2
        var = ((n - 1) + (n - 1) ** 2) / (n - 1)  # = n
        t = round(float(scipy_stats.t.ppf(0.975, n - 1)), 3) if n - 1 <= 30 else 1.96
        mean, half = mean_ci95(values)
        assert mean == pytest.approx(1.0, rel=1e-15) and half == pytest.approx(t * math.sqrt(var / n), rel=1e-12), n
