"""Phase A: behaviour cloning of the auction (paper section IV-B, "Phase A").

The shared actor's bids of all available bidders define a softmin over them; a masked
cross-entropy makes that distribution pick the heuristic's winner, and a squared error pulls the
actor's mean bid of every available bidder towards the heuristic's logged bid (in units of u),
which anchors the bids' scale inside [0, 400]. Masks are respected everywhere: unavailable slots
take no part in either term. The actor's exploration scale tau is not fitted here: imitating a
deterministic heuristic would shrink it to nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cohortsim.rl.networks import BID_SCALE, SharedActor, bid_to_u, winner_logits


@dataclass(frozen=True)
class BCConfig:
    epochs: int = 30
    batch: int = 256
    lr: float = 1e-3
    temperature: float = 0.05  # softmin temperature on normalised bids u
    bid_weight: float = 1.0


def bc_loss(actor: SharedActor, obs: torch.Tensor, bids: torch.Tensor, mask: torch.Tensor,
            winner: torch.Tensor, weight: torch.Tensor, cfg: BCConfig) -> tuple[torch.Tensor, dict]:
    """Masked cross-entropy on the winner plus the squared error of the logged bids."""
    mean, _ = actor(obs)  # (batch, slots)
    logits = winner_logits(mean, torch.tensor(cfg.temperature), mask)
    ce = torch.nn.functional.cross_entropy(logits, winner, reduction="none")
    target = bid_to_u(torch.nan_to_num(bids, nan=BID_SCALE))
    sq = ((mean - target) ** 2 * mask).sum(-1) / mask.sum(-1).clamp_min(1)
    loss = (weight * (ce + cfg.bid_weight * sq)).mean()
    return loss, {"ce": float(ce.detach().mean()), "bid_mse": float(sq.detach().mean())}


@torch.no_grad()
def agreement(actor: SharedActor, obs: torch.Tensor, mask: torch.Tensor, winner: torch.Tensor) -> float:
    """Share of decisions where the argmin of the actor's mean bids is the heuristic's winner."""
    if len(winner) == 0:
        return float("nan")
    mean, _ = actor(obs)
    pick = mean.masked_fill(~mask, float("inf")).argmin(-1)
    return float((pick == winner).float().mean())


def train_bc(actor: SharedActor, data: dict[str, np.ndarray], train: np.ndarray, weight: np.ndarray,
             cfg: BCConfig, generator: torch.Generator) -> list[dict]:
    """Fit the actor on the rows in ``train``; returns one log entry per epoch."""
    obs = torch.as_tensor(data["obs"][train])
    bids = torch.as_tensor(data["bids"][train])
    mask = torch.as_tensor(data["mask"][train])
    winner = torch.as_tensor(data["winner"][train].astype(np.int64))
    w = torch.as_tensor(weight[train], dtype=torch.float32)
    actor.norm.update(obs[mask])
    opt = torch.optim.Adam(actor.mu.parameters(), lr=cfg.lr)
    log = []
    n = len(winner)
    for epoch in range(cfg.epochs):
        order = torch.randperm(n, generator=generator)
        total = 0.0
        for start in range(0, n, cfg.batch):
            idx = order[start:start + cfg.batch]
            loss, _ = bc_loss(actor, obs[idx], bids[idx], mask[idx], winner[idx], w[idx], cfg)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        log.append({"epoch": epoch, "loss": total / max(n, 1),
                    "train_agreement": agreement(actor, obs, mask, winner)})
    return log
