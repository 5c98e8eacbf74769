"""The auction's bid, term by term against the formula in its docstring, and the fused decide
loop against the same choice made through the bidders' views."""

from __future__ import annotations

import math

import pytest

from cohortsim.config.loading import load_scenario
from cohortsim.kernel.world import World
from cohortsim.models.radio import LinkState
from cohortsim.models.route import SAME, Route
from cohortsim.protocol.auction import Offers
from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.observation import expected_cost_s
from cohortsim.protocol.request import StageRequest
from cohortsim.schedulers.auction import POINTS_PER_S, AuctionScheduler


@pytest.fixture(scope="module")
def world():
    return World(load_scenario("fault-sprint"), "auction", 0)


def _req(host, index=1, length=3, source=None):  # noqa: ANN001, ANN202
    return StageRequest(frame_id=1, host=host, pipeline="sam", stage="sam_encoder", stage_index=index,
                        chain_length=length, input_bytes=1000, output_bytes=64, source=source or host,
                        deadline_t=2.0, now=1.0)


LINK = LinkState(True, -50.0, 2e6, 0.004, 7)
ROUTE = Route(True, 4e-6, 0.006, -55.0)


def _energy(dev, place, weight):  # noqa: ANN001, ANN202
    soc = dev.battery.soc
    return weight * place.dyn_power_w * place.mean_s / (soc if soc > 0.01 else 0.01)


# --- the winner's rule in the fused loop, the link floor, and the baseline's choice ---

def _place(dev):  # noqa: ANN001, ANN202
    return dev.placements["sam_encoder"][0]


def test_the_fused_decide_clips_bids_as_the_protocol_does(world):
    from dataclasses import replace

    from cohortsim.protocol.auction import winner_index

    host, other = world.devices[0], world.devices[1]
    req = _req(host)
    a = AuctionScheduler(energy_weight=0.0)
    slow, slower = Route(True, 0.0, 2e3, -80.0), Route(True, 0.0, 1e4, -80.0)  # 1,000 s and 5,000 s to get the input

    def decide(entries, request=req, scheduler=a):  # noqa: ANN001, ANN202
        offers = Offers(request, 0.0)
        offers.entries = entries
        bids = scheduler.bids(request, offers.views())
        offers._views = None
        assert scheduler.decide(request, offers) == winner_index(bids)  # the protocol's rule, on the raw bids
        return scheduler.decide(request, offers)

    # every bid above 400 points is 400: a tie, which the first bidder wins, whatever its raw bid
    assert decide([(host, _place(host), slower, LINK), (other, _place(other), slow, LINK)]) == 0
    # a NaN bid counts as the worst, 400: the first bidder still wins a tie with a saturated bid
    nothing = replace(req, input_bytes=0)  # 0 bytes x infinite airtime per byte
    assert decide([(host, _place(host), Route(True, math.inf, 0.0, -80.0), LINK),
                   (other, _place(other), slow, LINK)], nothing) == 0
    # a bid just under the top beats a saturated one ahead of it
    plain = a.cost_points(req, other, _place(other), ROUTE, LINK, 0.0)
    assert plain < 399.5
    near_top = AuctionScheduler(energy_weight=0.0, offload_penalty_s=(399.5 - plain) / POINTS_PER_S)
    assert near_top.cost_points(req, other, _place(other), ROUTE, LINK, 0.0) == pytest.approx(399.5)
    assert decide([(host, _place(host), slower, LINK), (other, _place(other), ROUTE, LINK)], req, near_top) == 1
    # and one just over it is 400, a tie with the saturated bid ahead of it
    over_top = AuctionScheduler(energy_weight=0.0, offload_penalty_s=(400.5 - plain) / POINTS_PER_S)
    assert over_top.cost_points(req, other, _place(other), ROUTE, LINK, 0.0) == pytest.approx(400.5)
    assert decide([(host, _place(host), slower, LINK), (other, _place(other), ROUTE, LINK)], req, over_top) == 0


def test_a_subclass_that_changes_the_bid_is_decided_by_its_own_bid(world):
    from cohortsim.protocol.auction import BID_MAX, winner_index

    class Dearest(AuctionScheduler):  # the dearest bidder wins: an inverted auction
        name = "auction-dearest"

        def bid(self, req, v):  # noqa: ANN001, ANN201
            return BID_MAX - super().bid(req, v)

    req, offers = _offers(world)
    cheapest = AuctionScheduler().decide(req, offers)
    inverted = Dearest()
    assert not inverted._plain
    want = winner_index([BID_MAX - AuctionScheduler().bid(req, v) for v in offers.views()])
    assert inverted.decide(req, offers) == want != cheapest


