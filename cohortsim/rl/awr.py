"""Phase B: offline policy improvement by advantage-weighted regression (paper "Phase B").

1. Fit the critic V_phi(s_CT) on the chains' discounted returns.
2. GAE(gamma, lambda) advantages from that critic, normalised over the valid rows.
3. Weights w = exp(clip(A, -beta, beta) / beta).
4. Weighted Gaussian NLL of the logged bids of every available bidder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cohortsim.rl.dataset import chain_ids
from cohortsim.rl.networks import BID_SCALE, Critic, SharedActor, bid_to_u
from cohortsim.rl.returns import ShapedReward, chain_order, decision_rewards, gae
from cohortsim.rl.spec import global_state


@dataclass(frozen=True)
class AWRConfig:
    gamma: float = 0.99
    lam: float = 0.95
    beta: float = 1.0
    critic_epochs: int = 10
    actor_epochs: int = 10
    batch: int = 256
    lr: float = 3e-4


def states(a: dict[str, np.ndarray]) -> np.ndarray:
    """s_CT of every row (the mask zeroes unavailable slots)."""
    return np.stack([global_state(list(o), list(m)) for o, m in zip(a["obs"], a["mask"], strict=True)])


def train_awr(actor: SharedActor, critic: Critic, a: dict[str, np.ndarray], rows: np.ndarray,
              cfg: AWRConfig, reward: ShapedReward, generator: torch.Generator) -> dict[str, list[float]]:
    """Run Phase B on the rows selected by ``rows``; returns the loss curves and weight stats."""
    sel = {k: v[rows] for k, v in a.items()}
    order = chain_order(sel)
    sel = {k: v[order] for k, v in sel.items()}
    chains = chain_ids(sel)
    s = torch.as_tensor(states(sel))
    r = decision_rewards(sel, reward)
    ret = gae(r, np.zeros_like(r), chains, cfg.gamma, 1.0)[1]  # Monte-Carlo returns for the fit
    critic.norm.update(s)
    log: dict[str, list[float]] = {"critic_loss": [], "actor_loss": []}
    c_opt = torch.optim.Adam(critic.parameters(), lr=cfg.lr * 3)
    target = torch.as_tensor(ret, dtype=torch.float32)
    n = len(r)
    for _ in range(cfg.critic_epochs):
        total = 0.0
        for idx in torch.randperm(n, generator=generator).split(cfg.batch):
            loss = torch.nn.functional.mse_loss(critic(s[idx]), target[idx])
            c_opt.zero_grad()
            loss.backward()
            c_opt.step()
            total += float(loss.detach()) * len(idx)
        log["critic_loss"].append(total / n)
    with torch.no_grad():
        v = critic(s).numpy().astype(np.float64)
    adv, _ = gae(r, v, chains, cfg.gamma, cfg.lam)
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    weights = torch.as_tensor(np.exp(np.clip(adv, -cfg.beta, cfg.beta) / cfg.beta), dtype=torch.float32)
    obs = torch.as_tensor(sel["obs"])
    mask = torch.as_tensor(sel["mask"])
    u = bid_to_u(torch.as_tensor(np.nan_to_num(sel["bids"], nan=BID_SCALE)))
    a_opt = torch.optim.Adam(actor.parameters(), lr=cfg.lr)
    for _ in range(cfg.actor_epochs):
        total = 0.0
        for idx in torch.randperm(n, generator=generator).split(cfg.batch):
            logp = actor.log_prob(obs[idx], u[idx])
            nll = -(logp * mask[idx]).sum(-1) / mask[idx].sum(-1).clamp_min(1)
            loss = (weights[idx] * nll).mean()
            a_opt.zero_grad()
            loss.backward()
            a_opt.step()
            total += float(loss.detach()) * len(idx)
        log["actor_loss"].append(total / n)
    log["weight_min"] = [float(weights.min())]
    log["weight_max"] = [float(weights.max())]
    log["critic_r2"] = [float(1 - np.var(ret - v) / max(np.var(ret), 1e-12))]
    return log
