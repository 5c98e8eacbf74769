"""Phase C: MAPPO with a centralized critic and Lagrangian constraints (paper "Phase C").

Every bidder of a live auction bids with the shared actor (decentralized actors; the critic
sees s_CT). The fleet's decisions form one stream in time order, rewarded by the team reward
(``rl.reward``) of the interval up to the next decision, minus the Lagrangian prices. One PPO
update runs on every ``decisions_per_update`` decisions:

1. values V(s_CT) of the batch and of the next decision (the bootstrap of the truncated
   stream), de-normalised by the running return statistics (value normalisation);
2. GAE(gamma, lambda) advantages over the stream, then normalised over the batch;
3. actor: the clipped surrogate (clip 0.2) on the probability of the auction's winner under the
   softmin of the bidders' bids, an entropy bonus on that softmin, and a penalty that keeps mean
   bids inside the protocol's [0, 400] (outside it, bids clip and the tie rule decides instead of
   the policy); its own Adam and gradient clip;
4. critic: MSE against normalised returns; its own Adam and gradient clip (a shared optimiser
   lets the critic's large early loss shrink the actor's steps);
5. ``epochs`` passes over shuffled minibatches.

The paper's settings (clip 0.2, Adam 3e-4, gamma 0.99, 2 epochs, 32 chains per update) are
kept where they learn in simulation; the defaults below differ where a trial showed they did
not (docs/rl-training.md).

The Lagrangian duals (``Duals``) price each robot's compute energy and the missed frames; after
every update each takes one projected sub-gradient step lambda <- [lambda + alpha (C - C_limit)]_+.
The deadline constraint C is the share of the update's resolved frames that missed (late,
dropped or failed); an energy constraint is the robot's mean compute power over the update's
window, taken relative to its limit, (P - P_limit) / P_limit, so that one alpha serves both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from cohortsim.rl.networks import Critic, RunningNorm, SharedActor, winner_logits


@dataclass(frozen=True)
class PPOConfig:
    clip: float = 0.2
    actor_lr: float = 3e-4
    critic_lr: float = 1e-3
    gamma: float = 0.99
    lam: float = 0.95
    epochs: int = 4
    decisions_per_update: int = 2048
    minibatches: int = 4
    entropy: float = 0.01
    range_coef: float = 1.0  # penalty on mean bids outside [0, 400] (u outside [-1, 1])
    value_coef: float = 0.5
    max_grad_norm: float = 0.5
    dual_lr: float = 0.05  # alpha of the dual ascent
    horizon_s: float | None = None  # discount by simulated time, exp(-dt / horizon_s); None: gamma per decision


@dataclass
class Duals:
    """lambda per constrained robot's energy (W), for the miss rate of all frames, per
    constrained pipeline for the miss rate of its frames (the application-specific deadlines),
    and per constrained host for the miss rate of the frames it hosts (a success floor)."""

    energy_limit_w: dict[str, float] = field(default_factory=dict)
    miss_limit: float | None = None
    pipeline_miss_limit: dict[str, float] = field(default_factory=dict)
    host_miss_limit: dict[str, float] = field(default_factory=dict)
    energy: dict[str, float] = field(default_factory=dict)
    deadline: float = 0.0
    pipeline: dict[str, float] = field(default_factory=dict)
    host: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for k in self.energy_limit_w:
            self.energy.setdefault(k, 0.0)
        for k in self.pipeline_miss_limit:
            self.pipeline.setdefault(k, 0.0)
        for k in self.host_miss_limit:
            self.host.setdefault(k, 0.0)

    def step(self, alpha: float, energy_w: dict[str, float], miss_rate: float,
             pipeline_miss: dict[str, float] | None = None,
             host_miss: dict[str, float] | None = None) -> None:
        """One projected sub-gradient ascent step on every constrained dual (a constraint with
        nothing measured in the window, NaN, leaves its dual alone)."""
        for k, limit in self.energy_limit_w.items():
            self.energy[k] = max(0.0, self.energy[k] + alpha * (energy_w.get(k, 0.0) - limit) / limit)
        if self.miss_limit is not None and not math.isnan(miss_rate):
            self.deadline = max(0.0, self.deadline + alpha * (miss_rate - self.miss_limit))
        for k, limit in self.pipeline_miss_limit.items():
            c = (pipeline_miss or {}).get(k, float("nan"))
            if not math.isnan(c):
                self.pipeline[k] = max(0.0, self.pipeline[k] + alpha * (c - limit))
        for k, limit in self.host_miss_limit.items():
            c = (host_miss or {}).get(k, float("nan"))
            if not math.isnan(c):
                self.host[k] = max(0.0, self.host[k] + alpha * (c - limit))

    def prices(self, b: dict[str, np.ndarray], slot_ids: Sequence[str],
               pipeline_names: Sequence[str] = (), host_ids: Sequence[str] = ()) -> np.ndarray:
        """The Lagrangian price of each decision interval: lambda_D per missed frame, lambda_p
        per missed frame of a constrained pipeline p, lambda_h per missed frame of a constrained
        host h, and, per constrained robot, lambda_k times its compute energy over its limit
        (J / W = s)."""
        p = self.deadline * b["misses"]
        for k, lam in self.pipeline.items():
            p = p + lam * b["pipe_miss"][:, list(pipeline_names).index(k)]
        for k, lam in self.host.items():
            p = p + lam * b["host_miss"][:, list(host_ids).index(k)]
        for k, lam in self.energy.items():
            p = p + lam * b["energy_j"][:, slot_ids.index(k)] / self.energy_limit_w[k]
        return p

    def state(self) -> dict:
        out = {"energy": dict(self.energy), "deadline": self.deadline, "pipeline": dict(self.pipeline)}
        if self.host:  # only when constrained: a run without host limits saves what it always did
            out["host"] = dict(self.host)
        return out

    def load(self, state: dict) -> None:
        self.energy = dict(state["energy"])
        self.deadline = float(state["deadline"])
        self.pipeline = dict(state.get("pipeline", {}))
        self.host = dict(state.get("host", {}))


def actor_loss(actor: SharedActor, b: dict[str, torch.Tensor], cfg: PPOConfig
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per-decision clipped surrogate, the softmin's entropy, the range penalty and the share
    of clipped ratios."""
    mean, tau = actor(b["obs"])
    dist = torch.distributions.Categorical(logits=winner_logits(mean, tau, b["mask"]))
    logp = dist.log_prob(b["winner"])
    ratio = torch.exp(logp - b["logp"])
    adv = b["adv"]
    surr = -torch.min(ratio * adv, torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * adv)
    mf = b["mask"].float()
    outside = torch.relu(mean.abs() - 1.0).pow(2)
    penalty = (outside * mf).sum() / mf.sum().clamp_min(1)
    entropy = dist.entropy().mean()
    clipped = ((ratio - 1).abs() > cfg.clip).float().mean()
    return surr, entropy, penalty, clipped


