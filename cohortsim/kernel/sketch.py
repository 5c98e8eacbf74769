"""A fixed-size quantile sketch with bounded relative error (log-spaced buckets, as DDSketch).

Every value x > 0 lands in bucket ceil(log_gamma(x)), gamma = (1 + a) / (1 - a); a quantile is
reported as the bucket's centre, within relative error ``a`` of the true order statistic.
Memory is bounded by the value range (about 1,400 buckets from 1 us to 1e4 s at a = 1 %), not
by the number of values.
"""

from __future__ import annotations

import math


class QuantileSketch:
    """Streaming quantiles of positive values."""

    __slots__ = ("_lg", "_gamma", "_buckets", "count", "total", "_zeros", "max")

    def __init__(self, relative_accuracy: float = 0.01) -> None:
        self._gamma = (1 + relative_accuracy) / (1 - relative_accuracy)
        self._lg = 1.0 / math.log(self._gamma)
        self._buckets: dict[int, int] = {}
        self.count = 0
        self.total = 0.0
        self._zeros = 0
        self.max = 0.0

    def add(self, x: float) -> None:
        self.count += 1
        self.total += x
        if x > self.max:
            self.max = x
        if x <= 1e-9:
            self._zeros += 1
            return
        k = math.ceil(math.log(x) * self._lg)
        b = self._buckets
        b[k] = b.get(k, 0) + 1

    def quantile(self, q: float) -> float:
        """The q-quantile (0 <= q <= 1); 0.0 for an empty sketch."""
        if self.count == 0:
            return 0.0
        rank = q * (self.count - 1)
        seen = self._zeros
        if rank < seen:
            return 0.0
        for k in sorted(self._buckets):
            seen += self._buckets[k]
            if seen > rank:
                return 2.0 * self._gamma**k / (self._gamma + 1.0)
        return self.max

    @property
    def mean(self) -> float:
        return self.total / self.count if self.count else 0.0
