"""The paper's Baseline: every stage runs on its own host; no auction traffic."""

from __future__ import annotations

from cohortsim.protocol.contract import Scheduler


class LocalScheduler(Scheduler):
    """Fully local execution (paper section VI, "Baseline")."""

    name = "local"
    uses_auction = False

    def choose(self, request, bidders) -> int:  # noqa: ANN001 - never called without an auction
        return 0
