"""Mobility models in closed form: position and distance travelled at time t, no ticking.

Queries come at the simulation clock, which never goes back, so the random-waypoint model keeps
only its current leg (memory stays flat in run length).
"""

from __future__ import annotations

import bisect
import itertools
import math
import random

from cohortsim.config.scenario import (
    RandomWaypointMobility,
    StaticMobility,
    TraceMobility,
    WaypointMobility,
)

_HOLD_MARGIN_S = 1e-6
"""How far inside a waypoint pause ``WaypointPath.distance_m`` answers from memory, s."""


class Leg:
    """Straight motion from p0 at t0 to p1 at t1 (p0 == p1 for a pause); d0 = distance before t0."""

    __slots__ = ("t0", "t1", "x0", "y0", "x1", "y1", "d0", "length", "_inv_span")

    def __init__(self, t0: float, t1: float, x0: float, y0: float, x1: float, y1: float,
                 d0: float) -> None:
        self.t0, self.t1, self.x0, self.y0, self.x1, self.y1, self.d0 = t0, t1, x0, y0, x1, y1, d0
        self.length = math.hypot(x1 - x0, y1 - y0)
        span = t1 - t0
        self._inv_span = 1.0 / span if span > 0 else 0.0

    def fraction(self, t: float) -> float:
        """How far along the leg t is, in [0, 1]."""
        f = (t - self.t0) * self._inv_span
        return 0.0 if f < 0.0 else 1.0 if f > 1.0 else f

    def at(self, t: float) -> tuple[float, float, float]:
        """Position (x, y) and cumulative distance at t, t0 <= t <= t1."""
        f = self.fraction(t)
        return (self.x0 + f * (self.x1 - self.x0), self.y0 + f * (self.y1 - self.y0),
                self.d0 + f * self.length)


class Mobility:
    """Interface: ``state(t) -> (x, y, distance_travelled_m)``, ``distance_m(t)`` and
    ``max_speed_mps``."""

    max_speed_mps: float = 0.0

    def state(self, t: float) -> tuple[float, float, float]:
        raise NotImplementedError

    def distance_m(self, t: float) -> float:
        """Distance travelled by t (motion energy is charged per metre at every event)."""
        return self.state(t)[2]


class Static(Mobility):
    """A device that stays where it is."""

    def __init__(self, x: float, y: float) -> None:
        self._s = (x, y, 0.0)

    def state(self, t: float) -> tuple[float, float, float]:
        return self._s

    def distance_m(self, t: float) -> float:
        return 0.0


class WaypointPath(Mobility):
    """A fixed route at constant speed with dwell at each waypoint; looped or once."""

    def __init__(self, start: tuple[float, float], cfg: WaypointMobility) -> None:
        self.max_speed_mps = cfg.speed_mps
        pts = [tuple(start)] + [tuple(p) for p in cfg.points_m]
        if cfg.loop:
            pts.append(tuple(start))
        self.loop = cfg.loop
        self.legs: list[Leg] = []
        t = d = 0.0
        for (xa, ya), (xb, yb) in itertools.pairwise(pts):
            dt = math.hypot(xb - xa, yb - ya) / cfg.speed_mps
            self.legs.append(Leg(t, t + dt, xa, ya, xb, yb, d))
            t += dt
            d += self.legs[-1].length
            if cfg.pause_s > 0:
                self.legs.append(Leg(t, t + cfg.pause_s, xb, yb, xb, yb, d))
                t += cfg.pause_s
        self.cycle_s = t
        self.cycle_m = d
        self._i = 0
        self._end = (pts[-1][0], pts[-1][1], d)
        self._last_t = -1.0
        self._last = self._end
        # distance_m inside the pause under way: [_hold_lo, _hold_hi] (clock times) travels
        # nothing, so it answers _hold_d without the cycle and leg arithmetic (none yet)
        self._hold_lo, self._hold_hi, self._hold_d = 1.0, 0.0, 0.0

    def state(self, t: float) -> tuple[float, float, float]:
        if t == self._last_t:  # many questions arrive at one instant (bids, energy, telemetry)
            return self._last
        self._last_t = t
        self._last = out = self._state(t)
        return out

    def _state(self, t: float) -> tuple[float, float, float]:
        if self.cycle_s <= 0:
            return self._end
        cycles = 0.0
        if self.loop:
            cycles, t = divmod(t, self.cycle_s)
        elif t >= self.cycle_s:
            return self._end
        x, y, d = self._leg(t).at(t)
        return x, y, d + cycles * self.cycle_m

    def _leg(self, t: float) -> Leg:
        """The leg under way at t within the cycle (queries move forward, or back a little)."""
        legs = self.legs
        i = self._i
        while i > 0 and t < legs[i].t0:  # a slightly earlier query (the link-refresh grid)
            i -= 1
        while legs[i].t1 < t:
            i += 1
        self._i = i
        return legs[i]

    def distance_m(self, t: float) -> float:
        # the third entry of state(t), computed the same way without the position
        if self._hold_lo <= t <= self._hold_hi:
            return self._hold_d
        if self.cycle_s <= 0:
            return self._end[2]
        cycles = 0.0
        clock = t
        if self.loop:
            cycles, t = divmod(t, self.cycle_s)
        elif t >= self.cycle_s:
            return self._end[2]
        leg = self.legs[self._i]
        if not leg.t0 <= t <= leg.t1:  # the current leg answers most queries: _leg keeps it
            leg = self._leg(t)
        f = (t - leg.t0) * leg._inv_span  # Leg.fraction, written out (once per energy event)
        f = 0.0 if f < 0.0 else 1.0 if f > 1.0 else f
        d = leg.d0 + f * leg.length + cycles * self.cycle_m
        if leg.length == 0.0:  # a pause: every query inside it gives this same d, bit for bit
            self._hold_pause(clock - t, leg, d)
        return d

    def _hold_pause(self, start: float, leg: Leg, d: float) -> None:
        """Remember the pause ``leg`` of the cycle that began at clock time ``start``.

        The window stays _HOLD_MARGIN_S inside the pause at both ends, far above the rounding of
        ``start`` (about 1e-12 s), so any clock time in it falls in the same cycle and the same
        leg, where the distance is ``leg.d0 + 0.0 + cycles * cycle_m``: exactly ``d``."""
        self._hold_lo = start + leg.t0 + _HOLD_MARGIN_S
        self._hold_hi = start + leg.t1 - _HOLD_MARGIN_S
        self._hold_d = d


