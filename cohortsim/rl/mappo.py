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

Constraints follow PPO-Lagrangian with cost critics. Each constraint i (a robot's compute
energy, the fleet's miss share, a pipeline's, a host's) has its own per-decision cost c_i (energy
over the limit's joules; for the miss constraints the graded frame cost of ``rl.reward``, so a
near miss costs less than a frame lost), its own
value head V_c,i(s_CT) in a cost critic, and its own GAE advantage A_c,i. The actor follows

    A = (A_r - sum_i lambda_i A_c,i) / (1 + sum_i lambda_i),

with A_r and each A_c,i normalised over the batch, so the price of a constraint moves the
direction of the step, not its size, and the reward critic no longer has to absorb the prices
as an offset.

The duals (``Duals``) follow a PID Lagrangian (Stooke, Achiam and Abbeel, 2020): with the
error e = C - C_limit of the update's window (the share of resolved frames that missed, or
(P - P_limit) / P_limit for energy), lambda = clip(K_p e + K_i I + K_d max(0, e - e_prev),
0, cap), where the integral I = [I + e]_+ stops growing once lambda reaches the cap (no
wind-up). K_p = K_d = 0 with no cap is the projected sub-gradient step
lambda <- [lambda + K_i e]_+ of earlier releases.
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
    dual_lr: float = 0.2  # K_i of the PID duals (the step of plain dual ascent)
    dual_kp: float = 5.0  # K_p: a price that answers a violation at once, and falls with it
    dual_kd: float = 0.0  # K_d, on the error's rise only
    dual_cap: float = 10.0  # the most a dual may reach (inf: no cap)
    horizon_s: float | None = 5.0  # discount by simulated time, exp(-dt / horizon_s); None: gamma per decision


@dataclass
class Duals:
    """PID Lagrange multipliers: per constrained robot's energy (W), for the miss share of all
    frames, per constrained pipeline for the miss share of its frames (the application-specific
    deadlines), and per constrained host for the miss share of the frames it hosts (a success
    floor). ``energy``, ``deadline``, ``pipeline`` and ``host`` hold the current lambdas."""

    energy_limit_w: dict[str, float] = field(default_factory=dict)
    miss_limit: float | None = None
    pipeline_miss_limit: dict[str, float] = field(default_factory=dict)
    host_miss_limit: dict[str, float] = field(default_factory=dict)
    energy: dict[str, float] = field(default_factory=dict)
    deadline: float = 0.0
    pipeline: dict[str, float] = field(default_factory=dict)
    host: dict[str, float] = field(default_factory=dict)
    integral: dict[str, float] = field(default_factory=dict)  # I per constraint key
    last_error: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for k in self.energy_limit_w:
            self.energy.setdefault(k, 0.0)
        for k in self.pipeline_miss_limit:
            self.pipeline.setdefault(k, 0.0)
        for k in self.host_miss_limit:
            self.host.setdefault(k, 0.0)

    def keys(self) -> list[str]:
        """The constraints, in a fixed order: energy:<device>, deadline, pipeline:<name>,
        host:<id> (only those with a limit)."""
        out = [f"energy:{k}" for k in self.energy_limit_w]
        if self.miss_limit is not None:
            out.append("deadline")
        out += [f"pipeline:{k}" for k in self.pipeline_miss_limit]
        return out + [f"host:{k}" for k in self.host_miss_limit]

    def get(self, key: str) -> float:
        kind, _, name = key.partition(":")
        return self.deadline if kind == "deadline" else getattr(self, kind)[name]

    def _set(self, key: str, lam: float) -> None:
        kind, _, name = key.partition(":")
        if kind == "deadline":
            self.deadline = lam
        else:
            getattr(self, kind)[name] = lam

    def lambdas(self) -> np.ndarray:
        return np.array([self.get(k) for k in self.keys()], dtype=np.float64)

    def step(self, cfg: PPOConfig, energy_w: dict[str, float], miss_rate: float,
             pipeline_miss: dict[str, float] | None = None,
             host_miss: dict[str, float] | None = None) -> None:
        """One PID step on every constrained dual (a constraint with nothing measured in the
        window, NaN, leaves its dual and its integral alone)."""
        errors: dict[str, float] = {}
        for k, limit in self.energy_limit_w.items():
            errors[f"energy:{k}"] = (energy_w.get(k, 0.0) - limit) / limit
        if self.miss_limit is not None:
            errors["deadline"] = miss_rate - self.miss_limit
        for k, limit in self.pipeline_miss_limit.items():
            errors[f"pipeline:{k}"] = (pipeline_miss or {}).get(k, float("nan")) - limit
        for k, limit in self.host_miss_limit.items():
            errors[f"host:{k}"] = (host_miss or {}).get(k, float("nan")) - limit
        for key, e in errors.items():
            if not math.isnan(e):
                self._pid(key, e, cfg)

    def _pid(self, key: str, e: float, cfg: PPOConfig) -> None:
        integral = max(0.0, self.integral.get(key, 0.0) + e)
        rise = max(0.0, e - self.last_error.get(key, e))
        lam = cfg.dual_kp * e + cfg.dual_lr * integral + cfg.dual_kd * rise
        if lam > cfg.dual_cap and cfg.dual_lr > 0:
            # at the cap the integral stops where it alone would reach it: no wind-up to unwind
            integral = min(integral, max(0.0, cfg.dual_cap - cfg.dual_kp * e - cfg.dual_kd * rise) / cfg.dual_lr)
        self.integral[key] = integral
        self.last_error[key] = e
        self._set(key, min(cfg.dual_cap, max(0.0, lam)))

    def costs(self, b: dict[str, np.ndarray], slot_ids: Sequence[str],
              pipeline_names: Sequence[str] = (), host_ids: Sequence[str] = ()) -> np.ndarray:
        """Each decision interval's cost per constraint (columns in ``keys()`` order): compute
        energy over the limit (J / W = s) for an energy constraint, the graded frame cost for the
        miss constraints."""
        cols = []
        for key in self.keys():
            kind, _, name = key.partition(":")
            if kind == "energy":
                cols.append(b["energy_j"][:, list(slot_ids).index(name)] / self.energy_limit_w[name])
            elif kind == "deadline":
                cols.append(b["cost"])
            elif kind == "pipeline":
                cols.append(b["pipe_cost"][:, list(pipeline_names).index(name)])
            else:
                cols.append(b["host_cost"][:, list(host_ids).index(name)])
        return np.stack(cols, axis=1) if cols else np.zeros((len(b["time_s"]), 0))

    def state(self) -> dict:
        out = {"energy": dict(self.energy), "deadline": self.deadline, "pipeline": dict(self.pipeline),
               "integral": dict(self.integral), "last_error": dict(self.last_error)}
        if self.host:  # only when constrained
            out["host"] = dict(self.host)
        return out

    def load(self, state: dict) -> None:
        self.energy = dict(state["energy"])
        self.deadline = float(state["deadline"])
        self.pipeline = dict(state.get("pipeline", {}))
        self.host = dict(state.get("host", {}))
        self.integral = dict(state.get("integral", {}))
        self.last_error = dict(state.get("last_error", {}))


