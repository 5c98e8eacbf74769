"""The auction's rules (paper section IV-A, "Actions and auction mechanism"): bids, the
winner, and the offers one call for bids collects.

The winner is argmin of the bids clipped to [0, 400]; ties go to the host, then to the lowest
fleet index. What each bidder offers is the scenario's ``protocol.offer`` rule: its default
processor for the stage (``device``, the paper's rule) or the quicker of its processors at that
moment (``processor``). The kernel's bid window (``cohortsim.kernel.bid_window``) applies it
before any scheduler sees the bidders.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from cohortsim.protocol.observation import BidderView

if TYPE_CHECKING:
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import Route
    from cohortsim.protocol.request import StageRequest

OFFER_RULES = ("device", "processor")
"""Values of the scenario's ``protocol.offer``: the default processor, or the quicker one."""

BID_MIN = 0.0
BID_MAX = 400.0
BID_SCALE = (BID_MAX - BID_MIN) / 2
"""u = bid / BID_SCALE - 1 maps the bid range onto [-1, 1]: the actor's output and the envs'
default action space."""


def clip_bid(bid: float) -> float:
    """Clip a bid to [0, 400] (NaN counts as the worst bid)."""
    if bid != bid:  # NaN
        return BID_MAX
    return BID_MIN if bid < BID_MIN else BID_MAX if bid > BID_MAX else bid


def winner_index(bids: Sequence[float]) -> int:
    """argmin of the clipped bids; the first (the host, then fleet order) wins ties."""
    best, best_i = BID_MAX + 1.0, 0
    for i, b in enumerate(bids):
        c = clip_bid(b)
        if c < best:
            best, best_i = c, i
    return best_i


class Offers:
    """The bidders of one call for bids, in bidder order (the host first, then fleet order).

    Each entry is ``(device, placement, path, link)``: the device, the processor it offers
    (``protocol.offer`` already applied), the route from the stage's input to it, and its own
    radio link. The built-in auction bids straight from these; :meth:`views` builds the
    :class:`BidderView` objects that plugins and the RL policy see, once, on first use.
    """

    __slots__ = ("request", "channel_wait_s", "entries", "_views")

    def __init__(self, request: StageRequest, channel_wait_s: float) -> None:
        self.request = request
        self.channel_wait_s = channel_wait_s  # sensed channel occupancy; part of measured RTT
        self.entries: list[tuple[Device, Placement, Route, LinkState]] = []
        self._views: list[BidderView] | None = None

    def __len__(self) -> int:
        return len(self.entries)

    def views(self) -> list[BidderView]:
        """Each bidder's observation, in bidder order (built once)."""
        if self._views is None:
            req, busy = self.request, self.channel_wait_s
            self._views = [BidderView(d, req, p, route, link, busy) for d, p, route, link in self.entries]
        return self._views
