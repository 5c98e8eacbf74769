"""The scheduler contract: one small interface for every policy (docs/schedulers.md).

A scheduler decides which bidder runs each stage. The kernel calls, in order:

``start(ctx)``
    once, before time 0. ``ctx`` gives the scheduler its own random stream, the clock,
    the fleet's public description, and ``ctx.every(interval_s, fn)`` for periodic planning (the GA).
``decide(request, offers)``
    for every stage: the kernel's entry point. It calls ``choose(request, offers.views())``;
    the built-in auction overrides it to bid straight from the offers without building views.
``choose(request, bidders) -> int``
    for every stage, with the bidders that answered inside the bid window (the availability mask
    m_t; the host first when it can run the stage). Each bidder's ``placement`` is already the
    processor the scenario's ``protocol.offer`` rule makes it offer. Return an index into
    ``bidders``. The default computes ``bids(request, bidders)`` and applies the paper's rule:
    argmin of bids clipped to [0, 400]. A bid-based scheduler (auction, RL) only implements ``bids``. A scheduler may
    instead return a ``simpy.Event`` (``ctx.event()``) and succeed it later with the index: the frame waits, and
    the clock does not move on its account (this is how the Gym / PettingZoo environments hand
    each decision to an outside agent).
``on_stage_done(record)`` / ``on_frame_done(outcome)``
    optional feedback (rewards for learning schedulers).

Schedulers see only what the protocol carries: each bidder's own observation
(:class:`~cohortsim.protocol.observation.BidderView`) and the stage request. Setting
``uses_auction = False`` (the local Baseline) skips the call for bids: the host runs every stage
and no control messages are sent.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from cohortsim.protocol.auction import winner_index

if TYPE_CHECKING:
    import random

    import simpy

    from cohortsim.config.scenario import Network as NetworkConfig
    from cohortsim.protocol.auction import Offers
    from cohortsim.protocol.observation import BidderView
    from cohortsim.protocol.request import StageRequest


@dataclass(frozen=True)
class StageFacts:
    """A device's published capability for one stage (from its profile, known by discovery)."""

    processor: str
    mean_s: float
    slots: int
    dyn_power_w: float


@dataclass(frozen=True)
class FleetEntry:
    """Public facts about one device: what any peer can learn from discovery."""

    id: str
    index: int
    role: str
    profile: str
    stages: dict[str, StageFacts] = field(default_factory=dict)
    """Default placement per stage the device can run (absent: infeasible there)."""
    eirp_dbm: float = 0.0
    rx_gain_dbi: float = 0.0


@dataclass
class SchedulerContext:
    """What the kernel gives a scheduler at start."""

    rng: random.Random
    fleet: tuple[FleetEntry, ...]
    now: Callable[[], float]
    every: Callable[[float, Callable[[], None]], None]
    telemetry: dict[str, dict[str, float]] = field(default_factory=dict)
    """Latest telemetry broadcast per device id (r and n fields), refreshed at the telemetry rate."""
    np_rng: np.random.Generator | None = None
    """The scheduler's own NumPy stream (vectorised draws, e.g. GA populations)."""
    network: NetworkConfig | None = None
    """The scenario's radio configuration (for link estimates from broadcast positions)."""
    pipelines: tuple[PipelineFacts, ...] = ()
    """Every (host, pipeline) of the scenario: its stages, rate and budget (public workload)."""
    offer: str = "device"
    """The scenario's ``protocol.offer`` rule, already applied to every ``BidderView.placement``."""
    event: Callable[[], simpy.Event] | None = None
    """A new event of the run's clock: what ``choose`` returns to defer a decision, succeeded
    later with the chosen index (an outside agent's decision, as the environments hand over)."""


@dataclass(frozen=True)
class PipelineFacts:
    """A host's pipeline as announced to the fleet."""

    host: str
    name: str
    stages: tuple[str, ...]
    fps: float
    budget_s: float
    input_bytes: tuple[int, ...]
    from_host: tuple[bool, ...]
    output_bytes: int


class BidCountError(ValueError):
    """``bids()`` returned another number of bids than there are bidders. Its method has
    returned, so no frame of the plugin is left to blame: the message names where ``bids`` is
    defined instead (``located``), and the one-line error shows no line of cohortsim's."""

    located = True


