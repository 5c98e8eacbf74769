"""A conformance check for scheduler plugin authors.

``check_scheduler("mypkg.sched:MyScheduler")`` runs a short scenario twice and returns the
problems it found (an empty list means the plugin conforms):

- ``choose`` returns an int index into ``bidders`` (or a simpy.Event, for deferred decisions),
  and ``bids`` one bid per bidder;
- nothing it does raises (a failure is reported with the line of the plugin that raised);
- the run is deterministic under the seed (identical summaries, wall time aside);
- the scheduler draws from its own stream (``ctx.rng`` / ``ctx.np_rng``), not from the global
  ``random`` or ``numpy.random`` state;
- frames are conserved.
"""

from __future__ import annotations

import json
import random
from typing import Any

import numpy as np

from cohortsim.api import run
from cohortsim.kernel.world import ConservationError
from cohortsim.protocol.contract import Scheduler, defined_at
from cohortsim.protocol.registry import SchedulerError, make_scheduler


def _summary_doc(summary: Any) -> str:
    d = summary.to_dict()
    d.pop("wall_time_s", None)
    return json.dumps(d, sort_keys=True)


def check_scheduler(scheduler: str | type[Scheduler], scenario: str = "paper-3robots",
                    duration_s: float = 30.0, seed: int = 0, **options: Any) -> list[str]:
    """Problems found with a scheduler plugin (empty when it conforms)."""

    problems: list[str] = []

    def make() -> Scheduler:
        if isinstance(scheduler, type):
            return scheduler(**options)
        return make_scheduler(scheduler, **options)

    def guarded() -> Scheduler:
        inner = make()
        original = inner.choose
        if type(inner).choose is Scheduler.choose:  # bid-based: check the bids themselves
            own_bids = inner.bids

            def bids(request, bidders):  # noqa: ANN001, ANN202
                out = own_bids(request, bidders)
                if len(out) != len(bidders):
                    problems.append(f"bids() returned {len(out)} bids for {len(bidders)} bidders"
                                    f"{defined_at(type(inner).bids)}")
                    return [0.0] * len(bidders)
                return out

            inner.bids = bids  # type: ignore[method-assign]

        def choose(request, bidders):  # noqa: ANN001, ANN202
            pick = original(request, bidders)
            if type(pick) is int:
                if not 0 <= pick < len(bidders):
                    problems.append(f"choose() returned {pick} for {len(bidders)} bidders")
                    return 0
            elif not hasattr(pick, "callbacks"):
                problems.append(f"choose() returned {type(pick).__name__}, not an int index")
                return 0
            return pick

        inner.choose = choose  # type: ignore[method-assign]
        return inner

    # reading the global states is the point here: a conforming plugin leaves them untouched
    py_state, np_state = random.getstate(), np.random.get_state()  # noqa: NPY002
    try:
        first = run(scenario, guarded(), seed, duration_s=duration_s)
        second = run(scenario, guarded(), seed, duration_s=duration_s)
    except ConservationError as exc:
        return [*problems, f"frames not conserved: {exc}"]
    except SchedulerError as exc:
        return [*problems, f"the run stopped: {exc}"]
    if random.getstate() != py_state:
        problems.append("it drew from the global `random` module; use ctx.rng")
    if not _np_states_equal(np.random.get_state(), np_state):  # noqa: NPY002
        problems.append("it drew from the global numpy.random state; use ctx.np_rng")
    if _summary_doc(first) != _summary_doc(second):
        problems.append("two runs with the same seed differ: the scheduler is not deterministic")
    return sorted(set(problems))


def _np_states_equal(a: tuple, b: tuple) -> bool:
    return a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2:] == b[2:]
