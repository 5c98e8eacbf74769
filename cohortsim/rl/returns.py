"""Discounted returns and GAE over a stream of decisions (paper section IV-B).

The fleet's decisions are one stream in time order; decision t is followed by the team reward
of the interval up to decision t + 1 (``rl.reward``). A stream cut off by a batch or an
episode's end is truncated, not terminated: its last row bootstraps with the value of the state
that comes next.
"""

from __future__ import annotations

import numpy as np


def gae_stream(rewards: np.ndarray, values: np.ndarray, bootstrap: float, gamma: float = 0.99,
               lam: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """GAE(gamma, lambda) advantages and returns of one uninterrupted stream whose last row's
    successor has value ``bootstrap``. lambda = 1 with zero values gives Monte-Carlo returns."""
    n = len(rewards)
    nxt = np.append(values[1:], bootstrap)
    delta = rewards + gamma * nxt - values
    adv = np.zeros(n)
    last = 0.0
    for t in range(n - 1, -1, -1):
        last = delta[t] + gamma * lam * last
        adv[t] = last
    return adv, adv + values
