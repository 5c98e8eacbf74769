"""The ``rl`` scheduler: bids from a trained shared actor (paper section IV-B, execution).

Every bidder's bid comes from the same actor applied to its own observation o_t^i (one batched
forward per auction); the protocol's argmin picks the winner. By default the mean bid is used
(deterministic); ``sample=True`` adds the actor's Gumbel noise with the scheduler's own
stream. The forward pass is NumPy (``NumpyActor``), equal to the torch actor within 1e-5.

A device whose profile the policy never saw (e.g. a laptop that joins) takes the policy of the
most similar known profile: its robot-type signal is replaced by that profile's (the paper's
policy masking, section VI-B). ``self.masked`` records each substitution.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cohortsim.config.loading import data_dir
from cohortsim.core.errors import ConfigError
from cohortsim.protocol.auction import BID_MAX
from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.rl.checkpoint import load_policy
from cohortsim.rl.networks import BID_SCALE, NumpyActor, SharedActor
from cohortsim.rl.spec import ROBOT_TYPES, clock_phase, robot_type_index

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

    Options: ``sample`` (perturb each bid with the actor's Gumbel noise, a softmin sample,
    instead of bidding the mean). What a bidder offers is the scenario's ``protocol.offer``.
    """

    name = "rl"

    def __init__(self, policy: str | None = None, sample: bool = False) -> None:
        path = Path(policy) if policy else data_dir("policies") / DEFAULT_POLICY
        if not (path / "card.json").is_file():
            raise ValueError(f"no policy at {path}; train one with `cohortsim train` or pass "
                             "-o policy=PATH")
        try:
            actor, card = load_policy(path)
        except ConfigError as exc:
            raise ValueError(exc.problems[0]) from None
        self._setup(actor, card, sample)

    @classmethod
    def from_actor(cls, actor: SharedActor, card: dict | None = None, sample: bool = False) -> RLScheduler:
        """A scheduler around an in-memory actor (training, tests); it copies the weights."""
        self = cls.__new__(cls)
        self._setup(actor, card or {}, sample)
        return self

    @classmethod
    def from_numpy(cls, fast: NumpyActor, card: dict | None = None, sample: bool = False) -> RLScheduler:
        """A scheduler around an actor's NumPy forward pass alone (held-out runs in workers,
        which then need no torch)."""
        self = cls.__new__(cls)
        self._setup(None, card or {}, sample, fast)
        return self

    def _setup(self, actor: SharedActor | None, card: dict, sample: bool, fast: NumpyActor | None = None) -> None:
        self.actor, self.card = actor, card
        # a torch call per auction would cost more than the stage
        self.fast = fast if fast is not None else NumpyActor(actor)
        self.sample = sample
        self.clock_period_s: float | None = card.get("clock_period_s")  # a policy that sees the clock
        self.masked: dict[str, str] = {}
        self._type_onehot: dict[int, list[float]] = {}  # device index -> robot-type one-hot

    def device_notes(self) -> dict[str, dict[str, str]]:
        """Policy masking: each device that bids with another profile's policy, and whose."""
        return {dev: {"policy_profile": profile} for dev, profile in self.masked.items()}

    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        known = set(self.card.get("profiles", ROBOT_TYPES[:-1]))
        fleet_known = [f for f in ctx.fleet if f.profile in known]
        for f in ctx.fleet:
            profile = f.profile
            if profile not in known and fleet_known:
                profile = min(fleet_known, key=lambda k: (_distance(f, k), k.index)).profile
                self.masked[f.id] = profile
            t = robot_type_index(profile)
            self._type_onehot[f.index] = [1.0 if k == t else 0.0 for k in range(len(ROBOT_TYPES))]
        self._rng = random.Random(ctx.rng.getrandbits(63))

    def observe(self, bidders: Sequence[BidderView]) -> np.ndarray:
        """o_t^i of every bidder (rows in bidder order, float32), with the policy-masking
        substitution of robot types, and the clock's phase for a policy that sees it."""
        types = self._type_onehot
        flat: list[float] = []
        clock: list[float] = []
        if self.clock_period_s is not None and bidders:
            clock = [float(x) for x in clock_phase(bidders[0].request.now, self.clock_period_s)]
        for b in bidders:  # one flat list converts to an array faster than nested rows
            flat += b.values()
            flat += types[b.device.index]
            flat += clock
        return np.array(flat, dtype=np.float32).reshape(len(bidders), -1)

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> list[float]:
        u = self.fast(self.observe(bidders)).tolist()  # one batched forward over every bidder
        if self.sample:
            tau = self.fast.tau
            u = [x + tau * math.log(-math.log(max(self._rng.random(), 1e-300))) for x in u]  # x - tau g
        out = []
        for x in u:  # bid = 200 (u + 1), clipped to [0, 400] as the protocol does
            b = BID_SCALE * (x + 1.0)
            out.append(0.0 if b < 0.0 else BID_MAX if b > BID_MAX else b)
        return out
