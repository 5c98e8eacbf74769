"""The shared Wi-Fi channel: link state between devices and transfers that contend for airtime.

Topology ``access_point``: every device talks to the AP; a device-to-device transfer crosses two
hops on the one channel (airtime on both links). ``ad_hoc``: devices talk directly.
A transfer holds the channel for RTT/2 (retries occupy the air) plus bytes / goodput; transfers
queue FIFO for the channel, so heavy offloading saturates it.

Link state is held on the link-refresh grid (``network.link_refresh_s``), like a driver's rate
control. It lives in a table per grid tick: each link and each route is computed the first time
it is asked for in a tick, and every later question in that tick is a dictionary read. The
table is dropped when the clock crosses into the next tick.

For the channel figure it keeps two exact integrals over time, updated only when they change:
transfers on air (channel-seconds of airtime) and queued airtime (what bidders sense), plus the
peak queued airtime since the last sample.
"""

from __future__ import annotations

import math
from collections.abc import Generator

import simpy

from cohortsim.config.scenario import Network as NetworkConfig
from cohortsim.core.rng import Streams
from cohortsim.kernel.counters import Collector
from cohortsim.models.device import Device
from cohortsim.models.radio import DOWN, LinkState, RadioModel, ShadowingProcess
from cohortsim.models.route import SAME, Route, direct, via_access_point
from cohortsim.models.slots import Slots


