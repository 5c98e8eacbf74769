"""What ``render()`` shows: the last auction as text, or the fleet map as an image.

``"ansi"``: the clock, the stage and its host, each device's mask bit, bid and whether it won.
``"rgb_array"``: the fleet map of the run figures (``cohortsim.plots.fleet_map``), drawn from the
world's timeline so far, as an (H, W, 3) uint8 array.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

RENDER_MODES: tuple[str, ...] = ("ansi", "rgb_array")
RENDER_FPS = 10
"""The frame rate a video recorder (Gymnasium's ``RecordVideo``) plays ``rgb_array`` frames at. A
frame is one step, one auction, not a span of simulated time, so the rate is only for viewing."""


@dataclass
class LastAuction:
    """The auction that the last step resolved, as render() reports it."""

    time_s: float = 0.0
    stage: str = ""
    host: str = ""
    mask: dict[str, bool] = field(default_factory=dict)
    bids: dict[str, float] = field(default_factory=dict)
    winner: str = ""
    kept: bool = False

    @classmethod
    def of(cls, decision: Any, device_ids: list[str], bids: list[float], winner: int,  # noqa: ANN401
           kept: bool) -> LastAuction:
        """The auction of ``decision`` (an env Decision), given each bidder's bid in bidder order,
        the winner's index among the bidders and whether the host kept the stage."""
        by_slot = {b.device.index: bid for b, bid in zip(decision.bidders, bids, strict=True)}
        req = decision.request
        return cls(time_s=req.now, stage=req.stage, host=req.host.id,
                   mask={dev: i in by_slot for i, dev in enumerate(device_ids)},
                   bids={device_ids[i]: bid for i, bid in by_slot.items()},
                   winner=decision.bidders[winner].device.id, kept=kept)


def check_render_mode(mode: str | None) -> str | None:
    if mode is not None and mode not in RENDER_MODES:
        raise ValueError(f"render_mode={mode!r}: expected None or one of "
                         f"{', '.join(map(repr, RENDER_MODES))}")
    return mode


def render(mode: str | None, last: LastAuction | None, sim: Any) -> str | np.ndarray | None:  # noqa: ANN401
    """What an env's ``render()`` returns in ``mode`` (None without a mode or an episode)."""
    if mode is None or sim is None:
        return None
    if mode == "ansi":
        return ansi(last, sim.world.env.now, sim.decision is None)
    return rgb_array(sim.world)


def ansi(last: LastAuction | None, now_s: float, done: bool) -> str:
    """The last auction as a few lines of text."""
    if last is None:
        return f"t={now_s:8.3f} s  no auction resolved yet\n"
    how = "kept by its host" if last.kept else "lowest bid"
    lines = [f"t={last.time_s:8.3f} s  stage {last.stage} of {last.host}: won by {last.winner} ({how})"
             + ("  [episode over]" if done else "")]
    for dev, ok in last.mask.items():
        bid = last.bids.get(dev)
        mark = "*" if dev == last.winner else " "
        lines.append(f"  {mark} {dev:<14} {'available' if ok else 'masked   '}  "
                     + (f"bid {bid:7.2f}" if ok and bid is not None else ""))
    return "\n".join(lines) + "\n"


def rgb_array(world: Any) -> np.ndarray:  # noqa: ANN401 - a kernel World
    """The fleet map of ``world`` so far, as an RGB image."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from cohortsim.plots.fleet_map import fleet_map_figure  # matplotlib: rgb_array only

    sc = world.scenario
    net = sc.network
    summary = {
        "scenario": sc.name, "scheduler": "env", "events": list(world.events),
        "timeline": {"bin_s": sc.timeline_bin_s, "devices": _positions_now(world),
                     "area_m": [sc.area.width_m, sc.area.height_m],
                     "access_point_m": net.access_point_position_m if net.topology == "access_point" else None},
    }
    fig = fleet_map_figure(summary)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def _positions_now(world: Any) -> dict[str, dict[str, list[float]]]:  # noqa: ANN401
    """The world's device timeline with the current position appended, so the map is never empty.
    The current point repeats the last sampled RSSI: rendering asks the radio model nothing, so it
    cannot change the episode."""
    now = world.env.now
    out = {}
    for dev in world.devices:
        past = world.device_timeline.get(dev.id, {})
        x, y = dev.position(now)
        rssi = past.get("rssi_dbm") or [-200.0]
        out[dev.id] = {
            "t": [*past.get("t", []), now], "x_m": [*past.get("x_m", []), x],
            "y_m": [*past.get("y_m", []), y], "rssi_dbm": [*past.get("rssi_dbm", []), rssi[-1]],
            "up": [*past.get("up", []), dev.present and dev.alive],
        }
    return out
