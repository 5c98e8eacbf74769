"""Python's cyclic garbage collector, held back while a simulation runs.

A run allocates millions of short-lived container objects (SimPy events, the heap's tuples,
generator frames), and almost all of them are freed by reference counting the moment they are
done. The collector does not know that: with its default threshold it starts a young-generation
pass every 700 allocations and walks every young object still alive, and now and then the whole
heap, including the scenario, the profiles and the world built before the run. On a compiled
100-robot run that was 8 % of the samples (``perf``, 60 simulated s).

``relaxed_collector()`` freezes what exists when the run starts (``gc.freeze``: it is never
walked again until the run ends) and makes passes rarer, then puts both back. The collector
still runs, so cyclic garbage made during the run is still freed. Results do not depend on
when it runs: a process that waits is reachable from SimPy's queue or from the line or job it
waits on, so the collector never closes a live generator (which would run its ``finally``),
and every golden is the same with it.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

RUN_THRESHOLD = (50_000, 20, 20)
"""Allocations between young passes, and passes between older ones, during a run (the
default is 700, 10, 10). With it a 100-robot run spent 1.2 % of its samples in the collector
(frozen setup included), against 8.1 % with the default."""


@contextmanager
def relaxed_collector() -> Iterator[None]:
    """Within the block, freeze the objects that exist and collect rarely; restore after."""
    before = gc.get_threshold()
    gc.freeze()
    gc.set_threshold(*RUN_THRESHOLD)
    try:
        yield
    finally:
        gc.set_threshold(*before)
        gc.unfreeze()
