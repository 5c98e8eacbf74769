"""Rewards per decision of a logged chain, discounted returns and GAE (paper section IV-B).

A trajectory is one frame's chain of stages. Each decision's shaped reward charges the time the
stage took (auction wait, transfer, queue, service) as a fraction of the chain's deadline slack
and the energy of running it; the chain's last decision adds +1 for a success and -lambda_D
for a miss (late, dropped or failed), the team reward's FPS and deadline terms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cohortsim.rl.dataset import chain_ids

POWER = 2  # index of power_w in o_t^i
DEADLINE_MS = -2  # index of deadline_ms in c_t


@dataclass(frozen=True)
class ShapedReward:
    deadline: float = 1.0  # lambda_D per missed chain
    energy_per_j: float = 1e-3  # lambda_E
    time: float = 0.5  # weight of the stage time / remaining slack


def decision_rewards(a: dict[str, np.ndarray], w: ShapedReward) -> np.ndarray:
    """r_t for every row (NaN-free; unfinished stages cost nothing extra)."""
    n = len(a["winner"])
    rows = np.arange(n)
    took = np.nan_to_num(a["t_end"] - a["time_s"], nan=0.0)
    slack = np.maximum(a["c"][:, DEADLINE_MS] / 1000.0, 0.05)
    power = a["obs"][rows, a["winner"], POWER]
    energy = np.nan_to_num(a["service_s"], nan=0.0) * power
    r = -w.time * np.minimum(took / slack, 5.0) - w.energy_per_j * energy
    end = a["done"]
    r[end] += np.where(a["success"][end], 1.0, -w.deadline)
    return r.astype(np.float64)


def chain_order(a: dict[str, np.ndarray]) -> np.ndarray:
    """Row order grouping each chain's decisions in time order."""
    return np.lexsort((a["time_s"], chain_ids(a)))


def gae(rewards: np.ndarray, values: np.ndarray, chains: np.ndarray, gamma: float = 0.99,
        lam: float = 0.95, bootstrap: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """GAE(gamma, lambda) advantages and returns for rows already in chain order.

    After a chain's last row the return continues with ``bootstrap`` at that row: 0 when the
    chain terminated (the frame finished: the default for every row), V(s') of the state that
    would have come next when it was truncated (cut off by the episode's end).
    """
    n = len(rewards)
    adv = np.zeros(n)
    last = 0.0
    for t in range(n - 1, -1, -1):
        same = t + 1 < n and chains[t + 1] == chains[t]
        next_v = values[t + 1] if same else (0.0 if bootstrap is None else bootstrap[t])
        delta = rewards[t] + gamma * next_v - values[t]
        last = delta + gamma * lam * (last if same else 0.0)
        adv[t] = last
    return adv, adv + values
