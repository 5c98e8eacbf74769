"""The hand-made cost auction used for data collection (paper section IV-A).

Each bidder bids its expected completion cost for the stage, from its own observation:
expected queue wait + service time (with thermal slowdown) + the transfer of the stage input
(and of the result, for the last stage) behind the airtime already queued on the channel (which
the bidder senses in its measured RTT), in points of 10 ms, plus an energy term that grows as the
bidder's battery runs low. Bids above 400 points (4 s) saturate, as the protocol clips them.
"""

from __future__ import annotations

from collections.abc import Sequence

from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.schedulers.base import Scheduler, offer_conflict

POINTS_PER_S = 100.0  # 1 bid point = 10 ms


class AuctionScheduler(Scheduler):
    """Lowest expected cost wins.

    Options: ``energy_weight`` (points per joule of the stage's compute energy, scaled by
    1 / SoC), ``offload_penalty_s`` (a fixed cost of giving work away, s). What a bidder
    offers (its default processor, or the quicker one) is the scenario's ``protocol.offer``;
    the legacy option ``cpu_offers`` is accepted only when it agrees with it.
    """

    name = "auction"

    def __init__(self, energy_weight: float = 0.01, offload_penalty_s: float = 0.0,
                 cpu_offers: bool | None = None) -> None:
        if energy_weight < 0:
            raise ValueError("energy_weight must be >= 0")
        if offload_penalty_s < 0:
            raise ValueError("offload_penalty_s must be >= 0")
        self.energy_weight = energy_weight
        self.offload_penalty_s = offload_penalty_s
        self.cpu_offers = cpu_offers

    def protocol_conflict(self, offer: str) -> str | None:
        return offer_conflict(self.cpu_offers, offer)

    def bid(self, req: StageRequest, v: BidderView) -> float:
        """The cost bid of one bidder for the processor it offers, in points."""
        dev = v.device
        best = v.placement
        cost = v.cost_on(best)
        service = best.mean_s
        path = v.path
        moves = 0
        if path.s_per_byte > 0.0 or path.rtt_s > 0.0:
            cost += 0.5 * path.rtt_s + req.input_bytes * path.s_per_byte
            moves += 1
        if req.is_last and not v.is_host:
            cost += 0.5 * v.link.rtt_s + req.output_bytes * 8.0 / max(v.link.rate_bps, 1.0)
            moves += 1
        cost += moves * v.channel_wait_s  # each transfer queues behind the sensed channel load
        if not v.is_host:
            cost += self.offload_penalty_s
        # energy-aware: joules of dynamic compute power for this stage, dearer on a low battery
        pw = dev.profile.power
        dyn_w = (pw.gpu_peak_w - pw.gpu_idle_w) if best.processor == "gpu" else (pw.cpu_peak_w - pw.cpu_idle_w) / dev.slots("cpu")
        soc = max(v.soc, 0.01)
        return cost * POINTS_PER_S + self.energy_weight * dyn_w * service / soc

    def bids(self, request: StageRequest, bidders: Sequence[BidderView]) -> list[float]:
        return [self.bid(request, v) for v in bidders]
