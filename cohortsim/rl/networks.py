"""Networks of the hybrid-RL scheduler (paper section IV-B): a shared actor and a critic.

- :class:`RunningNorm`: running mean / variance of observations, saved in checkpoints.
- :class:`SharedActor`: one network for every robot, o_t^i -> a Gaussian over a normalised bid
  u; the bid is 200 (u + 1) clipped to [0, 400]. Log-probabilities are taken on the unclipped
  sample. ``views`` derives the paper's multi-head reading of one auction (mode: local or
  offload; target: which peer) from the bids of all bidders.
- :class:`Critic`: V(s_CT) on the masked global state over a fixed number of slots.
"""

from __future__ import annotations

import torch
from torch import nn

BID_SCALE = 200.0  # u = bid / 200 - 1 maps [0, 400] onto [-1, 1]


def bid_to_u(bid: torch.Tensor) -> torch.Tensor:
    return bid / BID_SCALE - 1.0


def u_to_bid(u: torch.Tensor) -> torch.Tensor:
    return torch.clamp(BID_SCALE * (u + 1.0), 0.0, 2.0 * BID_SCALE)


class RunningNorm(nn.Module):
    """Per-feature running mean and variance (Chan's parallel update); ``forward`` normalises."""

    def __init__(self, dim: int, clip: float = 10.0) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))
        self.clip = clip

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, x.shape[-1]).to(torch.float64)
        if len(x) == 0:
            return
        b_mean, b_var, b_n = x.mean(0), x.var(0, unbiased=False), float(len(x))
        delta = b_mean - self.mean
        total = self.count + b_n
        self.mean += delta * b_n / total
        self.var = (self.var * self.count + b_var * b_n + delta**2 * self.count * b_n / total) / total
        self.count = total

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = (x.to(torch.float64) - self.mean) / torch.sqrt(self.var + 1e-8)
        return torch.clamp(z, -self.clip, self.clip).to(torch.float32)


def mlp(inp: int, hidden: int, out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(inp, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(),
                         nn.Linear(hidden, out))


class SharedActor(nn.Module):
    """pi_theta(u | o_i): a state-dependent mean and a learned, state-independent log std."""

    def __init__(self, obs_dim: int, hidden: int = 64) -> None:
        super().__init__()
        self.norm = RunningNorm(obs_dim)
        self.mu = mlp(obs_dim, hidden, 1)
        self.log_std = nn.Parameter(torch.full((1,), -0.5))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and std of u for observations of shape (..., obs_dim)."""
        mean = self.mu(self.norm(obs)).squeeze(-1)
        return mean, self.log_std.exp().expand_as(mean)

    def log_prob(self, obs: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        mean, std = self(obs)
        return torch.distributions.Normal(mean, std).log_prob(u)

    @staticmethod
    def views(bids: torch.Tensor, mask: torch.Tensor, host_slot: torch.Tensor,
              temperature: float = 10.0) -> tuple[torch.Tensor, torch.Tensor]:
        """The multi-head view of auctions (batch, slots): P(local), P(target | offload)."""
        logits = (-bids / temperature).masked_fill(~mask, float("-inf"))
        p = torch.softmax(logits, dim=-1)
        local = p.gather(-1, host_slot.unsqueeze(-1)).squeeze(-1)
        peers = p.scatter(-1, host_slot.unsqueeze(-1), 0.0)
        target = peers / peers.sum(-1, keepdim=True).clamp_min(1e-12)
        return local, target


class Critic(nn.Module):
    """V_phi(s_CT), with its own input normaliser."""

    def __init__(self, state_dim: int, hidden: int = 64) -> None:
        super().__init__()
        self.norm = RunningNorm(state_dim)
        self.v = mlp(state_dim, hidden, 1)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.v(self.norm(state)).squeeze(-1)
