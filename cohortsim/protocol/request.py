"""What a host announces when it calls for bids on one stage."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cohortsim.models.device import Device


@dataclass(slots=True)
class StageRequest:
    """One stage of one frame, up for auction.

    ``source`` is the device holding the stage's input (the host for camera inputs, the previous
    stage's executor otherwise): a winner other than ``source`` pays the transfer.
    """

    frame_id: int
    host: Device
    pipeline: str
    stage: str
    stage_index: int
    chain_length: int
    input_bytes: int
    output_bytes: int
    source: Device
    deadline_t: float
    """The frame's deadline as a clock time, s (arrival + latency budget)."""
    now: float

    @property
    def is_last(self) -> bool:
        return self.stage_index == self.chain_length - 1

    @property
    def slack_s(self) -> float:
        """Time left before the frame's deadline, s (negative once late)."""
        return self.deadline_t - self.now
