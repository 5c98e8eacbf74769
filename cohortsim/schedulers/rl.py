"""The ``rl`` scheduler: bids from a trained shared actor (paper section IV-B, execution).

Every bidder's bid comes from the same actor applied to its own observation o_t^i (one batched
forward per auction); the protocol's argmin picks the winner. By default the mean bid is used
(deterministic); ``sample=True`` draws from the Gaussian with the scheduler's own stream.

A device whose profile the policy never saw (e.g. a laptop that joins) takes the policy of the
most similar known profile: its robot-type signal is replaced by that profile's (the paper's
policy masking, section VI-B). ``self.masked`` records each substitution.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from cohortsim.config.errors import ConfigError
from cohortsim.protocol.observation import OBS_DIM, BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.rl.networks import SharedActor, u_to_bid
from cohortsim.rl.spec import AGENT_DIM, ROBOT_TYPES, agent_vector, robot_type_index
from cohortsim.schedulers.base import Scheduler, SchedulerContext

DEFAULT_POLICY = "cohort-paper"


def _distance(a, b) -> float:  # noqa: ANN001 - two FleetEntry
    """How unlike two devices' compute is: RMS log-ratio of their published per-stage service
    times over the stages both run (a stage only one can run counts as a factor of e^3)."""
    stages = set(a.stages) | set(b.stages)
    if not stages:
        return 0.0
    d = [np.log(a.stages[s].mean_s / b.stages[s].mean_s) ** 2 if s in a.stages and s in b.stages
         else 9.0 for s in stages]
    return float(np.sqrt(np.mean(d)))


class RLScheduler(Scheduler):
    """Bids from a policy folder (``policy=PATH``; default: the shipped ``cohort-paper``).

    Options: ``sample`` (draw bids from the Gaussian instead of its mean), ``cpu_offers``
    (each bidder offers its quicker processor before bidding, as the auction's do; default true).
    """

    name = "rl"

    def __init__(self, policy: str | None = None, sample: bool = False, cpu_offers: bool = True) -> None:
        from cohortsim.config.loading import data_dir
        from cohortsim.rl.checkpoint import load_policy

        path = Path(policy) if policy else data_dir("policies") / DEFAULT_POLICY
        if not (path / "card.json").is_file():
            raise ValueError(f"no policy at {path}; train one with `cohortsim train` or pass "
                             "-o policy=PATH")
        try:
            actor, card = load_policy(path)
        except ConfigError as exc:
            raise ValueError(exc.problems[0]) from None
        self._setup(actor, card, sample, cpu_offers)

    @classmethod
    def from_actor(cls, actor: SharedActor, card: dict | None = None, sample: bool = False,
                   cpu_offers: bool = True) -> RLScheduler:
        """A scheduler around an in-memory actor (training, tests)."""
        self = cls.__new__(cls)
        self._setup(actor, card or {}, sample, cpu_offers)
        return self

    def _setup(self, actor: SharedActor, card: dict, sample: bool, cpu_offers: bool) -> None:
        self.actor, self.card = actor, card
        self.sample = sample
        # like the auction's bidders, each device offers its quicker processor (a local choice
        # made before bidding); the actor prices that offer
        self.cpu_offers = cpu_offers
        self.masked: dict[str, str] = {}
        self._type_of: dict[int, int] = {}
        self._buf = np.zeros((16, AGENT_DIM), dtype=np.float32)

    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        known = set(self.card.get("profiles", ROBOT_TYPES[:-1]))
        fleet_known = [f for f in ctx.fleet if f.profile in known]
        for f in ctx.fleet:
            if f.profile in known or not fleet_known:
                self._type_of[f.index] = robot_type_index(f.profile)
                continue
            match = min(fleet_known, key=lambda k: (_distance(f, k), k.index))
            self._type_of[f.index] = robot_type_index(match.profile)
            self.masked[f.id] = match.profile
        self._gen = torch.Generator().manual_seed(int(ctx.rng.getrandbits(63)))

    def observe(self, bidders: Sequence[BidderView]) -> np.ndarray:
        """o_t^i of every bidder (rows in bidder order), after the processor offer and with
        the policy-masking substitution of robot types. The array is reused between calls."""
        n = len(bidders)
        if n > len(self._buf):
            self._buf = np.zeros((n, AGENT_DIM), dtype=np.float32)
        obs = self._buf[:n]
        for i, b in enumerate(bidders):
            if self.cpu_offers:
                b.offer_quickest()
            agent_vector(b, obs[i])
            t = self._type_of.get(b.device.index)
            if t is not None:  # policy masking: the matched profile's robot-type signal
                obs[i, OBS_DIM:] = 0.0
                obs[i, OBS_DIM + t] = 1.0
        return obs

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> list[float]:
        obs = self.observe(bidders)
        with torch.no_grad():  # one batched forward over every bidder of the auction
            mean, std = self.actor(torch.from_numpy(obs))
            u = mean if not self.sample else mean + std * torch.randn(mean.shape, generator=self._gen)
        return u_to_bid(u).tolist()
