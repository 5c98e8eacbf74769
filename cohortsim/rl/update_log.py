"""One Phase C update's row of ``log.csv``, and the constraints measured over its batch.

The row holds the batch's team reward and penalty per simulated second, its success rates
(the fleet's, each host's, each pipeline's), the PPO losses, each device's compute power and
the constraints' prices. The measured constraints are what the duals step on.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cohortsim.rl.mappo import Duals
from cohortsim.rl.reward import RewardWeights

Measured = tuple[dict[str, float], float, dict[str, float], dict[str, float]]
"""The duals' step arguments: power per device (W), the miss share, per pipeline, per host."""


def _miss_share(ok: float, miss: float) -> float:
    return float(miss / (ok + miss)) if ok + miss else float("nan")


def update_row(rows: dict[str, np.ndarray], team: np.ndarray, priced: np.ndarray, losses: dict[str, float],
               *, update: int, episode: int, slot_ids: Sequence[str], host_ids: Sequence[str],
               pipeline_names: Sequence[str], weights: RewardWeights, duals: Duals) -> tuple[dict[str, Any], Measured]:
    """The log row of update ``update`` (1-based) on the batch ``rows``, whose team reward per
    decision is ``team`` and, less the constraints' prices, ``priced``; and what it measured."""
    t = rows["time_s"]
    span = max(float(t[-1] - t[0]), 1e-9)
    energy_w = {k: float(rows["energy_j"][:, i].sum()) / span for i, k in enumerate(slot_ids)}
    ok, miss = float(rows["successes"].sum()), float(rows["misses"].sum())
    resolved = ok + miss
    success = ok / resolved if resolved else float("nan")
    row: dict[str, Any] = {"update": update, "episode": episode, "sim_time_s": float(t[-1]),
                           "decisions": len(priced), "frames": int(resolved),
                           "mean_reward": float(team.sum()) / span,
                           "mean_penalty": float((team - priced).sum()) / span,
                           "success_rate": success, "miss_rate": 1.0 - success}
    host_miss = {}
    for j, k in enumerate(host_ids):  # the paper's per-robot reward: the frames it hosts
        h_ok, h_miss = rows["host_ok"][:, j].sum(), rows["host_miss"][:, j].sum()
        row[f"mean_reward_{k}"] = float(h_ok - weights.deadline * h_miss) / span
        row[f"success_rate_{k}"] = float(h_ok / max(h_ok + h_miss, 1.0))
        host_miss[k] = _miss_share(h_ok, h_miss)
    pipe_miss = {}
    for j, k in enumerate(pipeline_names):
        pipe_miss[k] = _miss_share(rows["pipe_ok"][:, j].sum(), rows["pipe_miss"][:, j].sum())
        row[f"success_rate_{k}"] = 1.0 - pipe_miss[k]
    row.update(losses)
    for k in slot_ids:
        row[f"energy_w_{k}"] = energy_w[k]
    for k, lam in duals.energy.items():
        row[f"lambda_energy_{k}"] = lam
    row["lambda_deadline"] = duals.deadline
    for k, lam in duals.pipeline.items():
        row[f"lambda_miss_{k}"] = lam
    for k, lam in duals.host.items():
        row[f"lambda_host_{k}"] = lam
    return row, (energy_w, 1.0 - success if resolved else float("nan"), pipe_miss, host_miss)