def violation(duals: Duals, rows: Sequence[dict]) -> float:
    """How far the mean of ``rows`` (Phase C's update log rows) lies outside the constraints:
    the sum over constraints of max(0, C - C_limit), energy relative to its limit. 0: feasible.
    A constraint nothing measured in the window (NaN in every row) does not count."""
    def mean(key: str) -> float:
        vals = [r[key] for r in rows if key in r and r[key] == r[key]]
        return float(np.mean(vals)) if vals else float("nan")

    parts = [(mean(f"energy_w_{k}") - lim) / lim for k, lim in duals.energy_limit_w.items()]
    if duals.miss_limit is not None:
        parts.append(mean("miss_rate") - duals.miss_limit)
    for limits in (duals.pipeline_miss_limit, duals.host_miss_limit):
        parts += [1.0 - mean(f"success_rate_{k}") - lim for k, lim in limits.items()]
    return float(sum(max(0.0, p) for p in parts if p == p))


def window_score(duals: Duals, rows: Sequence[dict]) -> tuple[bool, float]:
    """The best-feasible checkpoint's order of a window of updates (larger is better): a
    feasible window beats any infeasible one; among feasible ones the higher mean team reward
    wins, among infeasible ones the smaller violation."""
    v = violation(duals, rows)
    if v > 0:
        return False, -v
    return True, float(np.mean([r["mean_reward"] for r in rows]))


def combined_advantage(adv_r: np.ndarray, adv_c: np.ndarray, lambdas: np.ndarray) -> np.ndarray:
    """(A_r - sum_i lambda_i A_c,i) / (1 + sum_i lambda_i), each advantage normalised over the
    batch first (``adv_c`` is (n, constraints), ``lambdas`` (constraints,))."""
    def norm(a: np.ndarray) -> np.ndarray:
        return (a - a.mean(0)) / (a.std(0) + 1e-8)

    a = norm(adv_r)
    if adv_c.shape[1] == 0:
        return a
    return (a - norm(adv_c) @ lambdas) / (1.0 + lambdas.sum())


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


def cost_critic_loss(critic: Critic, vnorm: RunningNorm, b: dict[str, torch.Tensor]) -> torch.Tensor:
    target = ((b["ret_c"] - vnorm.mean) / torch.sqrt(vnorm.var + 1e-8)).to(torch.float32)
    return torch.nn.functional.mse_loss(critic(b["state"]), target)


def ppo_update(actor: SharedActor, critic: Critic, vnorm: RunningNorm,
               opts: tuple[torch.optim.Optimizer, ...], b: dict[str, torch.Tensor],
               cfg: PPOConfig, generator: torch.Generator, slot_names: Sequence[str],
               cost: tuple[Critic, RunningNorm] | None = None) -> dict[str, float]:
    """``cfg.epochs`` epochs of minibatch PPO on one batch; returns the log entry. With
    ``cost`` (the cost critic and its return normaliser; ``opts`` then has its optimiser
    third) the cost critic is fitted to ``b["ret_c"]`` on the same minibatches."""
    a_opt, c_opt = opts[0], opts[1]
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
            if cost is not None:
                k_loss = cfg.value_coef * cost_critic_loss(cost[0], cost[1], mb)
                opts[2].zero_grad()
                k_loss.backward()
                torch.nn.utils.clip_grad_norm_(cost[0].parameters(), cfg.max_grad_norm)
                opts[2].step()
    logs: dict[str, float] = {}
    with torch.no_grad():  # the log: losses after the update, per hosting robot
        surr, ent, pen, clipped = actor_loss(actor, b, cfg)
        for i, name in enumerate(slot_names):
            mine = b["host"] == i
            logs[f"actor_loss_{name}"] = float(surr[mine].mean()) if bool(mine.any()) else float("nan")
        logs["critic_loss"] = float(critic_loss(critic, vnorm, b))
        if cost is not None:
            logs["cost_critic_loss"] = float(cost_critic_loss(cost[0], cost[1], b))
        logs["entropy"] = float(ent)
        logs["range_penalty"] = float(pen)
        logs["clip_fraction"] = float(clipped)
        logs["tau"] = float(actor.log_tau.exp())
    return logs
