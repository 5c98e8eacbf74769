"""The bid window: who is in the availability mask m_t, in what order, and how long the host
waits (the slowest bidder's round trip, or the whole window when a member stays silent)."""

from __future__ import annotations

import math

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.protocol.request import StageRequest


def _world(executors: list[tuple[str, float]]) -> cs.World:
    fleet = [{"id": "host", "profile": "linux-laptop", "role": "host", "position_m": [50.0, 50.0],
              "pipelines": [{"name": "p", "stages": ["yolo"], "fps": 1e-6,
                                             "latency_budget_s": 1.0}]}]
    fleet += [{"id": name, "profile": "linux-laptop", "role": "executor", "position_m": [x, 50.0]}
              for name, x in executors]
    data = {"name": "window", "duration_s": 10.0, "area": {"width_m": 3000, "height_m": 100},
            "network": {"topology": "access_point", "access_point_position_m": [50, 50],
                        "shadowing": {"sigma_db": 0.0}, "bid_window_s": 0.05},
            "fleet": fleet}
    return cs.World(validate_scenario(data), "auction", seed=0)


def _call(world: cs.World):  # noqa: ANN202
    host = world.by_id["host"]
    req = StageRequest(1, host, "p", "yolo", 0, 1, 921_600, 1_024, host, 1.0, world.env.now)
    offers, wait, messages = world.bid_window.call(req)
    return [e[0].id for e in offers.entries], offers, wait, messages


def test_everyone_up_and_near_bids_and_the_host_waits_for_the_slowest_reply():
    world = _world([("a", 60.0), ("b", 90.0), ("c", 55.0)])
    ids, offers, wait, messages = _call(world)
    assert ids == ["host", "a", "b", "c"]  # the host first, then fleet order
    rtts = [world.network.route(world.by_id["host"], world.by_id[i], 0.0).rtt_s for i in "abc"]
    assert wait == max(rtts) and 0.0 < wait < 0.05
    assert messages == 2 + 3  # the call and the award, plus a bid from each peer
    # the paper's device rule: each offers its default processor, and the views agree
    assert all(p is d.placement["yolo"] for d, p, _, _ in offers.entries)
    assert [v.placement for v in offers.views()] == [e[1] for e in offers.entries]


def test_a_crashed_or_leaving_device_is_silent_and_costs_no_wait():
    world = _world([("a", 60.0), ("b", 90.0), ("c", 55.0)])
    world.by_id["b"].set_state(0.0, alive=False)
    world.by_id["c"].set_state(0.0, accepting=False)
    ids, _, wait, messages = _call(world)
    assert ids == ["host", "a"]
    assert wait == world.network.route(world.by_id["host"], world.by_id["a"], 0.0).rtt_s
    assert messages == 3


def test_an_unreachable_member_is_masked_out_and_keeps_the_host_waiting_the_whole_window():
    world = _world([("a", 60.0), ("far", 2900.0)])
    assert not world.network.route(world.by_id["host"], world.by_id["far"], 0.0).up
    ids, _, wait, _ = _call(world)
    assert ids == ["host", "a"]
    assert wait == 0.05


def test_a_limited_call_goes_to_the_nearest_neighbours_at_the_link_refresh_tick():
    """network.max_bidders: the host calls its k nearest devices that are up, as a scan of
    everyone's position at the current link-refresh tick finds them, and never itself."""
    from cohortsim.experiments.fleetgen import generate_fleet

    data = generate_fleet(14, executors=4, seed=5)
    data["network"]["max_bidders"] = 3
    data["duration_s"] = 60.0
    world = cs.World(validate_scenario(data), "auction", seed=1)
    window = world.bid_window
    for t in (0.0, 7.33, 7.38, 19.95, 41.2):
        if t > world.env.now:
            world.env.run(until=t)
        tick = world.network.tick(t)
        for host in world.devices[::3]:
            got = window._candidates(host, t)
            hx, hy = host.position(tick)
            others = sorted((((x - hx) ** 2 + (y - hy) ** 2), d.index, d)
                            for d in world.devices if d is not host and d.present and d.alive
                            for x, y in [d.position(tick)])
            assert got == [d for _, _, d in others[:3]], (t, host.id)
    # a fleet no bigger than k + 1 calls everyone
    assert window._candidates(world.devices[0], 41.2) is not window.devices
    small = cs.World(validate_scenario(generate_fleet(3, executors=0, seed=0)), "auction", seed=0)
    small.bid_window.max_bidders = 2
    assert small.bid_window._candidates(small.devices[0], 0.0) is small.bid_window.devices


