"""Telemetry: samples the paper's r and n vectors of every device at a fixed rate.

Sampling advances each device's exact integrals to the sample time (it changes no state), then
publishes the values: to the scheduler context (what peers broadcast, used by the GA), and to a
sink when the run writes telemetry.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from typing import TYPE_CHECKING

import simpy

if TYPE_CHECKING:
    from cohortsim.kernel.world import World

TELEMETRY_COLUMNS = ("t", "device", "present", "alive", "battery_horizon_s", "soc", "power_w",
                     "temp_c", "cpu", "gpu", "ram", "queue", "rssi_dbm", "rtt_ms", "x_m", "y_m",
                     "compute_energy_wh")


def sampler(world: World, interval_s: float,
            sink: Callable[[tuple], None] | None) -> Generator[simpy.Event, object, None]:
    env = world.env
    published = world.scheduler_ctx.telemetry
    while True:
        now = env.now
        for dev in world.devices:
            dev.advance(now)
            peer = world.nearest_host(dev, now)
            link = world.network.link_of(dev, peer, now)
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
            if sink is not None:
                sink((round(now, 6), dev.id, dev.present, dev.alive, *[row[k] for k in TELEMETRY_COLUMNS[4:16]],
                      dev.compute_j / 3600.0))
        yield env.timeout(interval_s)
