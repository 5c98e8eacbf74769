"""The link-refresh grid: within one tick every link and route is computed once and shared
(both ways), and a new tick starts a new table; the battery watchdog of a device that draws
nothing polls instead of spinning."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.kernel import faults
from cohortsim.kernel.world import World


@pytest.mark.parametrize("scenario", ["paper-3robots", "fault-sprint"])  # access point, ad hoc
def test_links_and_routes_are_computed_once_per_tick_and_shared_both_ways(scenario):
    world = World(cs.load_scenario(scenario), "local", 0)
    net, (a, b, c) = world.network, world.devices[:3]
    step = world.scenario.network.link_refresh_s
    assert step > 0
    r = net.route(a, b, 0.0)
    assert net.route(b, a, 0.0) is r and net.route(a, b, 0.3 * step) is r
    assert net.route(a, c, 0.0) is not r
    if net.ap:
        assert net.ap_link(a, 0.0) is net.ap_link(a, 0.5 * step)
    else:
        assert net.direct_link(a, b, 0.0) is net.direct_link(b, a, 0.5 * step)
    later = net.route(a, b, 1.5 * step)
    assert later is not r and net.route(b, a, 1.7 * step) is later


def test_an_absent_device_near_empty_is_polled_every_tolerance_not_spun():
    """Usable energy 1 uJ and no draw: the next check is ``tolerance_s`` away, not the
    nanoseconds that usable / peak power would give."""
    sc = cs.load_scenario("fault-sprint")  # the laptop only joins at 15 s
    world = World(sc, "local", 0)
    laptop = world.by_id["laptop"]
    assert not laptop.present and laptop.power_w == 0.0
    laptop.battery.mains = False
    laptop.battery.drain(laptop.battery.usable_j - 1e-6)
    watch = faults.battery_watchdog(world, laptop, tolerance_s=2e-3)
    assert next(watch)._delay == 2e-3


def test_the_first_question_at_any_time_gets_the_links_of_that_tick():
    """A fresh network asked first at t = 1 s answers for the tick of 1 s, as one that was
    asked at 0 s first does (no starting value of its clock is taken for an answer)."""
    sc = cs.load_scenario("paper-3robots")
    fresh, warmed = World(sc, "local", 0), World(sc, "local", 0)
    step = sc.network.link_refresh_s
    warmed.network.ap_link(warmed.devices[0], 0.0)
    for t in (1.0, 1.0 + step):
        assert fresh.network.ap_link(fresh.devices[0], t) == warmed.network.ap_link(warmed.devices[0], t)
    moved = fresh.network.ap_link(fresh.devices[0], 1.0 + step)
    assert moved != warmed.network.ap_link(warmed.devices[0], 0.0)  # Husky drives off at 1 m/s


def test_with_no_refresh_grid_every_question_gets_the_link_of_its_own_time():
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"network.link_refresh_s": 0.0})
    world = World(sc, "local", 0)
    net, husky = world.network, world.devices[0]
    first = net.ap_link(husky, 1.0)
    assert net.ap_link(husky, 1.0) is first  # one instant, one answer
    later = net.ap_link(husky, 1.03)  # Husky drives at 1 m/s: 3 cm on, a new answer
    assert later != first and later.rssi_dbm != first.rssi_dbm
    world.run(until=2.0)  # and a run on no grid works
