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

from cohortsim.protocol.auction import BID_MAX, BID_MIN, Offers
from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.observation import BidderView, expected_cost_s
from cohortsim.protocol.request import StageRequest

if TYPE_CHECKING:
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import Route

POINTS_PER_S = 100.0  # 1 bid point = 10 ms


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
                       and kind.choose is Scheduler.choose)

    def bid(self, req: StageRequest, v: BidderView) -> float:
        """The cost bid of one bidder for the processor it offers, in points."""
        return self.cost_points(req, v.device, v.placement, v.route, v.link, v.channel_wait_s)

    def cost_points(self, req: StageRequest, dev: Device, place: Placement, route: Route,
                    link: LinkState, channel_wait_s: float) -> float:
        """The bid from the bidder's own observation, in points (``bid`` on a BidderView)."""
        cost = expected_cost_s(dev, place)
        moves = 0
        if route.s_per_byte > 0.0 or route.rtt_s > 0.0:
            cost += 0.5 * route.rtt_s + req.input_bytes * route.s_per_byte
            moves += 1
        is_host = dev is req.host
        if not is_host and req.stage_index == req.chain_length - 1:  # the result goes home too
            rate = link.rate_bps
            cost += 0.5 * link.rtt_s + req.output_bytes * 8.0 / (rate if rate > 1.0 else 1.0)
            moves += 1
        cost += moves * channel_wait_s  # each transfer queues behind the sensed channel load
        if not is_host:
            cost += self.offload_penalty_s
        # energy-aware: joules of dynamic compute power for this stage, dearer on a low battery
        battery = dev.battery
        soc = battery.energy_j / battery.capacity_j  # battery.soc
        return cost * POINTS_PER_S + self.energy_weight * place.dyn_power_w * place.mean_s / (
            soc if soc > 0.01 else 0.01)

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> list[float]:
        return [self.bid(request, v) for v in bidders]

    def decide(self, request: StageRequest, offers: Offers) -> int:
        """The winner straight from the offers: one fused loop, no BidderView built. A subclass
        that changes ``bid``, ``bids`` or ``choose`` (or a wrapped ``choose``) goes through the
        views instead, so it sees exactly what it overrides."""
        if not self._plain or "choose" in self.__dict__:
            return super().decide(request, offers)
        busy = offers.channel_wait_s
        bid = self.cost_points
        best, best_i = BID_MAX + 1.0, 0
        for j, (dev, place, route, link) in enumerate(offers.entries):
            c = bid(request, dev, place, route, link, busy)
            c = BID_MAX if c != c else BID_MIN if c < BID_MIN else BID_MAX if c > BID_MAX else c  # clip_bid
            if c < best:
                best, best_i = c, j
        return best_i
