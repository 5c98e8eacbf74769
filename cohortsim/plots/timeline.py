"""FPS and latency over time per robot and pipeline, Baseline against another scheduler
(the paper's Fig. 6), with the FPS goals, the latency budget and the membership events drawn.

The goal and budget lines are labelled on the right-hand axis of each panel, outside the data,
each goal with its pipeline; the latency panels of every robot share one y-range, so columns
compare at a glance. Each event line is named by its device at its top. A long run is drawn in
merged bins (at most ``MAX_POINTS`` a line), so 70 minutes of 10 s bins are not a tangle."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.plots.events import legend_handles, mark_times, run_duration_s, time_axis
from cohortsim.plots.style import color, label

PIPE_STYLE = {"clip": "-", "sam": "--", "yolo": ":"}
MAX_POINTS = 120
"""Most points a line gets: longer runs merge whole groups of bins."""


def merged(fps: list[float], latency: list[float], k: int) -> tuple[np.ndarray, np.ndarray]:
    """FPS and mean latency over groups of ``k`` bins (the last group may be shorter): the FPS
    is the group's mean (the bins are equally wide), the latency the mean weighted by each
    bin's frames (nan where a group completed none)."""
    f = np.asarray(fps, dtype=float)
    if f.size == 0:
        return f, f.copy()
    lat = np.where(f > 0, np.asarray(latency, dtype=float), 0.0)  # a bin without frames has none
    starts = np.arange(0, f.size, k)
    frames = np.add.reduceat(f, starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        lat_k = np.where(frames > 0, np.add.reduceat(lat * f, starts) / frames, np.nan)
    return frames / np.diff(np.append(starts, f.size)), lat_k


def _goal_labels(pipelines: dict[str, Any]) -> tuple[list[float], list[str]]:
    """The FPS goals of a host's pipelines, each named by the pipelines that have it."""
    by_goal: dict[float, list[str]] = {}
    for name, p in pipelines.items():
        by_goal.setdefault(p["fps_goal"], []).append(name)
    goals = sorted(by_goal)
    return goals, [f"{', '.join(by_goal[g])} goal {g:g}" for g in goals]


def _label_lines(ax: Any, values: list[float], labels: list[str], colour: str) -> None:  # noqa: ANN401
    """Name reference lines on the panel's right-hand axis, outside the data."""
    sec = ax.secondary_yaxis("right")
    sec.set_yticks(values, labels=labels)
    sec.tick_params(labelsize=7, colors=colour, length=3)
    sec.spines["right"].set_visible(False)


def timeline_figure(data: dict[str, Any], base: str | None, other: str) -> Figure:
    scheds = [s for s in (base, other) if s is not None]
    first = data["results"][other][0]
    hosts = list(first["hosts"])
    scale_s, unit = time_axis(run_duration_s(first))
    bins = max((len(series["fps"]) for s in scheds
                for series in data["results"][s][0]["timeline"]["pipelines"][hosts[0]].values()), default=1)
    k = max(1, math.ceil(bins / MAX_POINTS))  # bins merged into one point
    fig = Figure(figsize=(4.4 * len(hosts) + 1.6, 7.0), layout="constrained")
    axes = fig.subplots(2, len(hosts), squeeze=False, sharex=True)
    executors = [d for d, e in first["devices"].items() if e["role"] == "executor"]
    shown: set[str] = set()
    top_latency = 0.0
    for col, host in enumerate(hosts):
        ax_f, ax_l = axes[0][col], axes[1][col]
        for j, s in enumerate(scheds):
            run = data["results"][s][0]
            bin_s = run["timeline"]["bin_s"]
            for name, series in run["timeline"]["pipelines"][host].items():
                fps, lat = merged(series["fps"], series["latency_mean_s"], k)
                t = (np.arange(len(fps)) + 0.5) * k * bin_s / scale_s
                style = PIPE_STYLE.get(name, "-.")
                ax_f.plot(t, fps, style, color=color(s, j), lw=1.2, label=f"{name} / {label(s)}")
                ax_l.plot(t, lat, style, color=color(s, j), lw=1.2)
                if np.isfinite(lat).any():
                    top_latency = max(top_latency, float(np.nanmax(lat)))
        goals, goal_labels = _goal_labels(first["hosts"][host]["pipelines"])
        for g in goals:
            ax_f.axhline(g, color="grey", lw=0.8, ls=(0, (4, 3)))
        _label_lines(ax_f, goals, goal_labels, "dimgrey")
        budget = max(p["latency_budget_s"] for p in first["hosts"][host]["pipelines"].values())
        top_latency = max(top_latency, budget)
        ax_l.axhline(budget, color="black", lw=0.8, ls=(0, (4, 3)))
        _label_lines(ax_l, [budget], [f"budget {budget:g} s"], "black")
        # what happened to this robot, and to the executors every robot may offload to
        mine = [e for e in first["events"] if e[1] == host or e[1] in executors]
        shown |= mark_times(ax_f, mine, scale_s, names=True)
        shown |= mark_times(ax_l, mine, scale_s)
        ax_f.set_title(host.capitalize())
        ax_f.set_ylim(0, 1.3 * max(goals))
        ax_l.set_xlabel(unit)
        if col == 0:
            ax_f.set_ylabel(f"achieved FPS (per {k * first['timeline']['bin_s']:g} s)")
            ax_l.set_ylabel("mean end-to-end latency (s)")
        for ax in (ax_f, ax_l):
            ax.grid(alpha=0.3)
    for col in range(len(hosts)):  # one latency range for every robot, with room above the budget
        axes[1][col].set_ylim(0, 1.12 * top_latency)
    handles, labels = axes[0][0].get_legend_handles_labels()
    events = legend_handles(shown)
    fig.legend(handles + events, labels + [h.get_label() for h in events], loc="outside lower center",
               ncol=min(6, len(handles) + len(events)), fontsize=8, title_fontsize=8,
               title="pipeline / scheduler" + (", events (each line named by its device)" if events else ""))
    fig.suptitle(f"{data['scenario']}: {' vs '.join(label(s) for s in scheds)} "
                 f"(seed {data['seeds'][0]}); solid CLIP, dashed SAM; dashed grey: FPS goal, "
                 "dashed black: latency budget")
    return fig
