"""The k nearest radio neighbours of a host, from a uniform grid of device positions.

A call for bids in a large fleet goes to the host's ``network.max_bidders`` nearest devices
(that are present and up). Scanning the whole fleet for every host costs O(N) per call; the
grid looks only at the cells around the host, ring by ring, and stops as soon as no device in
an unvisited ring can be nearer than the k-th found. The answer is exactly the full scan's:
nearest first by squared distance, ties to the lower fleet index.

The cell size, the ring count and the stopping test size the search: changing them changes how
much is scanned, never the answer, which tests/kernel checks against a full scan (the mutants
that survive there are listed, with this reason, in docs/mutation-survivors.md).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cohortsim.models.device import Device


class NeighbourGrid:
    """Device positions at one instant, bucketed into square cells."""

    __slots__ = ("_cell", "_cells", "_rings")

    def __init__(self, positions: Sequence[tuple[float, float, Device]], k: int) -> None:
        xs = [p[0] for p in positions]
        ys = [p[1] for p in positions]
        span_x, span_y = max(xs) - min(xs), max(ys) - min(ys)
        # half the expected distance to the k-th neighbour in a uniform fleet: the search then
        # usually stops after ring 2, having looked at about 25 cells of under one device each
        # a fleet on a line has no area: its thin side is given the long side's spacing, or
        # the cells would shrink to millimetres and the rings to be scanned grow past millions
        thin = max(span_x, span_y) / math.sqrt(len(positions))
        area = max(max(span_x, thin) * max(span_y, thin), 1e-6)
        self._cell = max(0.5 * math.sqrt(area * k / (math.pi * len(positions))), 1e-3)
        self._cells: dict[tuple[int, int], list[tuple[float, float, Device]]] = {}
        for p in positions:
            self._cells.setdefault(self._key(p[0], p[1]), []).append(p)
        # beyond this many rings every cell has been seen
        self._rings = int(max(span_x, span_y) / self._cell) + 2

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return math.floor(x / self._cell), math.floor(y / self._cell)

    def nearest(self, host: Device, hx: float, hy: float, k: int) -> list[Device]:
        """The k nearest present, up devices other than ``host``, nearest first."""
        cx, cy = self._key(hx, hy)
        cells = self._cells
        found: list[tuple[float, int, Device]] = []
        for r in range(self._rings + 1):
            for dx, dy in _ring(r):
                for x, y, d in cells.get((cx + dx, cy + dy), ()):
                    if d is not host and d.present and d.alive:
                        found.append(((x - hx) ** 2 + (y - hy) ** 2, d.index, d))
            # anything in ring r + 1 or beyond is at least r cells away from the host
            if len(found) >= k:
                found.sort()  # by squared distance, then fleet index: no two devices tie
                if found[k - 1][0] < (r * self._cell) ** 2:
                    break
        found.sort()
        return [t[2] for t in found[:k]]


@functools.cache
def _ring(r: int) -> tuple[tuple[int, int], ...]:
    """Cell offsets at Chebyshev distance exactly r."""
    if r == 0:
        return ((0, 0),)
    edge = range(-r, r + 1)
    return (tuple((i, r) for i in edge) + tuple((i, -r) for i in edge)
            + tuple((r, j) for j in edge[1:-1]) + tuple((-r, j) for j in edge[1:-1]))
