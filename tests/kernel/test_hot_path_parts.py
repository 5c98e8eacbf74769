"""The hot path's parts against their plain definitions: the neighbour grid against a full scan,
the Slots line against FIFO service with c servers."""

from __future__ import annotations

import heapq
import random

import pytest
import simpy

from cohortsim.kernel.neighbours import NeighbourGrid
from cohortsim.models.slots import Slots


class _Dev:
    def __init__(self, index: int, up: bool) -> None:
        self.index, self.present, self.alive = index, True, up


def _scan(positions, host, hx, hy, k):  # noqa: ANN001, ANN202 - the definition
    up = [((x - hx) ** 2 + (y - hy) ** 2, d.index, d) for x, y, d in positions
          if d is not host and d.present and d.alive]
    return [t[2] for t in heapq.nsmallest(k, up, key=lambda t: (t[0], t[1]))]


@pytest.mark.source_only
@pytest.mark.parametrize("seed", range(6))
def test_the_grid_finds_exactly_the_nearest_k(seed):
    rng = random.Random(seed)
    n = rng.choice([8, 40, 150])
    devs = [_Dev(i, rng.random() > 0.2) for i in range(n)]
    # some devices share a spot (ties go to the lower index), some crowd one corner
    pts = [(rng.choice([5.0, rng.uniform(0, 300)]), rng.uniform(0, 80 if i % 3 else 300)) for i in range(n)]
    positions = [(x, y, d) for (x, y), d in zip(pts, devs, strict=True)]
    for k in (1, 6, 12):
        grid = NeighbourGrid(positions, k)
        for host in devs[:: max(1, n // 10)]:
            hx, hy = pts[host.index]
            assert grid.nearest(host, hx, hy, k) == _scan(positions, host, hx, hy, k)


@pytest.mark.source_only
@pytest.mark.parametrize("seed", range(4))
def test_the_grid_is_exact_in_a_dense_crowd_too(seed):
    """150 devices in 10 m x 10 m: cells well under a metre, where a stopping rule written in
    the wrong units (metres for squared metres) would stop before the true k-th neighbour."""
    rng = random.Random(100 + seed)
    devs = [_Dev(i, True) for i in range(150)]
    pts = [(rng.uniform(0, 10), rng.uniform(0, 10)) for _ in devs]
    positions = [(x, y, d) for (x, y), d in zip(pts, devs, strict=True)]
    for k in (3, 8, 20):
        grid = NeighbourGrid(positions, k)
        for host in devs[::7]:
            hx, hy = pts[host.index]
            assert grid.nearest(host, hx, hy, k) == _scan(positions, host, hx, hy, k)


@pytest.mark.source_only
@pytest.mark.parametrize("shape", ["row", "column", "point"])
def test_a_fleet_without_area_keeps_a_coarse_grid(shape):
    """Devices on one line (or one spot) have a bounding box of zero area. The grid must stay
    exact and coarse: cells sized from the spacing along the line, not millimetres."""
    rng = random.Random(7)
    devs = [_Dev(i, True) for i in range(60)]
    at = {"row": lambda: (rng.uniform(0, 500), 20.0), "column": lambda: (3.0, rng.uniform(0, 500)),
          "point": lambda: (8.0, 8.0)}[shape]
    positions = [(*at(), d) for d in devs]
    for k in (1, 5):
        grid = NeighbourGrid(positions, k)
        assert grid._rings <= 2 * len(devs)  # it was 500,000 with millimetre cells
        for host in devs[::9]:
            hx, hy = positions[host.index][:2]
            assert grid.nearest(host, hx, hy, k) == _scan(positions, host, hx, hy, k)


def test_slots_serve_fifo_with_c_servers_and_pass_on_a_cancelled_turn():
    env = simpy.Environment()
    line = Slots(env, 2)
    log: list[tuple[str, float]] = []

    def job(name: str, arrive: float, service: float, give_up: float | None = None):  # noqa: ANN202
        yield env.timeout(arrive)
        turn = line.acquire()
        if turn is not None:
            if give_up is not None:
                result = yield turn | env.timeout(give_up)
                if turn not in result:
                    line.cancel(turn)
                    log.append((name + " gave up", env.now))
                    return
            else:
                yield turn
        log.append((name, env.now))
        yield env.timeout(service)
        line.release()

    for args in [("a", 0, 4), ("b", 0, 6), ("c", 1, 1, 2.0), ("d", 2, 1), ("e", 2, 1)]:
        env.process(job(*args))
    env.run()
    # a and b take both servers; c gives up at t=3; in FIFO order d gets the first server
    # freed (a's, t=4) and e the next (d's, t=5, before b's at 6)
    assert log == [("a", 0), ("b", 0), ("c gave up", 3), ("d", 4), ("e", 5)]
    assert line.busy == 0 and line.waiting == 0
    with pytest.raises(ValueError, match="capacity"):
        Slots(env, 0)
