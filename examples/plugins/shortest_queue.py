"""Two scheduler plugins of the scheduler tutorial (docs/tutorials/03-your-own-scheduler.md).

``ShortestQueue`` sends each stage to the bidder with the fewest stages queued. It looks
reasonable and loses badly. On the bundled (callback) model a device's queue counts stages of
every module, about 7 on each robot of paper-3robots, so it cannot tell a full CLIP vision
line from an idle one and moves Husky's CLIP work onto its peers' full lines. On the stage
model (paper-3robots-stage) it loses to the channel instead: it ignores what moving the
stage's input costs, ships camera frames and tensors over the one shared Wi-Fi channel to
whoever is idle, and frames miss their deadline while they are on the air.

``QueueAndTransfer`` is the fix: it bids the time the stage would finish on each bidder, its
queue wait and service (``cost_on``) plus the time to move the input there (the bytes over
the route's airtime, and the round trip the bidder measures, which includes the airtime
already queued on the channel).

Run them from this folder (a module in the current folder is found)::

    cohortsim run paper-3robots -s shortest_queue:ShortestQueue --duration 300
    cohortsim compare paper-3robots --schedulers local,auction,shortest_queue:QueueAndTransfer
"""

from __future__ import annotations

from collections.abc import Sequence

import cohortsim as cs


class ShortestQueue(cs.Scheduler):
    """The bidder with the fewest stages queued wins (ties: the host first)."""

    def bids(self, request: cs.StageRequest, bidders: Sequence[cs.BidderView]) -> list[float]:
        return [float(b.queue) for b in bidders]


class QueueAndTransfer(cs.Scheduler):
    """The bidder that would finish the stage first wins: wait + service + moving the input."""

    def bids(self, request: cs.StageRequest, bidders: Sequence[cs.BidderView]) -> list[float]:
        out = []
        for b in bidders:
            finish_s = b.cost_on(b.placement)  # queue wait + service on the processor it offers
            if b.moves_input:
                finish_s += request.input_bytes * b.route.s_per_byte + b.rtt_ms / 1000.0
            out.append(100.0 * finish_s)  # bids are in points of 10 ms, like the auction's
        return out