class Network:
    """Link state, the shared channel, and transfers."""

    def __init__(self, env: simpy.Environment, cfg: NetworkConfig, streams: Streams,
                 collector: Collector) -> None:
        self.env = env
        self.cfg = cfg
        self.model = RadioModel(cfg)
        self.channels = [Slots(env, 1) for _ in range(cfg.channels)]
        self.ap = cfg.topology == "access_point"
        # no position only in ad-hoc Wi-Fi, where nothing links to an access point
        self.ap_pos = tuple(cfg.access_point_position_m or (0.0, 0.0))
        self.ap_eirp = cfg.access_point_tx_power_dbm
        self._streams = streams
        self._shadow: dict[tuple[str, ...], ShadowingProcess] = {}
        self.collector = collector
        self.overhead_s = cfg.per_message_overhead_s
        self._refresh = cfg.link_refresh_s
        self._queued_s = 0.0
        # the channel's integrals (see channel_sample): since = their last update
        self._since = 0.0
        self._on_air = 0
        self._air_int = 0.0
        self._queued_int = 0.0
        self._queued_peak = 0.0
        # the table of the current tick: AP links by device index, direct links and routes by
        # index pair. _asked is the last clock reading, so one instant computes its tick once.
        # The first reading starts the first table, so these starting values are never read.
        self._asked = -1.0
        self._tick = -1.0
        self._ap_links: dict[int, LinkState] = {}
        self._links: dict[tuple[int, int], LinkState] = {}
        self._routes: dict[tuple[int, int], Route] = {}

    def _shadowing(self, key: tuple[str, ...]) -> ShadowingProcess:
        proc = self._shadow.get(key)
        if proc is None:
            proc = ShadowingProcess(self.cfg.shadowing, self._streams.py("shadowing", *key))
            self._shadow[key] = proc
        return proc

    def tick(self, now: float) -> float:
        """The link-refresh tick of ``now``: ``k * step`` with ``k = floor(now / step)`` (or now
        itself when the step is 0). Links, routes and the bid window's neighbour lists all read
        positions at this one time, so they always agree. A new tick starts new tables."""
        if now == self._asked:
            return self._tick
        self._asked = now
        step = self._refresh
        tick = now if step <= 0.0 else math.floor(now / step) * step
        if tick != self._tick:
            self._tick = tick
            self._ap_links = {}
            self._links = {}
            self._routes = {}
        return tick

    def ap_link(self, dev: Device, now: float) -> LinkState:
        """The device's link to the access point (the weaker of uplink and downlink)."""
        if now != self._asked:  # tick(now) is known when the clock has not moved
            self.tick(now)
        state = self._ap_links.get(dev.index)
        if state is None:
            tick = self._tick
            x, y = dev.position(tick)
            d = math.hypot(x - self.ap_pos[0], y - self.ap_pos[1])
            shadow = self._shadowing((dev.id,)).at(tick)
            state = self.model.ap_link(dev.eirp_dbm, dev.rx_gain_dbi, self.ap_eirp, d, shadow)
            self._ap_links[dev.index] = state
        return state

    def direct_link(self, a: Device, b: Device, now: float) -> LinkState:
        """The ad-hoc link between two devices (symmetric: the weaker transmitter sets it)."""
        tick = self.tick(now)
        if a.id > b.id:
            a, b = b, a
        key = (a.index, b.index)
        state = self._links.get(key)
        if state is None:
            ax, ay = a.position(tick)
            bx, by = b.position(tick)
            shadow = self._shadowing((a.id, b.id)).at(tick)
            state = self.model.peer_link(a.eirp_dbm, a.rx_gain_dbi, b.eirp_dbm, b.rx_gain_dbi,
                                         math.hypot(ax - bx, ay - by), shadow)
            self._links[key] = state
        return state

    def link_of(self, dev: Device, peer: Device | None, now: float) -> LinkState:
        """The radio link a device reports in its n vector: to the AP, or to ``peer`` (ad hoc)."""
        if self.ap:
            return self.ap_link(dev, now)
        if peer is None or peer is dev:
            return DOWN
        return self.direct_link(dev, peer, now)

    def route(self, a: Device, b: Device, now: float) -> Route:
        """Route from a to b now (the same both ways)."""
        if a is b:
            return SAME
        if now != self._asked:  # tick(now) is known when the clock has not moved
            self.tick(now)
        key = (a.index, b.index) if a.index < b.index else (b.index, a.index)
        route = self._routes.get(key)
        if route is None:
            route = self._route(a, b, now)
            self._routes[key] = route
        return route

    def _route(self, a: Device, b: Device, now: float) -> Route:
        if self.ap:
            return via_access_point(self.ap_link(a, now), self.ap_link(b, now))
        return direct(self.direct_link(a, b, now))

    def transfer_time_s(self, route: Route, nbytes: int) -> float:
        """Uncontended time to move nbytes along a route: overhead + RTT/2 + bytes x airtime."""
        return self.overhead_s + 0.5 * route.rtt_s + nbytes * route.s_per_byte

    @property
    def channel_wait_s(self) -> float:
        """Airtime already queued or in progress, s (what a new transfer waits; with several
        channels, the average load per channel).

        Every radio senses it (carrier sense); it shows up in measured RTT, which is how bidders
        see a congested channel.
        """
        return self._queued_s / len(self.channels)

    def _account(self, now: float) -> None:
        """Carry the channel's integrals up to now (before airtime or queue change)."""
        dt = now - self._since
        if dt > 0.0:
            self._air_int += self._on_air * dt
            self._queued_int += self._queued_s * dt
            self._since = now

    def channel_totals(self, now: float) -> tuple[float, float, float]:
        """Cumulative channel-seconds on air, cumulative queued-airtime integral (s x s), and
        the peak queued airtime since the last ``channel_sample``.

        Differences of the first two between samples give a bin's utilisation and mean sensed
        load. All three are summed over the channels (divide by their number)."""
        self._account(now)
        return self._air_int, self._queued_int, self._queued_peak

    def channel_sample(self, now: float) -> tuple[float, float, float]:
        """``channel_totals``, then the next peak starts from the airtime queued now."""
        totals = self.channel_totals(now)
        self._queued_peak = self._queued_s
        return totals

    def transfer(self, src: Device, dst: Device, nbytes: int) -> Generator[simpy.Event, object, bool]:
        """Move nbytes from src to dst over the shared channel; False if there is no route."""
        env = self.env
        route = self.route(src, dst, env.now)
        if not route.up:
            return False
        duration = self.transfer_time_s(route, nbytes)
        self._account(env.now)
        self._queued_s += duration
        if self._queued_s > self._queued_peak:
            self._queued_peak = self._queued_s
        channel = self.channels[src.index % len(self.channels)]
        turn = channel.acquire()
        on_air = False
        try:
            if turn is not None:
                yield turn
            now = env.now
            src.radio(now, 1, 0)
            dst.radio(now, 0, 1)
            self._account(now)
            self._on_air += 1
            on_air = True
            yield env.timeout(duration)
        finally:
            now = env.now
            self._account(now)
            if on_air:
                self._on_air -= 1
                src.radio(now, -1, 0)
                dst.radio(now, 0, -1)
            if on_air or turn is None:
                channel.release()
            else:
                channel.cancel(turn)
            self._queued_s -= duration
        self.collector.bytes_moved += nbytes
        return True
