"""The bid window (paper section IV-A): who answers a host's call for bids, and how long the
host waits.

Devices that are up, can run the stage, are reachable by radio and whose reply arrives within
the bid window form the availability mask m_t. The window applies the scenario's
``protocol.offer`` rule to each bidder before any scheduler sees it, so auction, GA, RL, the
dataset collector, the environments and third-party plugins all see the same offers.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from cohortsim.kernel.neighbours import NeighbourGrid
from cohortsim.protocol.auction import OFFER_RULES, Offers
from cohortsim.protocol.observation import quickest

if TYPE_CHECKING:
    from cohortsim.kernel.network import Network
    from cohortsim.models.device import Device
    from cohortsim.protocol.request import StageRequest


class BidWindow:
    """Collects the bidders of one stage and the time the host waits for them."""

    def __init__(self, network: Network, devices: Sequence[Device], window_s: float,
                 max_bidders: int | None, offer: str) -> None:
        if offer not in OFFER_RULES:
            raise ValueError(f"protocol.offer must be one of {', '.join(OFFER_RULES)} (got {offer!r})")
        self.network = network
        self.quickest = offer == "processor"
        self.devices = list(devices)
        self.window_s = window_s
        self.max_bidders = max_bidders
        # the neighbour table of the current link-refresh tick, built at the first tick (so
        # these starting values are never read: any non-tick sentinel would do)
        self._tick = -1.0
        self._grid: NeighbourGrid | None = None
        self._near: dict[int, list[Device]] = {}

    def _candidates(self, host: Device, now: float) -> list[Device]:
        """The whole fleet, or only the host's nearest ``max_bidders`` radio neighbours.

        Limiting the call to neighbours keeps the per-stage cost bounded as the fleet grows
        (the scaling benchmark's fleets use it). Neighbour lists follow the link-refresh grid:
        positions are read once per tick into a grid, and each host's list is built from it once
        per tick."""
        k = self.max_bidders
        if k is None or len(self.devices) <= k + 1:
            return self.devices
        tick = self.network.tick(now)
        if tick != self._tick:
            self._tick = tick
            self._grid = NeighbourGrid([(*d.position(tick), d) for d in self.devices], k)
            self._near = {}
        near = self._near.get(host.index)
        if near is None:
            assert self._grid is not None  # built at the tick's first call, just above
            near = self._grid.nearest(host, *host.position(tick), k)
            self._near[host.index] = near
        return near

    def call(self, request: StageRequest) -> tuple[Offers, float, int]:
        """The offers (host first, then fleet order), the wait until the window closes, and the
        control messages exchanged (call + bids + award)."""
        net = self.network
        host, src, now, stage = request.host, request.source, request.now, request.stage
        offers = Offers(request, net.channel_wait_s)
        quick = self.quickest
        ap_link = net.ap_link if net.ap else None  # link_of's answer through an access point
        host_place = host.placement[stage] if host.available else None
        if host_place is not None:
            host.advance(now)
            from_src = net.route(src, host, now)
            if from_src.up:
                if quick:
                    host_place = quickest(host, stage, host_place)[0]
                offers.entries.append((host, host_place, from_src, ap_link(host, now) if ap_link is not None
                                           else net.link_of(host, None, now)))
            else:
                host_place = None
        wait = 0.0
        missing = False
        window_s = self.window_s
        for dev in self._candidates(host, now):
            if dev is host or not (dev.present and dev.alive):
                continue
            place = dev.placement[stage]
            if place is None or not dev.accepting:
                continue  # it hears the call but cannot or will not bid: it stays silent
            dev.advance(now)  # its SoC, power and temperature as of now, not its last event
            to_host = net.route(host, dev, now)
            if not to_host.up or to_host.rtt_s > window_s:
                missing = True
                continue
            if to_host.rtt_s > wait:
                wait = to_host.rtt_s
            from_src = to_host if src is host else net.route(src, dev, now)
            if from_src.up:  # a bidder the input cannot reach is of no use this round
                if quick:
                    place = quickest(dev, stage, place)[0]
                offers.entries.append((dev, place, from_src, ap_link(dev, now) if ap_link is not None
                                           else net.link_of(dev, host, now)))
        # the host knows the membership; a silent member keeps it waiting for the whole window
        if missing:
            wait = window_s
        messages = 2 + max(0, len(offers.entries) - (1 if host_place is not None else 0))
        return offers, wait, messages
