"""Telemetry: samples the paper's r and n vectors of every device at a fixed rate.

Sampling advances each device's exact integrals to the sample time (it changes no state), then
publishes the values: to the scheduler context (what peers broadcast, used by the GA), and to a
sink when the run writes telemetry.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from typing import Protocol

import simpy

from cohortsim.config.scenario import Scenario
from cohortsim.kernel.network import Network
from cohortsim.models.device import Device
from cohortsim.protocol.contract import SchedulerContext


class World(Protocol):
    """What the samplers use of ``cohortsim.World``."""

    env: simpy.Environment
    scenario: Scenario
    devices: list[Device]
    network: Network
    scheduler_ctx: SchedulerContext
    device_timeline: dict[str, dict[str, list[float]]]
    channel_timeline: dict[str, list[float]]

    def log_membership(self, dev: Device, kind: str) -> None: ...

    def nearest_peer(self, dev: Device, now: float) -> Device | None: ...

TELEMETRY_COLUMNS = ("t", "device", "present", "alive", "battery_horizon_s", "soc", "power_w",
                     "temp_c", "cpu", "gpu", "ram", "queue", "rssi_dbm", "rtt_ms", "x_m", "y_m",
                     "compute_energy_wh", "total_energy_wh")
"""``compute_energy_wh`` and ``total_energy_wh`` are cumulative: compute energy, and all the
energy drawn (radio, platform and motion included), what a battery monitor integrates."""


def sampler(world: World, interval_s: float,
            sink: Callable[[tuple], None] | None) -> Generator[simpy.Event, object, None]:
    env = world.env
    published = world.scheduler_ctx.telemetry
    leave_after = world.scenario.faults.out_of_range_leave_s
    down_since: dict[str, float] = {}
    flagged: set[str] = set()
    while True:
        now = env.now
        for dev in world.devices:
            dev.advance(now)
            peer = world.nearest_peer(dev, now)
            link = world.network.link_of(dev, peer, now)
            _track_range(world, dev, link.up and dev.present, now, leave_after, down_since, flagged)
            x, y = dev.position(now)
            rtt_ms = 1000.0 * link.rtt_s if link.up else 1e4
            row = {
                "battery_horizon_s": dev.battery.horizon_s(dev.mean_power_w),
                "soc": dev.battery.soc, "power_w": dev.power_w, "temp_c": dev.thermal.temp_c,
                "cpu": dev.cpu_util, "gpu": dev.gpu_util, "ram": dev.ram_util,
                "queue": float(dev.queued), "rssi_dbm": link.rssi_dbm, "rtt_ms": rtt_ms,
                "x_m": x, "y_m": y,
            }
            published[dev.id] = row
            row["up"] = dev.present and dev.alive
            if sink is not None:
                sink((round(now, 6), dev.id, dev.present, dev.alive, *[row[k] for k in TELEMETRY_COLUMNS[4:16]],
                      dev.compute_j / 3600.0, dev.total_j / 3600.0))
        yield env.timeout(interval_s)


def _track_range(world: World, dev, up: bool, now: float, leave_after: float,  # noqa: ANN001
                 down_since: dict[str, float], flagged: set[str]) -> None:
    """Record radio leaves: a present device whose link stays down ``leave_after`` seconds.

    The protocol already masks an unreachable device out of every auction; this makes the
    departure and the return visible as events (``leave:out-of-range`` / ``join:in-range``).
    """
    if up or not dev.present:
        down_since.pop(dev.id, None)
        if up and dev.id in flagged:
            flagged.discard(dev.id)
            world.log_membership(dev, "join:in-range")
        return
    start = down_since.setdefault(dev.id, now)
    if dev.id not in flagged and now - start >= leave_after:
        flagged.add(dev.id)
        world.log_membership(dev, "leave:out-of-range")


def timeline_sampler(world: World, bin_s: float) -> Generator[simpy.Event, object, None]:
    """Coarse series for the summary's timelines and the fleet map, sampled at each bin edge:
    per device its state, and for the channel the cumulative integrals of ``channel_sample``."""
    env = world.env
    series = world.device_timeline
    for dev in world.devices:
        series[dev.id] = {k: [] for k in ("t", "soc", "compute_wh", "x_m", "y_m", "rssi_dbm", "up")}
    channel = world.channel_timeline
    channel.update({k: [] for k in ("t", "air_s", "queued_s2", "peak_s")})
    while True:
        now = env.now
        for key, value in zip(("air_s", "queued_s2", "peak_s"), world.network.channel_sample(now),
                              strict=True):
            channel[key].append(value)
        channel["t"].append(now)
        for dev in world.devices:
            dev.advance(now)
            s = series[dev.id]
            x, y = dev.position(now)
            link = world.network.link_of(dev, world.nearest_peer(dev, now), now)
            s["t"].append(round(now, 6))
            s["soc"].append(dev.battery.soc)
            s["compute_wh"].append(dev.compute_j / 3600.0)
            s["x_m"].append(x)
            s["y_m"].append(y)
            s["rssi_dbm"].append(link.rssi_dbm)
            s["up"].append(dev.present and dev.alive)
        yield env.timeout(bin_s)
