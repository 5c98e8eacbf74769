"""Shadowing as an AR(1) process, routes over one or two hops, and the battery horizon."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from cohortsim.config.device import BatterySpec
from cohortsim.config.scenario import (
    RandomWaypointMobility,
    Shadowing,
    StaticMobility,
    WaypointMobility,
)
from cohortsim.models.battery import Battery
from cohortsim.models.mobility import RandomWaypoint, Static, WaypointPath, build_mobility
from cohortsim.models.radio import DOWN, LinkState, ShadowingProcess
from cohortsim.models.route import NO_ROUTE, direct, via_access_point


def test_shadowing_has_the_asked_sigma_and_correlation_time():
    cfg = Shadowing(sigma_db=4.0, correlation_time_s=10.0, step_s=1.0)
    proc = ShadowingProcess(cfg, random.Random(11))
    xs = [proc.at(float(t)) for t in range(60_000)]
    assert statistics.fmean(xs) == pytest.approx(0.0, abs=0.2)
    assert statistics.pstdev(xs) == pytest.approx(4.0, rel=0.05)
    for lag in (1, 5, 10):
        pairs = list(zip(xs, xs[lag:], strict=False))
        r = statistics.correlation([a for a, _ in pairs], [b for _, b in pairs])
        assert r == pytest.approx(math.exp(-lag / 10.0), abs=0.03), lag
    # between grid points the value is interpolated linearly
    a, b = proc.at(60_000.0), proc.at(60_001.0)
    fresh = ShadowingProcess(cfg, random.Random(11))
    for t in range(60_000):
        fresh.at(float(t))
    assert fresh.at(60_000.25) == pytest.approx(a + 0.25 * (b - a), abs=1e-12)


@pytest.mark.parametrize("sigma_db", [0.5, 1.0, 4.0])
def test_shadowing_starts_in_its_stationary_spread(sigma_db):
    """The first value is already a draw of N(0, sigma): a device is not at 0 dB when the run
    starts (over 4,000 streams, its spread is sigma within 5 %)."""
    cfg = Shadowing(sigma_db=sigma_db, correlation_time_s=10.0, step_s=1.0)
    first = [ShadowingProcess(cfg, random.Random(seed)).at(0.0) for seed in range(4000)]
    assert statistics.pstdev(first) == pytest.approx(sigma_db, rel=0.05)
    assert abs(statistics.fmean(first)) < 4 * sigma_db / math.sqrt(4000)


def test_on_a_half_second_grid_values_between_points_are_interpolated():
    cfg = Shadowing(sigma_db=4.0, correlation_time_s=10.0, step_s=0.5)
    walk = ShadowingProcess(cfg, random.Random(5))
    points = [walk.at(t) for t in (0.0, 0.5, 1.0)]
    between = ShadowingProcess(cfg, random.Random(5))
    assert between.at(0.25) == pytest.approx((points[0] + points[1]) / 2, abs=1e-12)
    assert between.at(0.75) == pytest.approx((points[1] + points[2]) / 2, abs=1e-12)
    # the grid is in seconds: t = 1 s is the walk's second step of 0.5 s
    rng, rho = random.Random(5), math.exp(-0.5 / 10.0)
    walk_by_hand = [rng.gauss(0.0, 4.0)]
    for _ in range(2):
        walk_by_hand.append(rho * walk_by_hand[-1] + math.sqrt(1 - rho**2) * 4.0 * rng.gauss(0.0, 1.0))
    assert points == pytest.approx(walk_by_hand, abs=1e-12)


def test_no_shadowing_is_exactly_zero():
    proc = ShadowingProcess(Shadowing(sigma_db=0.0, correlation_time_s=5.0, step_s=1.0), random.Random(0))
    assert {proc.at(t * 0.7) for t in range(100)} == {0.0}


def _link(rssi: float, rate: float, rtt: float) -> LinkState:
    return LinkState(True, rssi, rate, rtt, 3)


def test_routes_add_airtime_and_rtt_over_two_hops_and_take_the_weaker_rssi():
    a, b = _link(-60.0, 50e6, 0.004), _link(-70.0, 20e6, 0.006)
    r = via_access_point(a, b)
    assert r.up and r.s_per_byte == pytest.approx(8 / 50e6 + 8 / 20e6)
    assert r.rtt_s == pytest.approx(0.010) and r.rssi_dbm == -70.0
    one = direct(b)
    assert one.s_per_byte == pytest.approx(8 / 20e6) and one.rtt_s == 0.006 and one.rssi_dbm == -70.0
    assert via_access_point(a, DOWN) is NO_ROUTE and via_access_point(DOWN, b) is NO_ROUTE
    assert direct(DOWN) is NO_ROUTE and not NO_ROUTE.up and math.isinf(NO_ROUTE.rtt_s)


def test_battery_horizon_is_usable_energy_over_mean_power_capped_at_a_week():
    bat = Battery(BatterySpec(capacity_wh=10.0, cutoff_soc=0.1), initial_soc=0.6)
    usable = (0.6 - 0.1) * 36_000.0
    assert bat.usable_j == pytest.approx(usable) and bat.soc == pytest.approx(0.6)
    assert bat.horizon_s(50.0) == pytest.approx(usable / 50.0)
    assert bat.horizon_s(0.5) == pytest.approx(usable / 0.5)  # under a watt is not "no draw"
    assert bat.horizon_s(0.0) == 604_800.0 and bat.horizon_s(1e-6) == 604_800.0
    bat.drain(usable + 100.0)
    assert bat.usable_j == 0.0 and bat.soc < 0.1
    mains = Battery(BatterySpec(capacity_wh=10.0, mains_powered=True), initial_soc=0.5)
    mains.drain(1e9)
    assert mains.soc == 0.5 and mains.usable_j > 0 and mains.horizon_s(100.0) == 604_800.0


def test_build_mobility_gives_each_kind_its_model_and_top_speed():
    rng = random.Random(0)
    assert isinstance(build_mobility(StaticMobility(kind="static"), (1.0, 2.0), 50, 50, rng), Static)
    wp = build_mobility(WaypointMobility(kind="waypoints", points_m=[[5.0, 5.0]], speed_mps=0.7),
                        (0.0, 0.0), 50, 50, rng)
    assert isinstance(wp, WaypointPath) and wp.max_speed_mps == 0.7
    rw = build_mobility(RandomWaypointMobility(kind="random_waypoint", speed_min_mps=0.2, speed_max_mps=1.1,
                                               pause_s=3.0), (0.0, 0.0), 50, 50, rng)
    assert isinstance(rw, RandomWaypoint) and rw.max_speed_mps == 1.1


def test_random_waypoint_pauses_last_pause_s_and_legs_keep_a_uniform_speed():
    cfg = RandomWaypointMobility(kind="random_waypoint", speed_min_mps=0.5, speed_max_mps=1.5, pause_s=4.0)
    mob = RandomWaypoint((10.0, 10.0), cfg, 100.0, 100.0, random.Random(5))
    speeds, pauses = [], []
    t = 0.0
    while len(speeds) < 200:
        mob.state(t)
        leg = mob._leg
        if leg.length > 0:
            speeds.append(leg.length / (leg.t1 - leg.t0))
        else:
            pauses.append(leg.t1 - leg.t0)
        t = leg.t1 + 1e-6
    assert all(0.5 - 1e-9 <= v <= 1.5 + 1e-9 for v in speeds)
    assert statistics.fmean(speeds) == pytest.approx(1.0, abs=0.06)
    assert pauses and all(p == pytest.approx(4.0) for p in pauses[1:])  # the first is the start
