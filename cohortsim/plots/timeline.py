"""FPS and latency over time per robot and pipeline, Baseline against another scheduler
(the paper's Fig. 6), with the FPS goals, the latency budget and the membership events drawn.

The goal and budget lines are labelled on the right-hand axis of each panel, outside the data;
the latency panels of every robot share one y-range, so columns compare at a glance. Each event
line is named by its device at its top."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.plots.events import legend_handles, mark_times, run_duration_s, time_axis
from cohortsim.plots.style import color, label

PIPE_STYLE = {"clip": "-", "sam": "--", "yolo": ":"}


def _label_lines(ax: Any, values: list[float], text: str, colour: str) -> None:  # noqa: ANN401
    """Name reference lines on the panel's right-hand axis, outside the data."""
    sec = ax.secondary_yaxis("right")
    sec.set_yticks(values, labels=[text.format(v) for v in values])
    sec.tick_params(labelsize=7, colors=colour, length=3)
    sec.spines["right"].set_visible(False)


def timeline_figure(data: dict[str, Any], base: str | None, other: str) -> Figure:
    scheds = [s for s in (base, other) if s is not None]
    first = data["results"][other][0]
    hosts = list(first["hosts"])
    scale_s, unit = time_axis(run_duration_s(first))
    fig = Figure(figsize=(4.4 * len(hosts) + 1.6, 6.5), layout="constrained")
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
                t = (np.arange(len(series["fps"])) + 0.5) * bin_s / scale_s
                style = PIPE_STYLE.get(name, "-.")
                ax_f.plot(t, series["fps"], style, color=color(s, j), lw=1.2, label=f"{name} / {label(s)}")
                lat = np.where(np.array(series["fps"]) > 0, series["latency_mean_s"], np.nan)
                ax_l.plot(t, lat, style, color=color(s, j), lw=1.2)
                if np.isfinite(lat).any():
                    top_latency = max(top_latency, float(np.nanmax(lat)))
        goals = sorted({p["fps_goal"] for p in first["hosts"][host]["pipelines"].values()})
        for g in goals:
            ax_f.axhline(g, color="grey", lw=0.8, ls=(0, (4, 3)))
        _label_lines(ax_f, goals, "goal {:g}", "dimgrey")
        budget = max(p["latency_budget_s"] for p in first["hosts"][host]["pipelines"].values())
        top_latency = max(top_latency, budget)
        ax_l.axhline(budget, color="black", lw=0.8, ls=(0, (4, 3)))
        _label_lines(ax_l, [budget], "budget {:g} s", "black")
        # what happened to this robot, and to the executors every robot may offload to
        mine = [e for e in first["events"] if e[1] == host or e[1] in executors]
        shown |= mark_times(ax_f, mine, scale_s, names=True)
        shown |= mark_times(ax_l, mine, scale_s)
        ax_f.set_title(host.capitalize())
        ax_f.set_ylim(0, 1.3 * max(goals))
        ax_l.set_xlabel(unit)
        if col == 0:
            ax_f.set_ylabel(f"achieved FPS (per {first['timeline']['bin_s']:g} s bin)")
            ax_l.set_ylabel("mean end-to-end latency (s)")
        for ax in (ax_f, ax_l):
            ax.grid(alpha=0.3)
    for col in range(len(hosts)):  # one latency range for every robot, with room above the budget
        axes[1][col].set_ylim(0, 1.12 * top_latency)
    handles, labels = axes[0][0].get_legend_handles_labels()
    events = legend_handles(shown)
    fig.legend(handles + events, labels + [h.get_label() for h in events], loc="outside right upper",
               fontsize=7, title="pipeline / scheduler" + (", events\n(each line named by its device)" if events else ""),
               title_fontsize=7)
    fig.suptitle(f"{data['scenario']}: {' vs '.join(label(s) for s in scheds)} "
                 f"(seed {data['seeds'][0]}); solid CLIP, dashed SAM; dashed grey: FPS goal, "
                 "dashed black: latency budget")
    return fig
