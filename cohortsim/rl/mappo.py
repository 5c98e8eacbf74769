"""Phase C: MAPPO with a centralized critic and Lagrangian constraints (paper "Phase C").

Every bidder of a live auction samples its bid from the shared actor (CTDE: decentralized
actors, the critic sees s_CT). One PPO update runs on the decisions of every 32 finished chains:

- advantages: GAE(gamma, lambda) over each chain with the critic's values, de-normalised by the
  running return statistics (value normalisation), then normalised over the batch;
- actor: the clipped surrogate (clip 0.2) per available bidder with the team's advantage
  (MAPPO's shared-parameter form), plus an entropy bonus; unavailable slots are masked out of
  every term;
- critic: MSE against normalised returns;
- Adam at 3e-4, 2 epochs, gradient norm clipped.

The Lagrangian duals (``Duals``) price each robot's compute energy and the deadline misses in
the reward; after every update each takes one projected sub-gradient step
lambda <- [lambda + alpha (C - C_limit)]_+. The deadline constraint C is the share of the
update's chains that missed; an energy constraint is the robot's mean compute power over the
update's window, taken relative to its limit, (P - P_limit) / P_limit, so that one alpha
serves both. An unconstrained dual stays at 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from cohortsim.rl.networks import Critic, RunningNorm, SharedActor


@dataclass(frozen=True)
class PPOConfig:
    clip: float = 0.2
    lr: float = 3e-4
    gamma: float = 0.99
    lam: float = 0.95
    epochs: int = 2
    chains_per_update: int = 32
    minibatches: int = 2
    entropy: float = 0.003
    value_coef: float = 0.5
    max_grad_norm: float = 0.5
    dual_lr: float = 0.05  # alpha of the dual ascent


@dataclass
class Duals:
    """lambda per constrained robot's energy (W) and for the deadline-miss rate."""

    energy_limit_w: dict[str, float] = field(default_factory=dict)
    miss_limit: float | None = None
    energy: dict[str, float] = field(default_factory=dict)
    deadline: float = 0.0

    def __post_init__(self) -> None:
        for k in self.energy_limit_w:
            self.energy.setdefault(k, 0.0)

    def step(self, alpha: float, energy_w: dict[str, float], miss_rate: float) -> None:
        """One projected sub-gradient ascent step on every constrained dual."""
        for k, limit in self.energy_limit_w.items():
            self.energy[k] = max(0.0, self.energy[k] + alpha * (energy_w.get(k, 0.0) - limit) / limit)
        if self.miss_limit is not None:
            self.deadline = max(0.0, self.deadline + alpha * (miss_rate - self.miss_limit))

    def state(self) -> dict:
        return {"energy": dict(self.energy), "deadline": self.deadline}

    def load(self, state: dict) -> None:
        self.energy = dict(state["energy"])
        self.deadline = float(state["deadline"])


def ppo_losses(actor: SharedActor, critic: Critic, vnorm: RunningNorm, b: dict[str, torch.Tensor],
               cfg: PPOConfig) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per-slot surrogate losses (rows, slots; 0 where masked), critic loss, entropy, clip share."""
    mask = b["mask"]
    mf = mask.float()
    mean, std = actor(b["obs"])
    dist = torch.distributions.Normal(mean, std)
    logp = dist.log_prob(b["u"])
    ratio = torch.exp(torch.where(mask, logp - b["logp"], torch.zeros_like(logp)))
    adv = b["adv"].unsqueeze(-1)
    surr = torch.min(ratio * adv, torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * adv)
    per_slot = -surr * mf
    entropy = (dist.entropy() * mf).sum() / mf.sum().clamp_min(1)
    target = ((b["ret"] - vnorm.mean) / torch.sqrt(vnorm.var + 1e-8)).to(torch.float32)
    v_loss = torch.nn.functional.mse_loss(critic(b["state"]), target)
    clipped = ((ratio - 1).abs() > cfg.clip).float().mul(mf).sum() / mf.sum().clamp_min(1)
    return per_slot, v_loss, entropy, clipped


def ppo_update(actor: SharedActor, critic: Critic, vnorm: RunningNorm, opt: torch.optim.Optimizer,
               b: dict[str, torch.Tensor], cfg: PPOConfig, generator: torch.Generator,
               slot_names: Sequence[str]) -> dict[str, float]:
    """``cfg.epochs`` epochs of minibatch PPO on one batch; returns the log entry."""
    n = len(b["adv"])
    mf = b["mask"].float()
    logs: dict[str, float] = {}
    for _ in range(cfg.epochs):
        for idx in torch.randperm(n, generator=generator).chunk(max(1, min(cfg.minibatches, n))):
            mb = {k: v[idx] for k, v in b.items()}
            per_slot, v_loss, ent, _ = ppo_losses(actor, critic, vnorm, mb, cfg)
            pi_loss = per_slot.sum() / mb["mask"].float().sum().clamp_min(1)
            loss = pi_loss + cfg.value_coef * v_loss - cfg.entropy * ent
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(list(actor.parameters()) + list(critic.parameters()),
                                           cfg.max_grad_norm)
            opt.step()
    with torch.no_grad():  # the log: losses after the update, per robot slot
        per_slot, v_loss, ent, clipped = ppo_losses(actor, critic, vnorm, b, cfg)
        for i, name in enumerate(slot_names):
            cnt = float(mf[:, i].sum())
            logs[f"actor_loss_{name}"] = float(per_slot[:, i].sum()) / cnt if cnt else float("nan")
        logs["critic_loss"] = float(v_loss)
        logs["entropy"] = float(ent)
        logs["clip_fraction"] = float(clipped)
    return logs


def advantages(rewards: np.ndarray, values_norm: np.ndarray, chains: np.ndarray, vnorm: RunningNorm,
               cfg: PPOConfig) -> tuple[np.ndarray, np.ndarray]:
    """Normalised advantages and raw returns for rows in chain order (values de-normalised)."""
    from cohortsim.rl.returns import gae

    values = values_norm * float(torch.sqrt(vnorm.var + 1e-8)) + float(vnorm.mean)
    adv, ret = gae(rewards, values, chains, cfg.gamma, cfg.lam)
    adv = (adv - adv.mean()) / (adv.std() + 1e-8) if len(adv) > 1 else adv * 0.0
    return adv, ret
