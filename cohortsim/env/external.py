"""An external scheduler: each stage decision waits for an outside agent (Gym / PettingZoo)."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import simpy

from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest


class Decision:
    """One pending call for bids: the request, its bidders and the event the frame waits on."""

    __slots__ = ("request", "bidders", "event")

    def __init__(self, request: StageRequest, bidders: Sequence[BidderView], event: simpy.Event) -> None:
        self.request, self.bidders, self.event = request, bidders, event


class ExternalScheduler(Scheduler):
    """Queues every decision; the environment resolves them one at a time."""

    name = "external"

    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        self.pending: deque[Decision] = deque()

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]):  # noqa: ANN201
        ev = self.ctx.event()
        self.pending.append(Decision(request, bidders, ev))
        return ev
