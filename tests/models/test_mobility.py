"""Mobility in closed form: positions and distance on waypoint paths, random waypoints."""

from __future__ import annotations

import math
import random

import pytest

from cohortsim.config.scenario import RandomWaypointMobility, WaypointMobility
from cohortsim.models.mobility import Leg, RandomWaypoint, Static, WaypointPath


def test_a_looped_square_at_constant_speed_with_pauses():
    cfg = WaypointMobility(kind="waypoints", points_m=[[10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
                           speed_mps=2.0, loop=True, pause_s=1.0)
    path = WaypointPath((0.0, 0.0), cfg)
    # legs: 5 s to (10, 0), pause 1 s, 5 s to (10, 10), pause, 5 s to (0, 10), pause, 5 s home, pause
    assert path.cycle_s == pytest.approx(24.0)
    assert path.cycle_m == pytest.approx(40.0)
    expect = {0.0: (0, 0, 0), 2.5: (5, 0, 5), 5.5: (10, 0, 10), 8.5: (10, 5, 15),
              12.0: (10, 10, 20), 21.75: (0, 2.5, 37.5), 23.5: (0, 0, 40),
              24.0 + 2.5: (5, 0, 45)}
    for t, (x, y, d) in expect.items():
        assert path.state(t) == pytest.approx((x, y, d), abs=1e-9), t
        assert path.distance_m(t) == pytest.approx(d, abs=1e-9), t
        assert path.distance_m(t) == path.state(t)[2]  # the two queries agree bit for bit


def test_a_path_run_once_stops_at_its_last_point():
    cfg = WaypointMobility(kind="waypoints", points_m=[[3.0, 4.0]], speed_mps=1.0, loop=False)
    path = WaypointPath((0.0, 0.0), cfg)
    assert path.state(2.5) == pytest.approx((1.5, 2.0, 2.5))
    assert path.state(100.0) == pytest.approx((3.0, 4.0, 5.0))


def test_random_waypoints_stay_in_the_area_and_within_the_speed_bounds():
    cfg = RandomWaypointMobility(kind="random_waypoint", speed_min_mps=0.5, speed_max_mps=1.5,
                                 pause_s=2.0)
    mob = RandomWaypoint((5.0, 5.0), cfg, 40.0, 30.0, random.Random(3))
    last = mob.state(0.0)
    for k in range(1, 4000):
        t = 0.25 * k
        x, y, d = mob.state(t)
        assert 0.0 <= x <= 40.0 and 0.0 <= y <= 30.0
        step = math.hypot(x - last[0], y - last[1])
        assert step <= d - last[2] + 1e-9  # distance travelled bounds the displacement
        assert d - last[2] <= 1.5 * 0.25 + 1e-9  # never faster than the top speed
        assert mob.distance_m(t) == d
        last = (x, y, d)
    assert last[2] > 0.5 * 1000 * 0.5  # it does move (pauses included)


def test_a_static_device_never_moves():
    s = Static(2.0, 3.0)
    assert s.state(1e6) == (2.0, 3.0, 0.0) and s.distance_m(5.0) == 0.0


def test_a_leg_clamps_outside_its_span_and_a_pause_stays_put():
    leg = Leg(10.0, 14.0, 0.0, 0.0, 4.0, 3.0, 7.0)
    assert leg.length == 5.0
    assert leg.fraction(9.0) == 0.0 and leg.fraction(15.0) == 1.0 and leg.fraction(11.0) == 0.25
    assert leg.at(12.0) == pytest.approx((2.0, 1.5, 9.5))
    pause = Leg(3.0, 3.0, 1.0, 2.0, 1.0, 2.0, 4.0)
    assert pause.fraction(3.0) == 0.0 and pause.at(3.0) == (1.0, 2.0, 4.0)


def test_random_waypoint_legs_follow_the_draws_in_order():
    """The legs, redrawn by hand from the same stream: destination x then y, then the speed,
    then a pause of pause_s; positions on a leg are linear in time."""
    cfg = RandomWaypointMobility(kind="random_waypoint", speed_min_mps=0.5, speed_max_mps=2.0,
                                 pause_s=3.0)
    mob = RandomWaypoint((4.0, 6.0), cfg, 50.0, 20.0, random.Random(11))
    assert mob.max_speed_mps == 2.0
    rng = random.Random(11)
    x0, y0, t0, d0 = 4.0, 6.0, 0.0, 0.0
    for _ in range(3):
        x1, y1 = rng.uniform(0, 50.0), rng.uniform(0, 20.0)
        v = rng.uniform(0.5, 2.0)
        length = math.hypot(x1 - x0, y1 - y0)
        t1 = t0 + length / v
        mid = (t0 + t1) / 2
        assert mob.state(mid) == pytest.approx(((x0 + x1) / 2, (y0 + y1) / 2, d0 + length / 2), abs=1e-9)
        assert mob.state(t1 + 1.5) == pytest.approx((x1, y1, d0 + length), abs=1e-9)  # pausing
        x0, y0, t0, d0 = x1, y1, t1 + 3.0, d0 + length
    # the clock is in the last pause: a query 0.1 s before that pause began is answered from the
    # previous leg, the move (one leg behind is as far back as legs are kept)
    assert mob.state(t0 - 3.0 - 0.1)[2] == pytest.approx(d0 - 0.1 * v, abs=1e-9)


def test_a_path_of_several_points_run_once_ends_at_the_last():
    cfg = WaypointMobility(kind="waypoints", points_m=[[3.0, 0.0], [6.0, 4.0]], speed_mps=1.0, loop=False)
    path = WaypointPath((0.0, 0.0), cfg)
    assert path.state(5.0) == pytest.approx((4.2, 1.6, 5.0))
    for t in (8.0, 9.0, 50.0):  # 8 s is the whole path: 3 m, then 5 m
        assert path.state(t) == pytest.approx((6.0, 4.0, 8.0)) and path.distance_m(t) == pytest.approx(8.0)


def test_a_short_loop_of_under_a_second_still_moves():
    cfg = WaypointMobility(kind="waypoints", points_m=[[0.2, 0.0]], speed_mps=1.0, loop=True)
    path = WaypointPath((0.0, 0.0), cfg)
    assert path.cycle_s == pytest.approx(0.4)
    assert path.state(0.1) == pytest.approx((0.1, 0.0, 0.1))
    assert path.distance_m(0.5) == pytest.approx(0.5)


def test_a_path_that_never_leaves_its_start_stays_there_with_no_distance():
    cfg = WaypointMobility(kind="waypoints", points_m=[[2.0, 3.0]], speed_mps=1.0, loop=True)
    path = WaypointPath((2.0, 3.0), cfg)
    assert path.cycle_s == 0.0
    assert path.state(10.0) == (2.0, 3.0, 0.0) and path.distance_m(10.0) == 0.0


def test_a_trace_walks_straight_between_samples_and_stands_at_its_last():
    from cohortsim.models.mobility import TracePath

    path = TracePath([(0.0, 0.0, 0.0), (10.0, 6.0, 8.0), (20.0, 6.0, 8.0), (25.0, 6.0, 2.0)])
    assert path.state(0.0) == (0.0, 0.0, 0.0)
    assert path.state(5.0) == pytest.approx((3.0, 4.0, 5.0))  # half of the 10 m first leg
    assert path.state(15.0) == pytest.approx((6.0, 8.0, 10.0))  # the stop
    assert path.state(22.5) == pytest.approx((6.0, 5.0, 13.0))
    assert path.state(99.0) == (6.0, 2.0, 16.0) and path.distance_m(30.0) == 16.0
    assert path.max_speed_mps == pytest.approx(1.2)  # 6 m in 5 s on the last leg
    # queries may go back a little (the link-refresh grid): the same answers
    assert path.state(5.0) == pytest.approx((3.0, 4.0, 5.0))


def test_a_trace_mobility_is_built_from_the_samples_the_scenario_read(tmp_path):
    import random

    from cohortsim.config.scenario import TraceMobility
    from cohortsim.models.mobility import TracePath, build_mobility

    cfg = TraceMobility(kind="trace", file=str(tmp_path / "walk.csv"))
    cfg._samples = [(0.0, 1.0, 1.0), (4.0, 5.0, 4.0)]
    path = build_mobility(cfg, (1.0, 1.0), 10.0, 10.0, random.Random(0))
    assert isinstance(path, TracePath) and path.state(2.0) == pytest.approx((3.0, 2.5, 2.5))
