"""The hand-made cost auction used for data collection (paper section IV-A).

Each bidder bids its expected completion cost for the stage, from its own observation:
expected queue wait + service time (with thermal slowdown) + the transfer of the stage input
(and of the result, for the last stage) behind the airtime already queued on the channel (which
the bidder senses in its measured RTT), in points of 10 ms, plus an energy term that grows as the
bidder's battery runs low. Bids above 400 points (4 s) saturate, as the protocol clips them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from cohortsim.protocol.auction import Offers
from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.schedulers.cost import POINTS_PER_S, cheapest, cost_points

if TYPE_CHECKING:
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import Route

__all__ = ["POINTS_PER_S", "AuctionScheduler"]


class AuctionScheduler(Scheduler):
    """Lowest expected cost wins.

    Options: ``energy_weight`` (points per joule of the stage's compute energy, scaled by
    1 / SoC), ``offload_penalty_s`` (a fixed cost of giving work away, s). What a bidder
    offers (its default processor, or the quicker one) is the scenario's ``protocol.offer``.
    """

    name = "auction"

    def __init__(self, energy_weight: float = 0.01, offload_penalty_s: float = 0.0) -> None:
        if energy_weight < 0:
            raise ValueError("energy_weight must be >= 0")
        if offload_penalty_s < 0:
            raise ValueError("offload_penalty_s must be >= 0")
        self.energy_weight = energy_weight
        self.offload_penalty_s = offload_penalty_s
        kind = type(self)  # a subclass that overrides the bid goes through the views
        self._plain = (kind.bid is AuctionScheduler.bid and kind.bids is AuctionScheduler.bids
                       and kind.cost_points is AuctionScheduler.cost_points
                       and kind.choose is Scheduler.choose)

    def bid(self, req: StageRequest, v: BidderView) -> float:
        """The cost bid of one bidder for the processor it offers, in points."""
        return self.cost_points(req, v.device, v.placement, v.route, v.link, v.channel_wait_s)

    def cost_points(self, req: StageRequest, dev: Device, place: Placement, route: Route,
                    link: LinkState, channel_wait_s: float) -> float:
        """The bid from the bidder's own observation, in points (``bid`` on a BidderView)."""
        return cost_points(req, dev, place, route, link, channel_wait_s, self.energy_weight,
                           self.offload_penalty_s)

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> list[float]:
        return [self.bid(request, v) for v in bidders]

    def decide(self, request: StageRequest, offers: Offers) -> int:
        """The winner straight from the offers: one fused loop, no BidderView built. A subclass
        that changes ``bid``, ``bids``, ``cost_points`` or ``choose`` (or a wrapped ``choose``)
        goes through the views instead, so it sees exactly what it overrides."""
        if not self._plain or "choose" in self.__dict__:
            return super().decide(request, offers)
        return cheapest(request, offers, self.energy_weight, self.offload_penalty_s)
