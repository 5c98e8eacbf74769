"""What Phase C trains, and one update of it: the networks, their optimisers, the duals.

A :class:`Learner` holds the shared actor, the reward critic and (when anything is
constrained) the cost critic with one value head per constraint, their return normalisers and
Adam optimisers, the PID duals, and the best-feasible actor kept so far. ``update`` is one
PPO-Lagrangian step on a batch of the fleet's decisions; ``keep`` judges the log's last window
for the kept actor. The trainer (``rl.trainer``) drives episodes, checkpoints and evaluation
around it.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from cohortsim.rl.awr import states
from cohortsim.rl.mappo import (
    Duals,
    PPOConfig,
    combined_advantage,
    ppo_update,
    violation,
    window_score,
)
from cohortsim.rl.networks import Critic, RunningNorm, SharedActor
from cohortsim.rl.returns import gae_stream, time_discounts
from cohortsim.rl.spec import AGENT_DIM, global_state, state_dim

KEEP_WINDOW = 10  # updates whose mean the best-feasible checkpoint is judged on


def critic_values(critic: Critic, vnorm: RunningNorm, s: torch.Tensor) -> np.ndarray:
    """The critic's values of ``s`` in return units (de-normalised); (n,) or (n, heads)."""
    return (critic(s).to(torch.float64) * torch.sqrt(vnorm.var + 1e-8) + vnorm.mean).numpy()


