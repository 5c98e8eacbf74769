"""Live rollouts for Phase C: the shared actor bidding inside the SimPy auction.

:class:`RolloutScheduler` draws every bidder's bid as its mean u plus Gumbel noise of scale tau
(its own NumPy stream), so the argmin is a sample of the actor's softmin over the bidders. Per
decision it records what PPO needs, in the fleet's time order: every slot's o_t^i, the mask, the
winner and its log-probability under the behaviour policy. The team reward of the interval up
to the next decision (``rl.reward``: successes, misses including drops, compute energy per
device) is filled in when that next decision comes. Whenever ``decisions_per_update`` rows have
their reward, ``on_batch(rows, next_obs, next_mask)`` is called: the next decision's observation
bootstraps the value of the truncated stream.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from cohortsim.protocol.contract import SchedulerContext
from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.rl.networks import NumpyActor, SharedActor
from cohortsim.rl.reward import TeamReward
from cohortsim.rl.scheduler import RLScheduler
from cohortsim.rl.spec import AGENT_DIM

Batch = dict[str, np.ndarray]


class DecisionStream:
    """Fixed-size column buffers of decisions and the team-reward terms that followed each."""

    KEYS = ("obs", "mask", "winner", "host", "logp", "time_s", "successes", "misses", "cost",
            "energy_j", "host_ok", "host_miss", "host_cost", "pipe_ok", "pipe_miss", "pipe_cost")

    def __init__(self, capacity: int, slots: int, hosts: int, pipelines: int, obs_dim: int = AGENT_DIM) -> None:
        self.n = 0
        self.obs = np.zeros((capacity, slots, obs_dim), np.float32)
        self.mask = np.zeros((capacity, slots), bool)
        self.winner = np.zeros(capacity, np.int64)
        self.host = np.zeros(capacity, np.int64)
        self.logp = np.zeros(capacity, np.float64)
        self.time_s = np.zeros(capacity, np.float64)
        self.successes = np.zeros(capacity, np.float64)
        self.misses = np.zeros(capacity, np.float64)
        self.cost = np.zeros(capacity, np.float64)  # graded (rl.reward.frame_cost)
        self.energy_j = np.zeros((capacity, slots), np.float64)
        self.host_ok = np.zeros((capacity, hosts), np.float64)
        self.host_miss = np.zeros((capacity, hosts), np.float64)
        self.host_cost = np.zeros((capacity, hosts), np.float64)
        self.pipe_ok = np.zeros((capacity, pipelines), np.float64)
        self.pipe_miss = np.zeros((capacity, pipelines), np.float64)
        self.pipe_cost = np.zeros((capacity, pipelines), np.float64)

    def credit(self, k: int, reward: TeamReward) -> None:
        """Row k gets the reward terms accumulated since it was decided."""
        self.cost[k] = reward.cost
        ok, miss, per_dev, by_host, by_pipe = reward.drain()
        self.successes[k], self.misses[k] = ok, miss
        self.energy_j[k] = per_dev
        for j, (h_ok, h_miss, h_cost) in enumerate(by_host.values()):
            self.host_ok[k, j], self.host_miss[k, j], self.host_cost[k, j] = h_ok, h_miss, h_cost
        for j, (p_ok, p_miss, p_cost) in enumerate(by_pipe.values()):
            self.pipe_ok[k, j], self.pipe_miss[k, j], self.pipe_cost[k, j] = p_ok, p_miss, p_cost

    def columns(self, stop: int) -> Batch:
        return {k: getattr(self, k)[:stop].copy() for k in self.KEYS}

    def shift(self, start: int) -> None:
        """Keep rows from ``start`` on at the front."""
        m = self.n - start
        for k in self.KEYS:
            a = getattr(self, k)
            a[:m] = a[start:self.n]
        self.n = m


class RolloutScheduler(RLScheduler):
    """Samples softmin winners with ``rng`` and hands full batches to ``on_batch``."""

    def __init__(self, actor: SharedActor, rng: np.random.Generator, decisions_per_update: int,
                 on_batch: Callable[[Batch, np.ndarray, np.ndarray], None],
                 clock_period_s: float | None = None) -> None:
        self._setup(actor, {"clock_period_s": clock_period_s}, sample=True)
        self._act_rng = rng  # training owns its action stream (seeded per episode)
        self.per_update = decisions_per_update
        self.on_batch = on_batch
        self.reward: TeamReward | None = None

    def attach(self, reward: TeamReward) -> None:
        """The world's team reward (built once the world exists)."""
        self.reward = reward

    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        hosts = sum(1 for f in ctx.fleet if f.role == "host")
        pipes = len({p.name for p in ctx.pipelines})
        self.stream = DecisionStream(self.per_update + 1, len(ctx.fleet), hosts, pipes, self.actor.mu[0].in_features)

    def refresh(self) -> None:
        """Take the actor's weights again (after an optimiser step)."""
        self.fast = NumpyActor(self.actor)

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]) -> int:
        st = self.stream
        k = st.n
        if k:
            st.credit(k - 1, self.reward)
        obs_b = self.observe(bidders)
        mean = self.fast(obs_b)
        tau = self.fast.tau
        # Gumbel-max: argmin(u - tau g) samples softmax(-u / tau) over the bidders
        g = -np.log(-np.log(self._act_rng.random(len(mean))))
        win = int(np.argmin(mean - tau * g))
        logits = -mean / tau
        top = logits.max()
        logp = logits[win] - top - np.log(np.exp(logits - top).sum())
        st.obs[k] = 0.0
        st.mask[k] = False
        for j, b in enumerate(bidders):
            i = b.device.index
            st.obs[k, i] = obs_b[j]
            st.mask[k, i] = True
        st.winner[k] = bidders[win].device.index
        st.host[k] = request.host.index
        st.logp[k] = logp
        st.time_s[k] = request.now
        st.n = k + 1
        if st.n > self.per_update:  # every earlier row has its reward; row k bootstraps
            batch = st.columns(self.per_update)
            nxt_obs, nxt_mask = st.obs[k].copy(), st.mask[k].copy()
            st.shift(self.per_update)
            self.on_batch(batch, nxt_obs, nxt_mask)
        return win