def defined_at(method: Callable[..., Any]) -> str:
    """`` (bids() at FILE:LINE)``: where a scheduler's ``bids`` is written, for an error found
    in what it returned (its frame is gone by then, so no traceback can name it)."""
    code = getattr(method, "__code__", None)
    return f" (bids() at {code.co_filename}:{code.co_firstlineno})" if code is not None else ""


class Scheduler:
    """Base class of all schedulers; subclass and override ``bids`` or ``choose``.

    The contract, in types:

    - ``bids(request, bidders) -> Sequence[float]``: exactly one bid per bidder, in the order
      of ``bidders``; lower wins, each is clipped to [0, 400], ties go to the earlier bidder
      (the host first). Returning another number of bids is an error.
    - ``choose(request, bidders) -> int``: an index into ``bidders`` (or a ``simpy.Event``
      succeeded later with one).
    - ``request`` is a :class:`~cohortsim.protocol.request.StageRequest`: ``host`` (a device),
      ``pipeline``, ``stage``, ``stage_index``, ``chain_length``, ``input_bytes``,
      ``output_bytes``, ``source`` (the device holding the input), ``deadline_t`` (a clock
      time, s) and ``now``.
    - ``bidders`` is a list of :class:`~cohortsim.protocol.observation.BidderView`: ``.device``
      (``.id``, ``.role``), ``.placement`` (``.processor``, ``"gpu"`` or ``"cpu"``), ``is_host``,
      every name of ``OBS_FIELDS`` as an attribute (``soc``, ``queue``, ``rtt_ms``, ...),
      ``vector()`` (the paper's o_t^i in ``OBS_FIELDS`` order), ``options`` (every processor
      it could use), ``cost_on(placement)`` (expected wait + service, s), ``moves_input``
      (True when running the stage here means sending its input over the radio; False on the
      device that already holds it) and ``route`` (from the stage's input to this bidder: a
      :class:`~cohortsim.models.route.Route` with ``up``, ``s_per_byte``, the airtime per byte
      summed over its hops, s, ``rtt_s`` and ``rssi_dbm`` of the weakest hop). A bidder's
      estimate of moving the input: ``request.input_bytes * route.s_per_byte + rtt_ms / 1000``
      s (``rtt_ms`` includes the airtime already queued on the shared channel).
    - ``ctx`` (from ``start``) is a :class:`SchedulerContext`: ``rng`` (``random.Random``),
      ``np_rng`` (``numpy.random.Generator``), ``now()``, ``every(interval_s, fn)``, ``fleet``
      (:class:`FleetEntry` per device), ``telemetry`` (device id -> latest broadcast fields),
      ``pipelines``, ``network`` and ``offer``.

    ``name`` is what summaries, tables and figures call the scheduler; it defaults to the
    class name. An exception raised by any of these methods stops the run with one line that
    names the scheduler and the line of its code that raised.
    """

    name: ClassVar[str] = "base"
    uses_auction: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in cls.__dict__:
            cls.name = cls.__name__  # a plugin without a name is called after its class

    def __init__(self, **options: Any) -> None:
        if options:
            raise ValueError(f"scheduler {self.name!r} takes no options (got {', '.join(options)})")

    def device_notes(self) -> dict[str, dict[str, str]]:
        """What the scheduler adds to the summary per device id, read once at the end of a run
        (the rl scheduler: ``{"policy_profile": ...}`` for a device bidding with another
        profile's policy). Each key must be a field of the summary's device entry."""
        return {}

    def start(self, ctx: SchedulerContext) -> None:
        """Called once before the run starts."""
        self.ctx = ctx

    def decide(self, request: StageRequest, offers: Offers) -> int | simpy.Event:
        """The kernel asks this for every stage: ``choose`` over the bidders' views."""
        return self.choose(request, offers.views())

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> Sequence[float]:
        """One bid per bidder (lower wins); clipped to [0, 400] by the protocol."""
        raise NotImplementedError(f"{type(self).__name__} must implement bids() or choose()")

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]) -> int:
        """Index of the winning bidder: the lowest of ``bids`` after clipping."""
        bids = self.bids(request, bidders)
        if len(bids) != len(bidders):
            raise BidCountError(f"bids() returned {len(bids)} bids for {len(bidders)} bidders"
                                f"{defined_at(type(self).bids)}")
        return winner_index(bids)

    def on_stage_done(self, record: dict[str, Any]) -> None:
        """Feedback after each executed stage (optional)."""

    def on_frame_done(self, outcome: dict[str, Any]) -> None:
        """Feedback after each finished frame (optional)."""