def test_a_subclass_that_changes_cost_points_is_asked_for_every_bid(world):
    """The fused loop prices with the module's cost function; a subclass that overrides the
    method instead goes through the views, so its own price decides."""
    from cohortsim.protocol.auction import winner_index

    class HostPays(AuctionScheduler):  # the host's own bid costs 400 more: offloading wins
        name = "auction-host-pays"

        def cost_points(self, req, dev, place, route, link, channel_wait_s):  # noqa: ANN001, ANN201
            extra = 400.0 if dev is req.host else 0.0
            return super().cost_points(req, dev, place, route, link, channel_wait_s) + extra

    req, offers = _offers(world)
    plain, host_pays = AuctionScheduler(), HostPays()
    assert plain._plain and not host_pays._plain
    want = winner_index([host_pays.bid(req, v) for v in offers.views()])
    assert offers.entries[want][0] is not req.host
    assert host_pays.decide(req, offers) == want


def test_a_link_faster_than_one_bit_per_second_is_priced_at_its_own_rate(world):
    host, other = world.devices[0], world.devices[1]
    a = AuctionScheduler(energy_weight=0.0)
    base = a.cost_points(_req(host, index=2), other, _place(other), SAME, LinkState(True, -90.0, 1e9, 0.0, 0), 0.0)
    for rate in (1.5, 2.0):
        got = a.cost_points(_req(host, index=2), other, _place(other), SAME, LinkState(True, -90.0, rate, 0.0, 0), 0.0)
        assert got - base == pytest.approx(64 * 8.0 * (1 / rate - 1 / 1e9) * POINTS_PER_S, rel=1e-9), rate


def test_the_local_baseline_asked_anyway_keeps_the_stage_on_its_host(world):
    from cohortsim.schedulers.local import LocalScheduler

    req, offers = _offers(world)
    views = offers.views()
    assert LocalScheduler.uses_auction is False and views[0].is_host and not views[1].is_host
    assert LocalScheduler().choose(req, views) == 0


def test_the_bid_is_service_transfers_channel_queue_penalty_and_energy(world):
    host, other = world.devices[0], world.devices[1]
    place = other.placements["sam_encoder"][0]
    base = expected_cost_s(other, place)
    a = AuctionScheduler(energy_weight=0.02, offload_penalty_s=0.3)
    assert (a.energy_weight, a.offload_penalty_s) == (0.02, 0.3)
    # another device, a middle stage: the input comes over ROUTE, queued behind 0.05 s of channel
    got = a.cost_points(_req(host), other, place, ROUTE, LINK, 0.05)
    want = (base + 0.5 * 0.006 + 1000 * 4e-6 + 0.05 + 0.3) * POINTS_PER_S + _energy(other, place, 0.02)
    assert got == pytest.approx(want, rel=1e-12)
    # the last stage: the result goes home too, a second transfer behind the same channel load
    got = a.cost_points(_req(host, index=2), other, place, ROUTE, LINK, 0.05)
    home = 0.5 * 0.004 + 64 * 8.0 / 2e6
    want = (base + 0.5 * 0.006 + 1000 * 4e-6 + home + 2 * 0.05 + 0.3) * POINTS_PER_S + _energy(other, place, 0.02)
    assert got == pytest.approx(want, rel=1e-12)
    # a link slower than 1 bit/s is priced at 1 bit/s, not divided by (almost) zero
    slow = LinkState(True, -90.0, 0.5, 0.004, 0)
    got = a.cost_points(_req(host, index=2), other, place, ROUTE, slow, 0.0)
    want = (base + 0.5 * 0.006 + 1000 * 4e-6 + 0.5 * 0.004 + 64 * 8.0 + 0.3) * POINTS_PER_S + _energy(other, place, 0.02)
    assert got == pytest.approx(want, rel=1e-12)
    # the input already there (SAME route): no transfer, no channel wait for it, only the result's
    got = a.cost_points(_req(host, index=2), other, place, SAME, LINK, 0.05)
    want = (base + home + 0.05 + 0.3) * POINTS_PER_S + _energy(other, place, 0.02)
    assert got == pytest.approx(want, rel=1e-12)
    # a route that costs airtime only, or RTT only, is still a transfer
    for route, extra in ((Route(True, 4e-6, 0.0, -50.0), 1000 * 4e-6), (Route(True, 0.0, 0.006, -50.0), 0.003)):
        got = a.cost_points(_req(host), other, place, route, LINK, 0.05)
        want = (base + extra + 0.05 + 0.3) * POINTS_PER_S + _energy(other, place, 0.02)
        assert got == pytest.approx(want, rel=1e-12)