def critic_loss(critic: Critic, vnorm: RunningNorm, b: dict[str, torch.Tensor]) -> torch.Tensor:
    target = ((b["ret"] - vnorm.mean) / torch.sqrt(vnorm.var + 1e-8)).to(torch.float32)
    return torch.nn.functional.mse_loss(critic(b["state"]), target)


def ppo_update(actor: SharedActor, critic: Critic, vnorm: RunningNorm,
               opts: tuple[torch.optim.Optimizer, torch.optim.Optimizer], b: dict[str, torch.Tensor],
               cfg: PPOConfig, generator: torch.Generator, slot_names: Sequence[str]) -> dict[str, float]:
    """``cfg.epochs`` epochs of minibatch PPO on one batch; returns the log entry."""
    a_opt, c_opt = opts
    n = len(b["adv"])
    for _ in range(cfg.epochs):
        for idx in torch.randperm(n, generator=generator).chunk(max(1, min(cfg.minibatches, n))):
            mb = {k: v[idx] for k, v in b.items()}
            surr, ent, pen, _ = actor_loss(actor, mb, cfg)
            loss = surr.mean() - cfg.entropy * ent + cfg.range_coef * pen
            a_opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(actor.parameters(), cfg.max_grad_norm)
            a_opt.step()
            v_loss = cfg.value_coef * critic_loss(critic, vnorm, mb)
            c_opt.zero_grad()
            v_loss.backward()
            torch.nn.utils.clip_grad_norm_(critic.parameters(), cfg.max_grad_norm)
            c_opt.step()
    logs: dict[str, float] = {}
    with torch.no_grad():  # the log: losses after the update, per hosting robot
        surr, ent, pen, clipped = actor_loss(actor, b, cfg)
        for i, name in enumerate(slot_names):
            mine = b["host"] == i
            logs[f"actor_loss_{name}"] = float(surr[mine].mean()) if bool(mine.any()) else float("nan")
        logs["critic_loss"] = float(critic_loss(critic, vnorm, b))
        logs["entropy"] = float(ent)
        logs["range_penalty"] = float(pen)
        logs["clip_fraction"] = float(clipped)
        logs["tau"] = float(actor.log_tau.exp())
    return logs
