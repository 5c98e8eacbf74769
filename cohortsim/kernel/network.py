"""The shared Wi-Fi channel: link state between devices and transfers that contend for airtime.

Topology ``access_point``: every device talks to the AP; a device-to-device transfer crosses two
hops on the one channel (airtime on both links). ``ad_hoc``: devices talk directly.
A transfer holds the channel for RTT/2 (retries occupy the air) plus bytes / goodput; transfers
queue FIFO for the channel, so heavy offloading saturates it.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import NamedTuple

import simpy

from cohortsim.config.scenario import Network as NetworkConfig
from cohortsim.metrics.collector import Collector
from cohortsim.models.device import Device
from cohortsim.models.radio import DOWN, LinkState, RadioModel, ShadowingProcess
from cohortsim.rng import Streams


class Path(NamedTuple):
    """End-to-end route between two devices at one instant."""

    up: bool
    s_per_byte: float  # airtime per byte over all hops
    rtt_s: float
    rssi_dbm: float  # weakest hop


SAME = Path(True, 0.0, 0.0, 0.0)
NO_PATH = Path(False, math.inf, math.inf, -200.0)


class Network:
    """Link state, the shared channel, and transfers."""

    def __init__(self, env: simpy.Environment, cfg: NetworkConfig, streams: Streams,
                 collector: Collector) -> None:
        self.env = env
        self.cfg = cfg
        self.model = RadioModel(cfg)
        self.channels = [simpy.Resource(env, capacity=1) for _ in range(cfg.channels)]
        self.ap = cfg.topology == "access_point"
        self.ap_pos = tuple(cfg.access_point_position_m) if cfg.access_point_position_m else (0.0, 0.0)
        self.ap_eirp = cfg.access_point_tx_power_dbm
        self._streams = streams
        self._shadow: dict[tuple[str, ...], ShadowingProcess] = {}
        self._cache: dict[tuple[str, ...], tuple[float, LinkState]] = {}
        self.collector = collector
        self.overhead_s = cfg.per_message_overhead_s
        self._refresh = cfg.link_refresh_s
        self._queued_s = 0.0

    def _shadowing(self, key: tuple[str, ...]) -> ShadowingProcess:
        proc = self._shadow.get(key)
        if proc is None:
            proc = ShadowingProcess(self.cfg.shadowing, self._streams.py("shadowing", *key))
            self._shadow[key] = proc
        return proc

    def _tick(self, now: float) -> float:
        """The link-refresh grid point at or before now (link state is held between points)."""
        step = self._refresh
        return now if step <= 0.0 else math.floor(now / step) * step

    def ap_link(self, dev: Device, now: float) -> LinkState:
        """The device's link to the access point (the weaker of uplink and downlink)."""
        key = (dev.id,)
        now = self._tick(now)
        hit = self._cache.get(key)
        if hit is not None and hit[0] == now:
            return hit[1]
        x, y = dev.position(now)
        d = math.hypot(x - self.ap_pos[0], y - self.ap_pos[1])
        shadow = self._shadowing(key).at(now)
        eirp = min(dev.eirp_dbm, self.ap_eirp)
        state = self.model.state(self.model.rssi_dbm(eirp, dev.rx_gain_dbi, d, shadow))
        self._cache[key] = (now, state)
        return state

    def direct_link(self, a: Device, b: Device, now: float) -> LinkState:
        """The ad-hoc link between two devices (symmetric: the weaker transmitter sets it)."""
        key = (a.id, b.id) if a.id < b.id else (b.id, a.id)
        now = self._tick(now)
        hit = self._cache.get(key)
        if hit is not None and hit[0] == now:
            return hit[1]
        ax, ay = a.position(now)
        bx, by = b.position(now)
        shadow = self._shadowing(key).at(now)
        eirp = min(a.eirp_dbm, b.eirp_dbm)
        gain = min(a.rx_gain_dbi, b.rx_gain_dbi)
        state = self.model.state(self.model.rssi_dbm(eirp, gain, math.hypot(ax - bx, ay - by), shadow))
        self._cache[key] = (now, state)
        return state

    def link_of(self, dev: Device, peer: Device | None, now: float) -> LinkState:
        """The radio link a device reports in its n vector: to the AP, or to ``peer`` (ad hoc)."""
        if self.ap:
            return self.ap_link(dev, now)
        if peer is None or peer is dev:
            return DOWN
        return self.direct_link(dev, peer, now)

    def path(self, a: Device, b: Device, now: float) -> Path:
        """Route from a to b now."""
        if a is b:
            return SAME
        if self.ap:
            la, lb = self.ap_link(a, now), self.ap_link(b, now)
            if not (la.up and lb.up):
                return NO_PATH
            return Path(True, 8.0 / la.rate_bps + 8.0 / lb.rate_bps, la.rtt_s + lb.rtt_s,
                        min(la.rssi_dbm, lb.rssi_dbm))
        link = self.direct_link(a, b, now)
        if not link.up:
            return NO_PATH
        return Path(True, 8.0 / link.rate_bps, link.rtt_s, link.rssi_dbm)

    def transfer_time_s(self, path: Path, nbytes: int) -> float:
        """Uncontended time to move nbytes along a path: overhead + RTT/2 + bytes x airtime."""
        return self.overhead_s + 0.5 * path.rtt_s + nbytes * path.s_per_byte

    @property
    def channel_wait_s(self) -> float:
        """Airtime already queued or in progress, s (what a new transfer waits; with several
        channels, the average load per channel).

        Every radio senses it (carrier sense); it shows up in measured RTT, which is how bidders
        see a congested channel.
        """
        return self._queued_s / len(self.channels)

    def transfer(self, src: Device, dst: Device, nbytes: int) -> Generator[simpy.Event, object, bool]:
        """Move nbytes from src to dst over the shared channel; False if there is no route."""
        env = self.env
        path = self.path(src, dst, env.now)
        if not path.up:
            return False
        duration = self.transfer_time_s(path, nbytes)
        self._queued_s += duration
        channel = self.channels[src.index % len(self.channels)]
        try:
            with channel.request() as req:
                yield req
                now = env.now
                src.radio(now, 1, 0)
                dst.radio(now, 0, 1)
                try:
                    yield env.timeout(duration)
                finally:
                    now = env.now
                    src.radio(now, -1, 0)
                    dst.radio(now, 0, -1)
        finally:
            self._queued_s -= duration
        self.collector.bytes_moved += nbytes
        return True
