"""The scheduler registry and plugin contract."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.protocol.auction import clip_bid, winner_index
from cohortsim.protocol.registry import SchedulerError, make_scheduler


class AlwaysHost(cs.Scheduler):
    """A plugin defined outside the package: bids 0 for the host and 400 for everyone else."""

    name = "always-host"

    def bids(self, request, bidders):
        return [0.0 if b.is_host else 400.0 for b in bidders]


def test_builtins_and_did_you_mean():
    assert {"local", "auction"} <= set(cs.available_schedulers())
    with pytest.raises(SchedulerError, match="did you mean 'auction'"):
        make_scheduler("aucton")


def test_module_class_string_loads_a_plugin():
    sched = make_scheduler("tests.schedulers.test_schedulers:AlwaysHost")
    s = cs.run("paper-3robots", sched, duration_s=30)
    assert all(s.devices[r]["offload_share"] == 0.0 for r in ("husky", "jackal", "spot"))
    assert s.network["control_messages"] > 0  # it still runs the auction protocol


def test_winner_rule_clips_and_breaks_ties_towards_the_host():
    assert clip_bid(-5) == 0.0 and clip_bid(1e9) == 400.0 and clip_bid(float("nan")) == 400.0
    assert winner_index([500.0, 400.0, 401.0]) == 0  # all clip to 400: the host keeps it
    assert winner_index([12.0, 3.0, 3.0]) == 1


def test_bad_options_are_reported():
    with pytest.raises(SchedulerError, match="energy_weight"):
        make_scheduler("auction", energy_weight=-1)
    with pytest.raises(SchedulerError, match="takes no options"):
        make_scheduler("local", foo=1)


def test_the_auctions_energy_term_makes_a_low_battery_bid_higher():
    """The same bidder in the same state, at full battery and at a quarter: the energy term
    (joules of the stage's dynamic compute power, over SoC) raises the low-battery bid by
    exactly what it adds, and does nothing with energy_weight 0."""
    from cohortsim.config.loading import load_scenario
    from cohortsim.kernel.world import World
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import SAME
    from cohortsim.protocol.request import StageRequest
    from cohortsim.schedulers.auction import POINTS_PER_S, AuctionScheduler

    world = World(load_scenario("fault-sprint"), "auction", 0)
    dev = world.devices[0]
    place = dev.placements["sam_encoder"][0]
    req = StageRequest(frame_id=1, host=dev, pipeline="sam", stage="sam_encoder", stage_index=1, chain_length=3,
                       input_bytes=1000, output_bytes=64, source=dev, deadline_t=2.0, now=1.0)
    link = LinkState(True, -50.0, 2e8, 0.004, 7)
    auction, plain = AuctionScheduler(energy_weight=0.01), AuctionScheduler(energy_weight=0.0)
    bids = {}
    for soc in (1.0, 0.25):
        dev.battery.energy_j = soc * dev.battery.capacity_j
        bids[soc] = (auction.cost_points(req, dev, place, SAME, link, 0.0),
                     plain.cost_points(req, dev, place, SAME, link, 0.0))
    joules = place.dyn_power_w * place.mean_s
    assert bids[1.0][1] == bids[0.25][1] > 0  # without the term the battery does not matter
    assert bids[0.25][0] > bids[1.0][0]
    assert bids[1.0][0] - bids[1.0][1] == pytest.approx(0.01 * joules)
    assert bids[0.25][0] - bids[0.25][1] == pytest.approx(0.01 * joules / 0.25)
    assert POINTS_PER_S > 0
