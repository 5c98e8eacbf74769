"""A hand-made what-if scheduler: the fleet takes turns at carrying the CLIP vision overflow.

``TimeSharing`` runs every stage on its host (the local Baseline), except one stage
(``stage``, CLIP vision by default): every ``period_s`` one host becomes the turn's *sink*, in
the fleet's order, and each other host sends it a share (``share``) of that stage's frames:
drawn at random; with ``every=k``, every k-th frame by frame id; or, with ``max_queue=q``,
every frame while the sink's device queue (the ``queue`` field of its observation) is at most
q. The last two draw nothing, as a deployed policy's argmin decides, and the last reads only
the clock and the paper's observation. With ``follow_input``, every other stage runs where its
input is (so CLIP classify stays on the sink that ran CLIP vision), not on its host: the same
success, and a rule that a policy bidding from each device's own observation can learn.
``bids`` give the same winner as ``choose``, for ``cohortsim collect`` (``make
policy-turn-taking`` starts ``policies/turn-taking`` from them).

Why it helps on paper-3robots. A frame succeeds only while its pipeline's trailing FPS meets
the goal (4 FPS for CLIP). Each robot's CLIP vision line passes about 3.5 frames a second, so
running alone, or spreading the load evenly as the auction does, every robot sits a little
below its goal and few CLIP frames count. Moving a tenth of two robots' CLIP vision frames onto
the third lifts those two over the goal for the turn, while the sink, far under it, loses
little it had. Rotating the sink every 30 s shares the gain out. The scheduler reads no
telemetry, only the clock and who asked; it is not what the paper's RL does, but it shows how
much a policy that coordinates over time could win here, and what a policy with no clock or
memory in its observation cannot express (docs/paper.md, "Taking turns").

Run it from this folder (a module in the current folder is found)::

    cohortsim compare paper-3robots --schedulers local,auction,time_sharing:TimeSharing
    cohortsim run paper-3robots -s time_sharing:TimeSharing -o period_s=60
    cohortsim run paper-3robots -s time_sharing:TimeSharing -o every=7
    cohortsim run paper-3robots -s time_sharing:TimeSharing -o max_queue=8
    cohortsim collect paper-3robots --scheduler time_sharing:TimeSharing -o max_queue=8 -o follow_input=true
"""

from __future__ import annotations

from collections.abc import Sequence

import cohortsim as cs


class TimeSharing(cs.Scheduler):
    """Local execution, with one stage's overflow carried by each host in turn."""

    def __init__(self, period_s: float = 30.0, share: float = 0.1, stage: str = "clip_vision",
                 every: int | None = None, max_queue: float | None = None,
                 follow_input: bool = False) -> None:
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"share must be in [0, 1], got {share}")
        if every is not None and (isinstance(every, bool) or int(every) != every or every < 1):
            raise ValueError(f"every must be a whole number >= 1, got {every}")
        if every is not None and max_queue is not None:
            raise ValueError("every and max_queue are two share rules: give one")
        super().__init__()
        self.period_s, self.share, self.stage = float(period_s), float(share), stage
        self.every = None if every is None else int(every)
        self.max_queue = None if max_queue is None else float(max_queue)
        self.follow_input = bool(follow_input)

    def start(self, ctx: cs.SchedulerContext) -> None:
        self.rng, self.now = ctx.rng, ctx.now
        self.hosts = [d.id for d in ctx.fleet if d.role == "host"]

    def sink(self, t: float) -> str:
        """The host that carries the overflow at time t."""
        return self.hosts[int(t // self.period_s) % len(self.hosts)]

    def choose(self, request: cs.StageRequest, bidders: Sequence[cs.BidderView]) -> int:
        if request.stage != self.stage:
            if self.follow_input:  # where its input is: a shared stage's output stays put
                return next((i for i, b in enumerate(bidders) if not b.moves_input), 0)
            return 0  # the host is the first bidder whenever it can run the stage
        sink = self.sink(self.now())
        if request.host.id == sink:
            return 0
        ids = [b.device.id for b in bidders]
        if self.max_queue is not None:
            i = ids.index(sink) if sink in ids else 0
            return i if bidders[i].queue <= self.max_queue else 0
        if self.every is not None:
            if request.frame_id % self.every:
                return 0
        elif self.rng.random() >= self.share:
            return 0
        return ids.index(sink) if sink in ids else 0  # the sink out of reach: keep it local

    def bids(self, request: cs.StageRequest, bidders: Sequence[cs.BidderView]) -> list[float]:
        """``choose``'s choice as bids (the lowest wins), so that ``cohortsim collect --scheduler
        time_sharing:TimeSharing`` logs the decisions as a dataset that behaviour cloning can
        learn from (docs/rl-training.md): 0 for the chosen bidder, 200 (the middle of the 0-400
        range, far enough for behaviour cloning's softmin to tell them apart) for the rest.

        Under ``max_queue`` the shared stage's bids read only what each bidder's own
        observation holds, the clock and who asks, as a policy's per-bidder bid must: the host
        bids 100, the turn's sink 0 while its queue is at most ``max_queue`` (else 200), the
        rest 200. The winner is the same."""
        if self.max_queue is not None and request.stage == self.stage:
            sink = self.sink(self.now())
            return [self._own_bid(request, b, sink) for b in bidders]
        chosen = self.choose(request, bidders)
        return [0.0 if i == chosen else 200.0 for i in range(len(bidders))]

    def _own_bid(self, request: cs.StageRequest, bidder: cs.BidderView, sink: str) -> float:
        """A bidder's bid for the shared stage under ``max_queue``, from its own state."""
        me = bidder.device.id
        if me == request.host.id:
            return 0.0 if me == sink else 100.0
        if me == sink and bidder.queue <= self.max_queue:
            return 0.0
        return 200.0
