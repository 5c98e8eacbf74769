"""Streaming counters filled by the kernel while a world runs (no per-event lists).

Frame outcomes follow the definitions of docs/outputs.md: a frame succeeds when it
completes within its latency budget while its pipeline's trailing FPS (completions in the last
``fps_window_s``) meets the goal; dropped and failed frames are failures.
"""

from __future__ import annotations

from collections import deque

from cohortsim.kernel.sketch import QuantileSketch

EMPTY_BIN = (0, 0, 0.0, 0.0)
"""A timeline bin with no completion: [completions, successes, latency sum, latency max]."""


class PipelineStats:
    """Counters of one (host, pipeline)."""

    __slots__ = ("host", "name", "fps_goal", "window_s", "generated", "completed", "dropped",
                 "failed", "deadline_misses", "successes", "latency", "recent",
                 "stages_total", "stages_offloaded", "queue_wait_s", "service_s", "transfer_s",
                 "reauctions", "bin_s", "bins")

    def __init__(self, host: str, name: str, fps_goal: float, window_s: float,
                 bin_s: float) -> None:
        self.host, self.name, self.fps_goal, self.window_s = host, name, fps_goal, window_s
        self.bin_s = bin_s
        # timeline: per bin [completions, successes, latency sum, latency max] (fixed per bin_s)
        self.bins: list[list[float]] = []
        self.generated = self.completed = self.dropped = self.failed = 0
        self.deadline_misses = self.successes = 0
        self.latency = QuantileSketch()
        self.recent: deque[float] = deque()
        self.stages_total = self.stages_offloaded = self.reauctions = 0
        self.queue_wait_s = self.service_s = self.transfer_s = 0.0

    def trailing_fps(self, now: float) -> float:
        """Completions in (now - window, now] per second."""
        recent, edge = self.recent, now - self.window_s
        while recent and recent[0] <= edge:
            recent.popleft()
        # before a full window has passed, rate over the time there has been
        span = self.window_s if now >= self.window_s else max(now, 1e-9)
        return len(recent) / span

    def complete(self, now: float, latency_s: float, budget_s: float) -> bool:
        """Record a completed frame; returns whether it counts as a success."""
        self.completed += 1
        self.latency.add(latency_s)
        self.recent.append(now)
        on_time = latency_s <= budget_s
        if not on_time:
            self.deadline_misses += 1
        # a small epsilon keeps exact-rate periodic completions from failing on float rounding
        ok = on_time and self.trailing_fps(now) >= self.fps_goal - 1e-9
        if ok:
            self.successes += 1
        b = int(now / self.bin_s)
        bins = self.bins
        while len(bins) <= b:
            bins.append(list(EMPTY_BIN))
        row = bins[b]
        row[0] += 1
        row[1] += ok
        row[2] += latency_s
        if latency_s > row[3]:
            row[3] = latency_s
        return ok


class Collector:
    """All streaming counters of a run, plus network totals."""

    def __init__(self) -> None:
        self.pipelines: dict[tuple[str, str], PipelineStats] = {}
        self.bytes_moved = 0
        self.control_messages = 0
        self.stages_executed = 0
        self.auctions = 0

    def add_pipeline(self, host: str, name: str, fps_goal: float, window_s: float,
                     bin_s: float) -> PipelineStats:
        stats = PipelineStats(host, name, fps_goal, window_s, bin_s)
        self.pipelines[(host, name)] = stats
        return stats
