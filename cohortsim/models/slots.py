"""A FIFO line in front of c identical servers (a GPU's or CPU's slots, a radio channel).

It replaces a ``simpy.Resource`` on the hot path with a counter and a deque. Service order and
timing are the Resource's: a free server is taken at once; otherwise the caller waits on an
event that fires when a server is handed to it, in arrival order. The hand-over happens at the
releaser's instant and wakes the waiter through the event queue, as SimPy's own grant does, so
whoever continues in the releasing callback sees the waiter still queued.

What it saves: no Request and Release events, no put/get queues, and no yield at all when a
server is free.
"""

from __future__ import annotations

from collections import deque

import simpy


class Slots:
    """``capacity`` servers and the FIFO line of callers waiting for one."""

    __slots__ = ("env", "capacity", "busy", "_line")

    def __init__(self, env: simpy.Environment, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1 (got {capacity})")
        self.env = env
        self.capacity = capacity
        self.busy = 0  # servers in use, including ones handed over whose taker has not woken
        self._line: deque[simpy.Event] = deque()

    def acquire(self) -> simpy.Event | None:
        """Take a server: None when one was free (it is now the caller's), otherwise an event
        to wait on. The caller must later ``release()``, or ``cancel(event)`` if it gives up."""
        if self.busy < self.capacity:
            self.busy += 1
            return None
        turn = self.env.event()
        self._line.append(turn)
        return turn

    def release(self) -> None:
        """Give a server back: straight to the first in line, if anyone waits."""
        if self._line:
            self._line.popleft().succeed()  # the server changes hands; busy stays the same
        else:
            self.busy -= 1

    def cancel(self, turn: simpy.Event) -> None:
        """A waiter gives up (it was interrupted). If its server was already handed over but it
        had not woken yet, the server passes on."""
        if turn.triggered:
            self.release()
        else:
            self._line.remove(turn)

    @property
    def waiting(self) -> int:
        """Callers in line."""
        return len(self._line)