def test_the_host_pays_no_penalty_and_no_return_of_its_own_result(world):
    host = world.devices[0]
    place = host.placements["sam_encoder"][0]
    base = expected_cost_s(host, place)
    a = AuctionScheduler(energy_weight=0.0, offload_penalty_s=0.3)
    assert a.cost_points(_req(host, index=2), host, place, SAME, LINK, 0.05) == pytest.approx(
        base * POINTS_PER_S, rel=1e-12)
    got = a.cost_points(_req(host, index=2, source=world.devices[1]), host, place, ROUTE, LINK, 0.05)
    assert got == pytest.approx((base + 0.003 + 1000 * 4e-6 + 0.05) * POINTS_PER_S, rel=1e-12)


def test_an_empty_battery_is_priced_as_one_percent(world):
    dev = world.devices[1]
    place = dev.placements["sam_encoder"][0]
    a, plain = AuctionScheduler(energy_weight=0.01), AuctionScheduler(energy_weight=0.0)
    saved = dev.battery.energy_j
    try:
        joules = place.dyn_power_w * place.mean_s
        for soc, divisor in ((0.0, 0.01), (0.005, 0.01), (0.02, 0.02)):
            dev.battery.energy_j = soc * dev.battery.capacity_j
            extra = (a.cost_points(_req(world.devices[0]), dev, place, SAME, LINK, 0.0)
                     - plain.cost_points(_req(world.devices[0]), dev, place, SAME, LINK, 0.0))
            assert extra == pytest.approx(0.01 * joules / divisor, rel=1e-9), soc
    finally:
        dev.battery.energy_j = saved


def test_the_defaults_and_bad_options():
    a = AuctionScheduler()
    assert (a.energy_weight, a.offload_penalty_s, a.name) == (0.01, 0.0, "auction")
    AuctionScheduler(energy_weight=0.0, offload_penalty_s=0.0)  # zero is allowed
    with pytest.raises(ValueError) as err:
        AuctionScheduler(energy_weight=-0.001)
    assert str(err.value) == "energy_weight must be >= 0"
    with pytest.raises(ValueError) as err:
        AuctionScheduler(offload_penalty_s=-1e-9)
    assert str(err.value) == "offload_penalty_s must be >= 0"


def _offers(world, wait=0.02):  # noqa: ANN001, ANN202
    host = world.devices[0]
    req = _req(host, index=2)
    offers = Offers(req, wait)
    routes = [SAME, ROUTE, Route(True, 1e-7, 0.001, -40.0), Route(True, 1e-3, 0.2, -85.0)]
    for dev, route in zip(world.devices, routes, strict=False):
        if "sam_encoder" in dev.placements:
            offers.entries.append((dev, dev.placements["sam_encoder"][0], route, LINK))
    return req, offers


class Views(AuctionScheduler):
    name = "auction-views"

    def bid(self, req, v):  # noqa: ANN001, ANN201 - the same bid, through the view
        return super().bid(req, v)


def test_the_fused_decide_picks_what_the_views_pick(world):
    req, offers = _offers(world)
    assert len(offers) >= 3
    for weight, penalty in ((0.01, 0.0), (0.0, 0.5), (5.0, 0.0), (0.0, 0.0)):
        fused = AuctionScheduler(energy_weight=weight, offload_penalty_s=penalty)
        viewed = Views(energy_weight=weight, offload_penalty_s=penalty)
        assert fused._plain and not viewed._plain
        bids = [fused.bid(req, v) for v in offers.views()]
        assert fused.bids(req, offers.views()) == bids
        assert fused.decide(req, offers) == viewed.decide(req, offers) == Scheduler.choose(fused, req, offers.views())
        assert fused.decide(req, offers) == min(range(len(bids)), key=lambda i: (min(max(bids[i], 0.0), 400.0), i))


def test_a_choose_wrapped_on_the_instance_is_honoured(world):
    req, offers = _offers(world)
    a = AuctionScheduler()
    a.choose = lambda request, bidders: len(bidders) - 1
    assert a.decide(req, offers) == len(offers) - 1
    assert AuctionScheduler().decide(req, offers) != len(offers) - 1 or len(offers) == 1


def test_every_bid_above_the_top_leaves_the_stage_with_the_first_bidder(world):
    req, offers = _offers(world)
    a = AuctionScheduler(offload_penalty_s=1e6, energy_weight=0.0)
    far = Offers(req, 0.0)
    far.entries = [(d, p, Route(True, 1.0, 1e4, -90.0), LINK) for d, p, _, _ in offers.entries]
    assert a.decide(req, far) == 0
