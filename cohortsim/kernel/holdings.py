"""Which frames each device holds: the one record of what a crash loses.

A frame's work sits on a device while the device sends its input, receives it, serves the
stage or returns the result. A crash interrupts exactly those frames (and fails the frames the
device hosts); a leaving device waits until it holds none. Outputs a device keeps between
stages are not holdings: their loss is found when the next stage looks for its input.
"""

from __future__ import annotations

from typing import Protocol

import simpy

from cohortsim.models.device import Device


class Frame(Protocol):
    """What Holdings reads of a ``cohortsim.kernel.frames.Frame``."""

    id: int
    host: Device
    on: tuple[Device, ...]

    def interrupt(self, cause: object) -> None: ...


def _frame_id(frame: Frame) -> int:
    return frame.id


class Holdings:
    """Per device: the frames whose work is on it, and the frames it hosts."""

    __slots__ = ("_work", "_hosted", "_emptied")

    def __init__(self, devices: int) -> None:
        self._work: list[set[Frame]] = [set() for _ in range(devices)]
        self._hosted: list[set[Frame]] = [set() for _ in range(devices)]
        # device index -> the events leaving devices wait on, fired when it holds nothing
        self._emptied: dict[int, list[simpy.Event]] = {}

    def occupy(self, frame: Frame, *devices: Device) -> None:
        """The frame's work now sits on exactly ``devices`` (none: between steps, or done)."""
        work = self._work
        left = frame.on
        for d in left:
            work[d.index].discard(frame)
        for d in devices:
            work[d.index].add(frame)
        frame.on = devices
        if self._emptied:  # only while a device drains; otherwise this costs one test
            for d in left:
                self._check_empty(d.index)

    def host(self, frame: Frame) -> None:
        self._hosted[frame.host.index].add(frame)

    def unhost(self, frame: Frame) -> None:
        self.occupy(frame)
        self._hosted[frame.host.index].discard(frame)
        if self._emptied:
            self._check_empty(frame.host.index)

    def when_empty(self, dev: Device, event: simpy.Event) -> simpy.Event:
        """``event``, succeeded once the device holds no frame (at once if it holds none now),
        as desmod's ``Queue.when_empty``: a leaving device waits on it instead of polling.
        The device may hold work again by the time its waiter resumes, so a waiter checks
        ``holds_any`` again."""
        if not self.holds_any(dev):
            return event.succeed()
        self._emptied.setdefault(dev.index, []).append(event)
        return event

    def _check_empty(self, index: int) -> None:
        if index in self._emptied and not self._work[index] and not self._hosted[index]:
            for event in self._emptied.pop(index):
                event.succeed()

    def hosted_by(self, dev: Device) -> list[Frame]:
        """The device's own frames in flight, in frame-id order."""
        return sorted(self._hosted[dev.index], key=_frame_id)

    def working_on(self, dev: Device) -> list[Frame]:
        """Frames whose work is on the device, in frame-id order.

        The order matters: the sets are keyed by object identity, whose iteration order follows
        memory layout, and the order of interrupts decides the order of re-auctions."""
        return sorted(self._work[dev.index], key=_frame_id)

    def holds_any(self, dev: Device) -> bool:
        """Whether any frame's work or any hosted frame is still on the device."""
        return bool(self._work[dev.index] or self._hosted[dev.index])
