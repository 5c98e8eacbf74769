"""Live rollouts for Phase C: the ``rl`` scheduler sampling bids inside the SimPy auction.

:class:`RolloutScheduler` is the ``rl`` scheduler with ``sample=True`` that also records, per
decision, what PPO needs: every slot's o_t^i, the sampled normalised bid u, its log-probability
under the behaviour policy, the availability mask, the winner and the stage context. Stage and
frame feedback fill in the timings and the chain's outcome, as in offline collection, so the
rows have the dataset's columns and the same reward code prices them. Whenever
``chains_per_update`` chains have finished, ``on_batch`` is called with their rows (a chain's
rows travel together; chains still running wait for a later batch).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch

from cohortsim.protocol.auction import winner_index
from cohortsim.protocol.observation import OBS_DIM, BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.rl.networks import SharedActor, u_to_bid
from cohortsim.rl.spec import AGENT_DIM, LOCAL_DIM
from cohortsim.schedulers.base import SchedulerContext
from cohortsim.schedulers.rl import RLScheduler

ROW_KEYS = ("obs", "u", "logp", "mask", "winner", "host", "frame_id", "stage_index", "c", "time_s",
            "t_end", "service_s", "done", "success")


class RolloutScheduler(RLScheduler):
    """Samples bids with ``generator`` and hands finished chains to ``on_batch``."""

    def __init__(self, actor: SharedActor, generator: torch.Generator, chains_per_update: int,
                 on_batch: Callable[[dict[str, np.ndarray]], None]) -> None:
        self._setup(actor, {}, sample=True, cpu_offers=True)
        self._gen = generator
        self.chains_per_update = chains_per_update
        self.on_batch = on_batch
        self._rows: dict[tuple[int, int], dict[str, Any]] = {}  # open stages
        self._chains: dict[int, list[dict[str, Any]]] = {}  # frame -> its decisions so far
        self._finished: list[list[dict[str, Any]]] = []

    def start(self, ctx: SchedulerContext) -> None:
        gen = self._gen
        super().start(ctx)  # seeds self._gen from the scheduler stream; training owns its generator
        self._gen = gen
        self.slots = len(ctx.fleet)

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]) -> int:
        obs_b = self.observe(bidders)
        with torch.no_grad():
            mean, std = self.actor(torch.from_numpy(obs_b))
            u = mean + std * torch.randn(mean.shape, generator=self._gen)
            logp = torch.distributions.Normal(mean, std).log_prob(u)
        win = winner_index(u_to_bid(u).tolist())
        n = self.slots
        obs = np.zeros((n, AGENT_DIM), dtype=np.float32)
        us = np.zeros(n, dtype=np.float32)
        lp = np.zeros(n, dtype=np.float32)
        mask = np.zeros(n, dtype=bool)
        for k, b in enumerate(bidders):
            i = b.device.index
            obs[i] = obs_b[k]
            us[i] = float(u[k])
            lp[i] = float(logp[k])
            mask[i] = True
        w = bidders[win].device.index
        row = {"obs": obs, "u": us, "logp": lp, "mask": mask, "winner": w, "host": request.host.index,
               "frame_id": request.frame_id, "stage_index": request.stage_index,
               "c": obs[w, LOCAL_DIM:OBS_DIM].copy(), "time_s": request.now, "t_end": np.nan,
               "service_s": np.nan, "done": False, "success": False}
        self._rows[(request.frame_id, request.stage_index)] = row
        self._chains.setdefault(request.frame_id, []).append(row)
        return win

    def on_stage_done(self, record: dict[str, Any]) -> None:
        row = self._rows.pop((record["frame_id"], record["stage_index"]), None)
        if row is not None:
            row["t_end"] = record["t_end"]
            row["service_s"] = record["service_s"]

    def on_frame_done(self, outcome: dict[str, Any]) -> None:
        rows = self._chains.pop(outcome["frame_id"], None)
        if not rows:
            return  # dropped before its first decision: nothing was decided
        for r in rows:
            r["success"] = bool(outcome["success"])
            self._rows.pop((outcome["frame_id"], r["stage_index"]), None)
        rows[-1]["done"] = True
        self._finished.append(rows)
        if len(self._finished) >= self.chains_per_update:
            chains, self._finished = self._finished, []
            self.on_batch(stack([r for c in chains for r in c]))


def stack(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """Rows (grouped by chain, each chain in time order) as column arrays."""
    out = {k: np.array([r[k] for r in rows]) for k in ROW_KEYS}
    out["seed"] = np.zeros(len(rows), dtype=np.int64)  # one world: the frame id names the chain
    return out
