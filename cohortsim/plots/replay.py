"""An animated replay of a run (``cohortsim replay``): the fleet moving over the area, bin by
timeline bin, with the work flowing between devices and every event as it happens.

Each frame is one timeline bin of the summary. A device is drawn where it was, filled by its
link quality (grey without a link, with a red edge when down), and labelled with the stages it
ran in that bin, and "(down)" or "(absent)": absent before its first join, or after it left,
down after a crash or a battery cutoff. An arrow from a host to the device that ran its
stages carries the stages moved in the bin (thicker = more). An event is shown with its marker
from the bin it falls in, and named in the frame's caption. A colour bar and a legend say what
the colours, the arrows and the markers mean.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from cohortsim.core import atomic
from cohortsim.plots.events import STYLES, event_class, legend_handles
from cohortsim.plots.fleet_map import RSSI_CMAP, link_rssi


def flows(rows: Iterable[Mapping[str, Any]], bin_s: float) -> dict[int, Counter]:
    """Per timeline bin, stages run per (host, executor), by the bin of their end."""
    out: dict[int, Counter] = defaultdict(Counter)
    for r in rows:
        if r["outcome"] == "done":
            out[int(float(r["t_end"]) // bin_s)][(r["host"], r["executor"])] += 1
    return out


def absent_until(events: Iterable[tuple[float, str, str]], devices: Iterable[str]) -> dict[str, list[tuple[float, float]]]:
    """Per device, the intervals it is not in the fleet: from the start to its first join when
    its first membership event is a join (it starts outside), and from each leave (not a radio
    range leave) to the next join."""
    out: dict[str, list[tuple[float, float]]] = {d: [] for d in devices}
    start: dict[str, float | None] = {}
    for t, d, kind in events:
        if d not in out or kind in ("leave:out-of-range", "join:in-range"):
            continue
        if kind == "join":
            if d not in start:
                out[d].append((0.0, t))
            elif start[d] is not None:
                out[d].append((start[d], t))
            start[d] = None
        elif kind == "leave":
            start[d] = t
        else:
            start.setdefault(d, None)
    for d, t in start.items():
        if t is not None:
            out[d].append((t, float("inf")))
    return out


def _explain(fig: Figure, ax: Any, dots: Any, events: list[tuple[float, str, str]]) -> None:  # noqa: ANN401
    """The colour bar of the dots' RSSI and a legend of the arrows, the down edge and the event
    kinds of the run."""
    fig.colorbar(dots, ax=ax, label="RSSI of the device's link (dBm); grey = no link")
    legend = [Line2D([], [], color="#e6550d", lw=2, marker=">", markersize=6, label="stages moved, host to executor"),
              Line2D([], [], marker="o", ls="none", markerfacecolor="lightgrey", markeredgecolor="red",
                     markersize=8, label="down (red edge)")]
    fig.legend(handles=legend + legend_handles({event_class(k) for _, _, k in events}), loc="outside lower center",
               ncol=4, fontsize=7)


def replay_figure_frames(summary: Mapping[str, Any], rows: Iterable[Mapping[str, Any]],
                         max_frames: int = 150) -> tuple[Figure, Callable[[int], list[Any]], list[int]]:
    """The figure, the function that draws the frame starting at a bin, and the bins that start
    a frame (one per bin, thinned to at most ``max_frames`` by taking every k-th bin).

    The caller animates ``draw`` over ``frames`` (``write_replay`` does); an animation made and
    never rendered would only warn when it is collected."""
    tl = summary["timeline"]
    bin_s = tl["bin_s"]
    devs = tl["devices"]
    ids = list(devs)
    n_bins = min(len(d["t"]) for d in devs.values())
    step = max(1, -(-n_bins // max_frames))
    frames = list(range(0, n_bins, step))
    moved = flows(rows, bin_s)
    events = [(t, d, k) for t, d, k in summary["events"] if d in devs]
    w, h = tl.get("area_m") or (max(max(d["x_m"]) for d in devs.values()), max(max(d["y_m"]) for d in devs.values()))

    fig = Figure(figsize=(8, 6), layout="constrained")
    ax = fig.subplots()
    _draw_area(ax, tl, w, h)
    dots = ax.scatter(np.zeros(len(ids)), np.zeros(len(ids)), s=180, c=np.zeros(len(ids)), cmap=RSSI_CMAP,
                      vmin=-85, vmax=-35, edgecolor="black", zorder=4, plotnonfinite=True)
    _explain(fig, ax, dots, events)
    away = absent_until(events, ids)
    labels = [ax.text(0, 0, "", fontsize=8, zorder=6,
                      bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 1}) for _ in ids]
    lines: list[Any] = []
    marks: list[Any] = []
    caption = ax.set_title("")

    def draw(k: int) -> list[Any]:
        for artist in lines + marks:
            artist.remove()
        lines.clear()
        marks.clear()
        xy = np.array([[devs[d]["x_m"][k], devs[d]["y_m"][k]] for d in ids])
        dots.set_offsets(xy)
        dots.set_array(link_rssi([devs[d]["rssi_dbm"][k] for d in ids], [devs[d]["up"][k] for d in ids]))
        ran = _draw_flows(ax, lines, _moved_in(moved, k, step, n_bins), {d: xy[i] for i, d in enumerate(ids)}, step)
        t0, t1 = k * bin_s, min(k + step, n_bins) * bin_s
        states = ["" if devs[d]["up"][k] else " (absent)" if any(a <= t0 < b for a, b in away[d]) else " (down)"
                  for d in ids]
        dots.set_edgecolor([{"": "black", " (absent)": "lightgrey"}.get(st, "red") for st in states])
        for i, d in enumerate(ids):
            labels[i].set_position((xy[i][0] + 0.015 * w, xy[i][1] + 0.02 * h))
            labels[i].set_text(f"{d}{states[i]}\n{ran[d]} stages")
        marks.extend(_event_marks(ax, devs, events, t0, t1, bin_s, n_bins))
        caption.set_text(_caption(summary, events, t0, t1))
        return [dots, caption, *labels, *lines, *marks]

    return fig, draw, frames


def _draw_area(ax: Any, tl: Mapping[str, Any], w: float, h: float) -> None:  # noqa: ANN401
    """The area's limits, outline and grid, and the access point's star."""
    ax.set_xlim(-0.03 * w, 1.03 * w)
    ax.set_ylim(-0.03 * h, 1.03 * h)
    ax.set_aspect("equal" if max(w, h) / min(w, h) <= 3 else "auto")
    ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color="black", lw=0.8)
    if tl.get("access_point_m"):
        ax.scatter(*tl["access_point_m"], marker="*", s=200, color="black", zorder=2)  # as on the fleet map
    ax.grid(alpha=0.3)


def _moved_in(moved: Mapping[int, Counter], k: int, step: int, n_bins: int) -> Counter:
    """Stages run per (host, executor) in the frame's bins, from bin ``k`` on."""
    window = Counter()
    for b in range(k, min(k + step, n_bins)):
        window.update(moved.get(b, Counter()))
    return window


