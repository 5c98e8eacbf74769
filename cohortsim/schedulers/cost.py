"""The auction's cost bid, as plain functions: the part of ``schedulers.auction`` that runs per
bidder, kept out of the class so that the compiled accelerator (``core.accel``) can compile it
while the scheduler stays a class users subclass.

A bid is the bidder's expected completion cost for the stage from its own observation, in
points of 10 ms: expected queue wait + service time (with thermal slowdown) + the transfer of
the stage input (and of the result, for the last stage) behind the airtime already queued on
the channel, plus an energy term that grows as the bidder's battery runs low.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from cohortsim.protocol.auction import BID_MAX, BID_MIN, Offers
from cohortsim.protocol.observation import expected_cost_s
from cohortsim.protocol.request import StageRequest

if TYPE_CHECKING:
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import Route

POINTS_PER_S = 100.0  # 1 bid point = 10 ms


def cost_points(req: StageRequest, dev: Device, place: Placement, route: Route, link: LinkState,
                channel_wait_s: float, energy_weight: float, offload_penalty_s: float) -> float:
    """One bidder's cost bid for the processor it offers, in points (unclipped)."""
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
        cost += offload_penalty_s
    # energy-aware: joules of dynamic compute power for this stage, dearer on a low battery
    battery = dev.battery
    soc = battery.energy_j / battery.capacity_j  # battery.soc
    return cost * POINTS_PER_S + energy_weight * place.dyn_power_w * place.mean_s / (
        soc if soc > 0.01 else 0.01)


def cheapest(req: StageRequest, offers: Offers, energy_weight: float, offload_penalty_s: float) -> int:
    """The index of the lowest clipped cost bid among the offers (the first on a tie): the
    auction's winner in one loop, without a BidderView."""
    busy = offers.channel_wait_s
    best, best_i = BID_MAX + 1.0, 0
    for j, (dev, place, route, link) in enumerate(offers.entries):
        c = cost_points(req, dev, place, route, link, busy, energy_weight, offload_penalty_s)
        c = BID_MAX if c != c else BID_MIN if c < BID_MIN else BID_MAX if c > BID_MAX else c  # clip_bid
        if c < best:
            best, best_i = c, j
    return best_i