class RandomWaypoint(Mobility):
    """Random waypoint: uniform destination in the area, uniform speed, then a pause.

    Legs are drawn lazily as the clock passes them; only the current and the previous leg are
    kept, so queries may lag the clock by at most one leg (the link-refresh grid does).
    """

    def __init__(self, start: tuple[float, float], cfg: RandomWaypointMobility,
                 width_m: float, height_m: float, rng: random.Random) -> None:
        self.max_speed_mps = cfg.speed_max_mps
        self._cfg, self._w, self._h, self._rng = cfg, width_m, height_m, rng
        self._leg = Leg(0.0, 0.0, start[0], start[1], start[0], start[1], 0.0)
        self._prev = self._leg  # kept for queries a little behind the clock (link-refresh grid)
        self._moving = False  # the zero-length first leg counts as a pause, so motion comes next

    def _next(self) -> None:
        cur = self._prev = self._leg
        d = cur.d0 + cur.length
        if not self._moving:
            x1, y1 = self._rng.uniform(0, self._w), self._rng.uniform(0, self._h)
            v = self._rng.uniform(self._cfg.speed_min_mps, self._cfg.speed_max_mps)
            dt = math.hypot(x1 - cur.x1, y1 - cur.y1) / v
            self._leg = Leg(cur.t1, cur.t1 + dt, cur.x1, cur.y1, x1, y1, d)
        else:
            self._leg = Leg(cur.t1, cur.t1 + self._cfg.pause_s, cur.x1, cur.y1, cur.x1, cur.y1, d)
        self._moving = not self._moving

    def state(self, t: float) -> tuple[float, float, float]:
        return self._leg_at(t).at(t)

    def distance_m(self, t: float) -> float:
        leg = self._leg_at(t)
        return leg.d0 + leg.fraction(t) * leg.length

    def _leg_at(self, t: float) -> Leg:
        while self._leg.t1 < t:
            self._next()
        return self._leg if t >= self._leg.t0 else self._prev


class TracePath(Mobility):
    """A recorded path: straight legs at constant speed between (t, x, y) samples (from t = 0),
    then standing at the last sample."""

    def __init__(self, samples: list[tuple[float, float, float]]) -> None:
        self.legs: list[Leg] = []
        d = 0.0
        for (ta, xa, ya), (tb, xb, yb) in itertools.pairwise(samples):
            self.legs.append(Leg(ta, tb, xa, ya, xb, yb, d))
            d += self.legs[-1].length
        self.starts = [leg.t0 for leg in self.legs]
        self.max_speed_mps = max((leg.length / (leg.t1 - leg.t0) for leg in self.legs), default=0.0)
        last = samples[-1]
        self._end_t = last[0]
        self._end = (last[1], last[2], d)

    def state(self, t: float) -> tuple[float, float, float]:
        if t >= self._end_t:
            return self._end
        i = bisect.bisect_right(self.starts, t) - 1
        return self.legs[max(i, 0)].at(t)


def build_mobility(cfg: StaticMobility | WaypointMobility | RandomWaypointMobility | TraceMobility,
                   start: tuple[float, float], width_m: float, height_m: float,
                   rng: random.Random) -> Mobility:
    """The mobility model a fleet member's config asks for."""
    if isinstance(cfg, TraceMobility):
        return TracePath(cfg._samples)
    if isinstance(cfg, WaypointMobility):
        return WaypointPath(start, cfg)
    if isinstance(cfg, RandomWaypointMobility):
        return RandomWaypoint(start, cfg, width_m, height_m, rng)
    return Static(*start)
