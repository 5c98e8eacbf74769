"""A processor shared by time-slicing: egalitarian processor sharing, event-driven.

A time-sliced GPU (CUDA contexts of several ROS 2 nodes) or a set of CPU cores runs every
active job at once: with ``k`` jobs on ``c`` servers each progresses at ``min(1, c / k)`` of a
server, times an efficiency ``1 / (1 + loss (k - c))`` when there are more jobs than servers
(context switches cost something). A job of ``w`` seconds of work therefore takes ``w`` alone and
longer in company.

No time-slice ticks: all active jobs progress at one common rate, so the resource keeps a
*virtual time* ``V`` (the work each active job has received since ``V = 0``). A job that arrives
at virtual time ``V0`` with work ``w`` finishes when ``V`` reaches ``V0 + w``; a heap orders the
jobs by that target. Between arrivals and departures ``V`` grows linearly, so one pending SimPy
timeout (the next completion) is all the resource ever needs; each arrival or departure
advances ``V``, and replaces that timeout when the earliest finish moves (a new first job, or a
new rate; with servers to spare the rate stays 1 and the timeout stands). A job that gives up
(its device crashed) is marked and skipped when it reaches the top of the heap.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable

import simpy

_EPS = 1e-9
"""Virtual seconds of slack in 'finished': float sums of rates need not land exactly. A
nanosecond is far above the rounding of a virtual time of days (about 1e-11 s) and far below
any stage's work."""


def _resume_now(event: simpy.Event) -> None:
    """Succeed ``event`` and run its callbacks at once, as ``Environment.step`` runs them when
    it pops an event: the process waiting on a finished job resumes within the completion
    timer's own step, instead of one SimPy event later.

    That later event was a third of the callback model's events (3 of 10.9 a stage: one per
    phase). Nothing else can run between the timer and it at the same instant unless an
    unrelated event falls on the very same float time, so the order of everything else is
    kept: every golden (kernel, short, micro) is unchanged by this. It reaches into SimPy's
    ``Event`` (``_ok``, ``_value``, ``callbacks``, as ``succeed`` and ``step`` set them; SimPy is
    pinned). Safe here because ``SharedProcessor._fire`` runs as a timer's callback, outside
    any process."""
    event._ok = True
    event._value = None
    callbacks, event.callbacks = event.callbacks, None  # type: ignore[assignment]  # as SimPy marks it processed
    if callbacks:
        for callback in callbacks:
            callback(event)


class Job:
    """One job on a shared processor; ``done`` fires when its work is complete."""

    __slots__ = ("finish_v", "done", "active", "order")

    def __init__(self, finish_v: float, done: simpy.Event, order: int) -> None:
        self.finish_v = finish_v
        self.done = done
        self.active = True
        self.order = order

    def __lt__(self, other: Job) -> bool:  # the heap's order: earliest finish, then arrival
        a, b = self.finish_v, other.finish_v  # (finish_v, order) < (other's), without the tuples
        return a < b or (a == b and self.order < other.order)


class SharedProcessor:
    """``servers`` servers shared equally by every active job (processor sharing).

    ``on_change(now, active)`` is called after every change of the number of active jobs, so
    the owner can integrate power and utilisation over the segment that just ended first."""

    __slots__ = ("env", "servers", "loss", "active", "_v", "_t", "_heap", "_timer", "_timed",
                 "_timed_rate", "_count", "on_change")

    def __init__(self, env: simpy.Environment, servers: int, loss: float = 0.0,
                 on_change: Callable[[float, int], None] | None = None) -> None:
        if servers < 1:
            raise ValueError(f"servers must be >= 1 (got {servers})")
        if loss < 0:
            raise ValueError(f"loss must be >= 0 (got {loss})")
        self.env = env
        self.servers = servers
        self.loss = loss
        self.active = 0
        self._v = 0.0  # virtual time: the work every active job has received
        self._t = env.now  # when _v was last brought up to date
        self._heap: list[Job] = []
        self._timer: simpy.Event | None = None  # the one pending completion
        self._timed: Job | None = None  # the job that timer is for, at the rate it assumed
        self._timed_rate = 0.0
        self._count = itertools.count()
        self.on_change = on_change

    def rate(self, k: int) -> float:
        """Work per second each of ``k`` active jobs receives (written out, the same
        expression, in the hot methods below)."""
        c = self.servers
        if k <= c:
            return 1.0
        return c / k / (1.0 + self.loss * (k - c))

    def _catch_up(self) -> None:
        now = self.env.now
        k = self.active
        if k:
            c = self.servers  # rate(k), written out: with spare servers it is 1
            self._v += (now - self._t) * (1.0 if k <= c else c / k / (1.0 + self.loss * (k - c)))
        self._t = now

    def start(self, work_s: float) -> Job:
        """Add a job of ``work_s`` seconds of one server's work; wait on ``job.done``."""
        env = self.env
        now = env.now
        k = self.active
        if k:  # _catch_up, written out (a call per job start)
            c = self.servers
            self._v += (now - self._t) * (1.0 if k <= c else c / k / (1.0 + self.loss * (k - c)))
        self._t = now
        job = Job(self._v + work_s, env.event(), next(self._count))
        heapq.heappush(self._heap, job)
        self.active = k = k + 1
        if self.on_change is not None:
            self.on_change(now, k)
        self._reschedule()
        return job

    def cancel(self, job: Job) -> None:
        """Remove an unfinished job (its work is lost); the others speed up."""
        if not job.active:
            return
        self._catch_up()
        job.active = False
        self.active -= 1
        if self.on_change is not None:
            self.on_change(self.env.now, self.active)
        self._reschedule()

    def _reschedule(self) -> None:
        heap = self._heap
        while heap and not heap[0].active:
            heapq.heappop(heap)
        if not heap:
            self._timer = self._timed = None
            return
        first = heap[0]
        k, c = self.active, self.servers
        rate = 1.0 if k <= c else c / k / (1.0 + self.loss * (k - c))  # rate(k), written out
        if first is self._timed and rate == self._timed_rate:
            return  # same first job at the same rate (spare servers): the pending timer holds
        delay = (first.finish_v - self._v) / rate
        timer = self.env.timeout(delay if delay > 0.0 else 0.0)
        timer.callbacks.append(self._fire)
        self._timer = timer  # an older timer that still fires finds itself replaced
        self._timed, self._timed_rate = first, rate

    def _fire(self, timer: simpy.Event) -> None:
        if timer is not self._timer:
            return
        self._timer = self._timed = None
        now = self.env.now
        k = self.active
        if k:  # _catch_up, written out (a call per completion)
            c = self.servers
            self._v += (now - self._t) * (1.0 if k <= c else c / k / (1.0 + self.loss * (k - c)))
        self._t = now
        heap = self._heap
        done_v = self._v + _EPS
        finished = []
        while heap and (not heap[0].active or heap[0].finish_v <= done_v):
            job = heapq.heappop(heap)
            if job.active:
                job.active = False
                finished.append(job)
        if finished:
            self.active -= len(finished)
            if self.on_change is not None:
                self.on_change(now, self.active)
        self._reschedule()
        for job in finished:
            _resume_now(job.done)
