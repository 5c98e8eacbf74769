"""Networks of the hybrid-RL scheduler (paper section IV-B): a shared actor and a critic.

- :class:`RunningNorm`: running mean / variance of observations, saved in checkpoints.
- :class:`SharedActor`: one network for every robot, o_t^i -> a normalised bid u; the bid is
  200 (u + 1) clipped to [0, 400]. Exploration is a Gumbel perturbation of scale ``tau`` on each
  bidder's u: the argmin of perturbed bids is then a sample of the softmin
  P(winner = i) = softmax_i(-u_i / tau) over the available bidders, so the policy's probability
  of an auction's outcome is a categorical one and PPO credits the decision that mattered (who
  won), not each loser's bid. The paper draws Gaussian bids; a Gaussian argmin has no closed-form
  probability, and crediting every bidder with the team advantage on its own draw is mostly
  noise (only the argmin acts). Deployment bids the mean u, i.e. the mode of that softmin.
- :class:`NumpyActor`: the same forward pass in NumPy for the deployed scheduler, where a torch
  call per auction would cost more than the rest of the stage.
- :class:`Critic`: V(s_CT) on the masked global state over a fixed number of slots.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from cohortsim.protocol.auction import BID_SCALE

TAU_INIT = 0.05  # Gumbel scale of the bid noise at the start of training, in units of u


def bid_to_u(bid: torch.Tensor) -> torch.Tensor:
    return bid / BID_SCALE - 1.0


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


def winner_logits(mean: torch.Tensor, tau: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Logits of the softmin over the available bidders (batch, slots); -inf where masked."""
    return (-mean / tau).masked_fill(~mask, float("-inf"))


class SharedActor(nn.Module):
    """pi_theta(bid | o_i): a state-dependent mean bid u and a learned Gumbel scale tau."""

    def __init__(self, obs_dim: int, hidden: int = 64) -> None:
        super().__init__()
        self.norm = RunningNorm(obs_dim)
        self.mu = mlp(obs_dim, hidden, 1)
        self.log_tau = nn.Parameter(torch.full((1,), math.log(TAU_INIT)))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean u and the Gumbel scale tau, for observations of shape (..., obs_dim)."""
        mean = self.mu(self.norm(obs)).squeeze(-1)
        return mean, self.log_tau.exp().expand_as(mean)

    def winner_dist(self, obs: torch.Tensor, mask: torch.Tensor) -> torch.distributions.Categorical:
        """The softmin over each auction's available bidders (obs: batch, slots, obs_dim)."""
        mean, tau = self(obs)
        return torch.distributions.Categorical(logits=winner_logits(mean, tau, mask))

    @staticmethod
    def views(bids: torch.Tensor, mask: torch.Tensor, host_slot: torch.Tensor,
              temperature: float = 10.0) -> tuple[torch.Tensor, torch.Tensor]:
        """The paper's multi-head view of auctions (batch, slots): P(local), P(target | offload)."""
        logits = (-bids / temperature).masked_fill(~mask, float("-inf"))
        p = torch.softmax(logits, dim=-1)
        local = p.gather(-1, host_slot.unsqueeze(-1)).squeeze(-1)
        peers = p.scatter(-1, host_slot.unsqueeze(-1), 0.0)
        target = peers / peers.sum(-1, keepdim=True).clamp_min(1e-12)
        return local, target


class NumpyActor:
    """The actor's mean bid and tau as a NumPy forward pass (float32), from a SharedActor.

    Take a fresh one after every optimiser step: it copies the weights. The per-auction cost is
    a handful of small array operations (no torch dispatch), which is what keeps an ``rl`` run
    close to an ``auction`` run in wall time."""

    def __init__(self, actor: SharedActor) -> None:
        with torch.no_grad():
            norm = actor.norm
            mean = norm.mean.numpy()
            std = np.sqrt(norm.var.numpy() + 1e-8)
            lin = [m for m in actor.mu if isinstance(m, nn.Linear)]
            w = [m.weight.detach().to(torch.float64).numpy().T for m in lin]
            b = [m.bias.detach().to(torch.float64).numpy() for m in lin]
            # clip((x - mean) / std, -c, c) equals (clip(x, mean - c std, mean + c std) - mean) / std,
            # so the clip moves to raw units and the normalisation folds into the first layer
            self.lo = (mean - norm.clip * std).astype(np.float32)
            self.hi = (mean + norm.clip * std).astype(np.float32)
            w0 = w[0] / std[:, None]
            self.w = [w0.astype(np.float32), w[1].astype(np.float32)]
            self.b = [(b[0] - mean @ w0).astype(np.float32), b[1].astype(np.float32)]
            self.w_out = w[2][:, 0].astype(np.float32)  # the last layer as a vector: (n,) out
            self.b_out = np.float32(b[2][0])
            self.tau = float(actor.log_tau.exp())

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Mean u for raw observations of shape (n, obs_dim), as float32."""
        dot, tanh = np.dot, np.tanh  # np.dot has less dispatch than @ on these tiny arrays
        w, b = self.w, self.b
        h = dot(np.minimum(np.maximum(obs, self.lo), self.hi), w[0])
        h += b[0]
        tanh(h, out=h)
        h = dot(h, w[1])
        h += b[1]
        tanh(h, out=h)
        return dot(h, self.w_out) + self.b_out


class Critic(nn.Module):
    """V_phi(s_CT), with its own input normaliser; with ``heads`` > 1 one value per head
    (the cost critic: one per constraint), shape (..., heads)."""

    def __init__(self, state_dim: int, hidden: int = 64, heads: int = 1) -> None:
        super().__init__()
        self.norm = RunningNorm(state_dim)
        self.heads = heads
        self.v = mlp(state_dim, hidden, heads)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        v = self.v(self.norm(state))
        return v.squeeze(-1) if self.heads == 1 else v