def test_the_neighbour_lists_and_the_links_read_positions_at_one_tick():
    """At 1.0 s and 10.0 s on the 0.1 s grid, floor(now / step) and now // step disagree (0.1 is
    not exact in binary); the bid window asks the network for its tick, so both read the same."""
    from cohortsim.experiments.fleetgen import generate_fleet

    data = generate_fleet(14, executors=4, seed=5)
    data["network"]["max_bidders"] = 3
    world = cs.World(validate_scenario(data), "auction", seed=1)
    assert world.scenario.network.link_refresh_s == 0.1
    for t in (1.0, 10.0, 0.3, 7.0):
        world.bid_window._candidates(world.devices[0], t)
        assert world.bid_window._tick == world.network.tick(t) == math.floor(t / 0.1) * 0.1, t
    assert world.network.tick(1.0) != (1.0 // 0.1) * 0.1  # the case the two formulas split on


def test_a_host_that_cannot_take_the_stage_is_not_an_offer_and_every_bid_is_a_message():
    world = _world([("a", 60.0), ("b", 90.0)])
    world.by_id["host"].set_state(0.0, accepting=False)
    ids, _, _, messages = _call(world)
    assert ids == ["a", "b"] and messages == 2 + 2


def test_a_host_the_input_cannot_reach_is_not_an_offer():
    """The input sits on a far device: the host cannot fetch it, and only reachable bidders
    that the input can reach stay in."""
    world = _world([("a", 60.0), ("far", 2900.0)])
    host, far = world.by_id["host"], world.by_id["far"]
    req = StageRequest(1, host, "p", "yolo", 1, 2, 921_600, 1_024, far, 1.0, 0.0)
    offers, _, messages = world.bid_window.call(req)
    assert offers.entries == [] and messages == 2


def test_a_silent_member_early_in_the_fleet_does_not_silence_the_rest():
    world = _world([("c", 55.0), ("a", 60.0), ("b", 90.0)])
    world.by_id["c"].set_state(0.0, accepting=False)
    ids, _, _, messages = _call(world)
    assert ids == ["host", "a", "b"] and messages == 2 + 2


def _moving(refresh_s: float, max_bidders: int = 1) -> cs.World:
    """A static host at x = 0, an executor at x = 30 and one driving in from x = 100 at
    1.5 m/s: it is the nearer from t = 46.67 s on."""
    fleet = [{"id": "host", "profile": "linux-laptop", "role": "host", "position_m": [0.0, 50.0],
              "pipelines": [{"name": "p", "stages": ["yolo"], "fps": 1e-6, "latency_budget_s": 1.0}]},
             {"id": "a", "profile": "linux-laptop", "role": "executor", "position_m": [30.0, 50.0]},
             {"id": "b", "profile": "jackal", "role": "executor", "position_m": [100.0, 50.0],
              "mobility": {"kind": "waypoints", "points_m": [[0.0, 50.0]], "speed_mps": 1.5,
                           "loop": False}},
             {"id": "z", "profile": "linux-laptop", "role": "executor", "position_m": [200.0, 50.0]}]
    data = {"name": "moving", "duration_s": 60.0, "area": {"width_m": 300, "height_m": 100},
            "network": {"topology": "access_point", "access_point_position_m": [0, 50],
                        "shadowing": {"sigma_db": 0.0}, "link_refresh_s": refresh_s,
                        "max_bidders": max_bidders},
            "fleet": fleet}
    return cs.World(validate_scenario(data), "auction", seed=0)


def test_neighbours_are_found_where_devices_were_at_the_last_refresh_tick():
    """All four devices on one line, too: the grid of a fleet without area stays coarse."""
    world = _moving(1.0)
    host = world.by_id["host"]
    # at 46.9 s the tick is 46 s: b is still at 31 m, farther than a
    assert [d.id for d in world.bid_window._candidates(host, 46.9)] == ["a"]
    assert [d.id for d in world.bid_window._candidates(host, 47.1)] == ["b"]  # b at 29.5 m
    world = _moving(2.5)
    assert [d.id for d in world.bid_window._candidates(world.by_id["host"], 47.4)] == ["a"]  # tick 45
    assert [d.id for d in world.bid_window._candidates(world.by_id["host"], 47.5)] == ["b"]


def test_with_no_refresh_grid_neighbours_are_found_where_devices_are_now():
    world = _moving(0.0)
    host = world.by_id["host"]
    assert [d.id for d in world.bid_window._candidates(host, 46.6)] == ["a"]
    assert [d.id for d in world.bid_window._candidates(host, 46.7)] == ["b"]


def test_a_fleet_one_larger_than_the_call_is_already_cut_to_the_nearest():
    world = _moving(1.0, max_bidders=2)  # four devices: the host and its 2 nearest of 3
    assert [d.id for d in world.bid_window._candidates(world.by_id["host"], 0.0)] == ["a", "b"]


def test_an_offer_rule_outside_the_protocol_is_refused_with_the_rules():
    from cohortsim.kernel.bid_window import BidWindow

    world = _world([("a", 60.0)])
    with pytest.raises(ValueError) as info:
        BidWindow(world.network, world.devices, 0.05, None, "cheapest")
    assert str(info.value) == "protocol.offer must be one of device, processor (got 'cheapest')"
    assert BidWindow(world.network, world.devices, 0.05, None, "processor").quickest
