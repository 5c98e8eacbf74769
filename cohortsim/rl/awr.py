"""Phase B: offline policy improvement by advantage-weighted regression (paper "Phase B").

The logged decisions of each collected run form one stream in time order, rewarded by the team
reward (``rl.reward``) of the interval up to the next decision, as in Phase C:

1. fit the critic V_phi(s_CT) on the stream's discounted returns, normalised by the running
   return statistics that Phase C goes on with (so Phase C starts from this critic);
2. GAE(gamma, lambda) advantages from that critic, normalised over the rows;
3. weights w = exp(clip(A, -beta, beta) / beta);
4. weighted log-probability of the logged winner under the actor's softmin, on the training
   rows (tau stays fixed, as in Phase A).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cohortsim.rl.networks import Critic, RunningNorm, SharedActor
from cohortsim.rl.returns import gae_stream
from cohortsim.rl.reward import RewardWeights
from cohortsim.rl.spec import global_state


@dataclass(frozen=True)
class AWRConfig:
    gamma: float = 0.99
    lam: float = 0.95
    beta: float = 1.0
    critic_epochs: int = 10
    actor_epochs: int = 5
    batch: int = 256
    lr: float = 3e-4


def states(a: dict[str, np.ndarray]) -> np.ndarray:
    """s_CT of every row (the mask zeroes unavailable slots)."""
    return np.stack([global_state(list(o), list(m)) for o, m in zip(a["obs"], a["mask"], strict=True)])


def stream_returns(a: dict[str, np.ndarray], values: np.ndarray, reward: RewardWeights,
                   gamma: float, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """GAE advantages and returns of every row, each run's stream taken in time order (rows are
    stored that way); a run's last row bootstraps with its own value (truncation)."""
    r = reward.value(a["successes"], a["misses"], a["energy_j"].sum(-1))
    adv = np.zeros(len(r))
    ret = np.zeros(len(r))
    for seed in np.unique(a["seed"]):
        rows = np.flatnonzero(a["seed"] == seed)
        adv[rows], ret[rows] = gae_stream(r[rows], values[rows], float(values[rows[-1]]), gamma, lam)
    return adv, ret


def train_awr(actor: SharedActor, critic: Critic, vnorm: RunningNorm, a: dict[str, np.ndarray],
              rows: np.ndarray, cfg: AWRConfig, reward: RewardWeights,
              generator: torch.Generator) -> dict[str, list[float]]:
    """Run Phase B: the critic on every row's stream, the actor on the rows in ``rows``."""
    s = torch.as_tensor(states(a))
    n = len(s)
    ret = stream_returns(a, np.zeros(n), reward, cfg.gamma, 1.0)[1]  # Monte-Carlo returns
    critic.norm.update(s)
    vnorm.update(torch.as_tensor(ret).unsqueeze(-1))
    target = ((torch.as_tensor(ret) - vnorm.mean) / torch.sqrt(vnorm.var + 1e-8)).to(torch.float32)
    log: dict[str, list[float]] = {"critic_loss": [], "actor_loss": []}
    c_opt = torch.optim.Adam(critic.parameters(), lr=cfg.lr * 3)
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
        v_norm = critic(s).numpy().astype(np.float64)
    v = v_norm * float(torch.sqrt(vnorm.var + 1e-8)) + float(vnorm.mean)
    adv, _ = stream_returns(a, v, reward, cfg.gamma, cfg.lam)
    weights = torch.as_tensor(advantage_weights(adv[rows], cfg.beta), dtype=torch.float32)
    obs = torch.as_tensor(a["obs"][rows])
    mask = torch.as_tensor(a["mask"][rows])
    winner = torch.as_tensor(a["winner"][rows].astype(np.int64))
    a_opt = torch.optim.Adam(actor.mu.parameters(), lr=cfg.lr)
    m = len(winner)
    for _ in range(cfg.actor_epochs):
        total = 0.0
        for idx in torch.randperm(m, generator=generator).split(cfg.batch):
            loss = awr_actor_loss(actor.winner_dist(obs[idx], mask[idx]).log_prob(winner[idx]), weights[idx])
            a_opt.zero_grad()
            loss.backward()
            a_opt.step()
            total += float(loss.detach()) * len(idx)
        log["actor_loss"].append(total / max(m, 1))
    log["weight_min"] = [float(weights.min())]
    log["weight_max"] = [float(weights.max())]
    log["critic_r2"] = [float(1 - np.var(ret - v) / max(np.var(ret), 1e-12))]
    return log


def advantage_weights(adv: np.ndarray, beta: float) -> np.ndarray:
    """AWR's weight per decision: the advantages normalised over the batch, clipped to
    [-beta, beta] and exponentiated at temperature beta, so every weight is in [1/e, e]."""
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    return np.exp(np.clip(adv, -beta, beta) / beta)


def awr_actor_loss(logp: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    """The advantage-weighted log-likelihood of the recorded winners, negated (to minimise)."""
    return -(weights * logp).mean()
