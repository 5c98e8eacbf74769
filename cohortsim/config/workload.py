"""The perception workload: stage catalogue, tensor sizes and pipeline presets.

Sizes come from ``docs/calibration.md`` §4 (D = derived from tensor shapes):
a raw 640x480 rgb8 frame is 921,600 B; a SAM ViT-H image embedding 1x256x64x64 f32 is 4 MiB;
CLIP text tokens 77 x int64 are 616 B; a CLIP embedding (ViT-B/32, 512 f32) is 2 KiB;
a SAM mask at 640x480 u8 is 307,200 B.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

InputSource = Literal["host", "previous"]


@dataclass(frozen=True, slots=True)
class StageSpec:
    """Static facts about one stage.

    ``input_source`` says where the stage's input lives: ``host`` (the camera frame or prompt,
    always on the frame's host) or ``previous`` (the output of the previous stage, on whichever
    device ran it). Moving that input to the executor is the transfer the offload pays for.
    """

    name: str
    input_bytes: int
    input_source: InputSource
    output_bytes: int


FRAME_BYTES = 921_600  # 640 x 480 x 3 u8 (D)

STAGES: dict[str, StageSpec] = {
    s.name: s
    for s in (
        StageSpec("clip_text", 616, "host", 2_048),
        StageSpec("clip_vision", FRAME_BYTES, "host", 2_048),
        StageSpec("clip_classify", 4_096, "previous", 64),
        StageSpec("sam_detector", FRAME_BYTES, "host", 1_024),
        StageSpec("sam_encoder", FRAME_BYTES, "host", 4_194_304),
        StageSpec("sam_decoder", 4_194_304, "previous", 307_200),
        StageSpec("yolo", FRAME_BYTES, "host", 1_024),
    )
}
"""Every stage the simulator knows, in the fixed order used by the observation's one-hot."""

STAGE_INDEX: dict[str, int] = {name: i for i, name in enumerate(STAGES)}