class Learner:
    """The networks and prices of one training run over ``slots`` device slots. ``duals``
    names the constraints; ``ppo`` sets the learning rates and the update; the actor reads
    ``obs_dim`` fields (the paper's, or with the clock's)."""

    def __init__(self, slots: int, hidden: int, duals: Duals, ppo: PPOConfig, obs_dim: int = AGENT_DIM) -> None:
        self.ppo = ppo
        self.actor = SharedActor(obs_dim, hidden)
        self.critic = Critic(state_dim(slots), hidden)
        self.vnorm = RunningNorm(1)
        self.duals = duals
        # one value head per constraint (PPO-Lagrangian's cost critics); none when unconstrained
        k = len(duals.keys())
        self.cost_critic = Critic(state_dim(slots), hidden, heads=k) if k else None
        self.cost_vnorm = RunningNorm(max(k, 1))
        self.opts = (torch.optim.Adam(self.actor.parameters(), lr=ppo.actor_lr),
                     torch.optim.Adam(self.critic.parameters(), lr=ppo.critic_lr),
                     *([torch.optim.Adam(self.cost_critic.parameters(), lr=ppo.critic_lr)]
                       if self.cost_critic is not None else []))
        self.kept: dict[str, Any] | None = None  # the best-feasible actor so far (``keep``)

    def update(self, rows: dict[str, np.ndarray], team: np.ndarray, nxt_obs: np.ndarray, nxt_mask: np.ndarray,
               shuffle: torch.Generator, names: tuple[Sequence[str], Sequence[str], Sequence[str]]
               ) -> tuple[np.ndarray, dict[str, float]]:
        """One PPO update on ``rows`` (team reward ``team`` per decision; the next decision's
        observation bootstraps the truncated stream). ``names`` are the slots, pipelines and
        hosts the cost columns follow. Returns the team reward less the constraints' prices
        before this update, and the update's losses. The duals are not stepped here."""
        s = torch.as_tensor(states(rows))
        s_next = torch.as_tensor(global_state(list(nxt_obs), list(nxt_mask))).unsqueeze(0)
        self.critic.norm.update(s)
        adv, ret, costs, ret_c, cost_part = self._advantages(rows, team, s, torch.cat([s, s_next]), names)
        batch = {"obs": torch.as_tensor(rows["obs"]), "mask": torch.as_tensor(rows["mask"]),
                 "winner": torch.as_tensor(rows["winner"]), "logp": torch.as_tensor(rows["logp"], dtype=torch.float32),
                 "host": torch.as_tensor(rows["host"]),
                 "adv": torch.as_tensor(adv, dtype=torch.float32),
                 "ret": torch.as_tensor(ret, dtype=torch.float64),
                 "ret_c": torch.as_tensor(ret_c, dtype=torch.float64), "state": s}
        losses = ppo_update(self.actor, self.critic, self.vnorm, self.opts, batch, self.ppo, shuffle,
                            names[0], cost_part)
        return team - costs @ self.duals.lambdas(), losses

    def _advantages(self, rows: dict[str, np.ndarray], team: np.ndarray, s: torch.Tensor, s_all: torch.Tensor,
                    names: tuple[Sequence[str], Sequence[str], Sequence[str]]
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
        """GAE of the reward and of each constraint's cost, combined at the current prices:
        (advantage, reward returns, costs, cost returns, the cost critic and its normaliser)."""
        cfg = self.ppo
        discount = None if cfg.horizon_s is None else time_discounts(rows["time_s"], cfg.horizon_s)
        with torch.no_grad():
            v = critic_values(self.critic, self.vnorm, s_all)
        adv_r, ret = gae_stream(team, v[:-1], float(v[-1]), cfg.gamma, cfg.lam, discount)
        self.vnorm.update(torch.as_tensor(ret).unsqueeze(-1))
        costs = self.duals.costs(rows, *names)
        adv_c = np.zeros_like(costs)
        ret_c = np.zeros_like(costs)
        cost_part = None
        if self.cost_critic is not None:
            self.cost_critic.norm.update(s)
            with torch.no_grad():
                vc = critic_values(self.cost_critic, self.cost_vnorm, s_all)
            for i in range(costs.shape[1]):
                adv_c[:, i], ret_c[:, i] = gae_stream(costs[:, i], vc[:-1, i], float(vc[-1, i]), cfg.gamma,
                                                      cfg.lam, discount)
            self.cost_vnorm.update(torch.as_tensor(ret_c))
            cost_part = (self.cost_critic, self.cost_vnorm)
        return combined_advantage(adv_r, adv_c, self.duals.lambdas()), ret, costs, ret_c, cost_part

    def keep(self, log: Sequence[dict[str, Any]], update: int) -> None:
        """Keep the actor of the best window of ``KEEP_WINDOW`` updates so far (the last
        window of ``log``, after update ``update``): feasible before infeasible, then the
        higher team reward, or the smaller violation. The policy is this actor, not
        necessarily the last one."""
        if len(log) < KEEP_WINDOW:
            return
        window = log[-KEEP_WINDOW:]
        score = window_score(self.duals, window)
        if self.kept is None or score > tuple(self.kept["score"]):
            self.kept = {"score": list(score), "update": update, "violation": violation(self.duals, window),
                         "mean_reward": float(np.mean([r["mean_reward"] for r in window])),
                         "actor": copy.deepcopy(self.actor.state_dict())}

    def state(self) -> dict[str, Any]:
        """Plain state dicts of everything here (the training state's learner part)."""
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "value_norm": self.vnorm.state_dict(),
                "optimizers": [o.state_dict() for o in self.opts],
                "cost_critic": self.cost_critic.state_dict() if self.cost_critic is not None else {},
                "cost_value_norm": self.cost_vnorm.state_dict(), "kept": self.kept,
                "duals": self.duals.state()}

    def load(self, st: dict[str, Any]) -> None:
        self.actor.load_state_dict(st["actor"])
        self.critic.load_state_dict(st["critic"])
        self.vnorm.load_state_dict(st["value_norm"])
        if self.cost_critic is not None:
            self.cost_critic.load_state_dict(st["cost_critic"])
        self.cost_vnorm.load_state_dict(st["cost_value_norm"])
        self.kept = st["kept"]
        for o, o_state in zip(self.opts, st["optimizers"], strict=True):
            o.load_state_dict(o_state)
        self.duals.load(st["duals"])