def _draw_flows(ax: Any, lines: list[Any], window: Counter, pos: Mapping[str, Any], step: int) -> Counter:  # noqa: ANN401
    """An arrow per host that moved stages to another device (onto ``lines``); stages run per executor."""
    ran = Counter()
    for (host, ex), n in window.items():
        ran[ex] += n
        if host != ex and host in pos and ex in pos:  # an arrow that stops at the dots' edges
            lines.append(ax.annotate("", xy=pos[ex], xytext=pos[host], zorder=3, arrowprops={
                "arrowstyle": "-|>", "color": "#e6550d", "alpha": 0.7, "shrinkA": 9, "shrinkB": 9,
                "lw": 0.5 + 3.5 * min(1.0, n / (20.0 * step)), "mutation_scale": 12}))
    return ran


def _event_marks(ax: Any, devs: Mapping[str, Any], events: list[tuple[float, str, str]], t0: float,  # noqa: ANN401
                 t1: float, bin_s: float, n_bins: int) -> list[Any]:
    """The marker of every event before the frame's end, where its device was; faded before the frame."""
    marks = []
    for t, dv, kind in events:
        if t < t1:
            st = STYLES[event_class(kind)]
            j = min(int(t // bin_s), n_bins - 1)
            marks.append(ax.scatter(devs[dv]["x_m"][j], devs[dv]["y_m"][j], marker=st.marker, color=st.color,
                                    s=70, zorder=5, alpha=1.0 if t0 <= t else 0.35))
    return marks


def _caption(summary: Mapping[str, Any], events: list[tuple[float, str, str]], t0: float, t1: float) -> str:
    """The frame's title: scenario, scheduler, its time span and the events within it."""
    now = [f"{dv} {kind}" for t, dv, kind in events if t0 <= t < t1]
    return (f"{summary['scenario']} / {summary['scheduler']}: t = {t0:.0f}-{t1:.0f} s"
            + (f"   {', '.join(now)}" if now else ""))


def write_replay(summary: Mapping[str, Any], rows: Iterable[Mapping[str, Any]], path: Path,
                 fps: int = 4, max_frames: int = 150) -> int:
    """Write the replay as an animated GIF; returns the number of frames."""
    fig, draw, frames = replay_figure_frames(summary, list(rows), max_frames)
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    atomic.write_with(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), dpi=80), suffix=".gif")
    return len(frames)
