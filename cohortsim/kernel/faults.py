"""Faults and membership: scheduled fail/leave/join, random MTBF/MTTR, battery depletion.

A crash (``fail``) loses the work on the device: every frame with work there is interrupted and
re-auctioned by its host after the heartbeat timeout; the device's own hosted frames fail. A
``leave`` is graceful: the device stops bidding and departs once its queued work is done.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Protocol

import simpy

from cohortsim.core.rng import Streams
from cohortsim.kernel.frames import Cause
from cohortsim.kernel.holdings import Holdings
from cohortsim.models.device import Device


class World(Protocol):
    """What the fault processes use of ``cohortsim.World``."""

    env: simpy.Environment
    holdings: Holdings
    streams: Streams

    def log_membership(self, dev: Device, kind: str) -> None: ...

def crash(world: World, dev: Device, cause: str) -> None:
    """The device stops now; its work is lost. ``cause``: fail, random, battery."""
    if cause == "fail":
        dev.hold_down = True  # a scheduled crash keeps it down until a join, whatever repairs
    if not (dev.present and dev.alive):
        return
    now = world.env.now
    dev.failures += 1
    dev.set_state(now, alive=False, dead_battery=True if cause == "battery" else None)
    world.log_membership(dev, f"fail:{cause}")
    # in frame-id order: the order of interrupts decides the order of re-auctions
    for frame in world.holdings.hosted_by(dev):
        frame.interrupt(Cause.HOST_DOWN)
    for frame in world.holdings.working_on(dev):
        frame.interrupt(dev)


def join(world: World, dev: Device) -> None:
    """The device (re)enters the fleet, unless its battery is flat."""
    if dev.dead_battery or (dev.present and dev.alive and dev.accepting):
        return
    dev.hold_down = False
    dev.set_state(world.env.now, present=True, alive=True, accepting=True)
    world.log_membership(dev, "join")


def leave(world: World, dev: Device) -> Generator[simpy.Event, object, None]:
    """Graceful departure: stop bidding, finish queued and hosted work, then go."""
    if not dev.present:
        return
    dev.set_state(world.env.now, accepting=False)
    world.log_membership(dev, "leave")
    while world.holdings.holds_any(dev):  # work can come back between the event and the wake
        yield world.holdings.when_empty(dev, world.env.event())
    if not dev.accepting:  # a join during the drain cancels the departure
        dev.set_state(world.env.now, present=False)


def scheduled(world: World, at_s: float, kind: str, dev: Device) -> Generator[simpy.Event, object, None]:
    yield world.env.timeout(at_s)
    if kind == "fail":
        crash(world, dev, "fail")
    elif kind == "join":
        join(world, dev)
    else:
        yield from leave(world, dev)


def random_failures(world: World, dev: Device, mtbf_s: float, mttr_s: float,
                    index: int) -> Generator[simpy.Event, object, None]:
    """Alternating exponential up and repair times from the device's own fault stream."""
    rng = world.streams.py("faults", dev.id, str(index))
    env = world.env
    while True:
        yield env.timeout(rng.expovariate(1.0 / mtbf_s))
        was_up = dev.present and dev.alive
        crash(world, dev, "random")
        repair = rng.expovariate(1.0 / mttr_s)
        yield env.timeout(repair)
        if was_up and dev.present and not dev.alive and not dev.dead_battery and not dev.hold_down:
            dev.set_state(env.now, alive=True)
            world.log_membership(dev, "repair")


def battery_watchdog(world: World, dev: Device, tolerance_s: float = 1e-3) -> Generator[simpy.Event, object, None]:
    """Shut the device down when its battery reaches the cutoff SoC, within ``tolerance_s``
    before the exact crossing and never after it.

    The wait is usable_energy / max_power: no load can drain faster, so a wake never overshoots,
    and the waits shrink geometrically towards the crossing with no fixed tick and no hook on
    the hot path. The device is cut off once what is left would last at most ``tolerance_s`` at
    the power it draws now (drawing more, it would last less). Sizing that margin at the
    device's own draw, not its peak, is what keeps a low-draw, high-peak device from stopping
    early.
    """
    env = world.env
    bat = dev.battery
    while True:
        dev.advance(env.now)
        usable = bat.usable_j
        if not bat.mains and usable <= dev.power_w * tolerance_s:
            if dev.present and dev.alive:
                crash(world, dev, "battery")
            else:  # already down or not yet joined: it stays flat and cannot join
                dev.set_state(env.now, dead_battery=True)
            return
        wait = usable / dev.max_power_w
        # a device drawing nothing (absent) drains nothing until it joins: poll every
        # tolerance_s at most, rather than spin, while it sits within a peak-millisecond of empty
        yield env.timeout(wait if dev.power_w > 0.0 else max(wait, tolerance_s))
