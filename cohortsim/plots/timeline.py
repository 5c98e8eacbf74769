"""FPS and latency over time per robot and pipeline, Baseline against another scheduler
(the paper's Fig. 6), with the FPS goals, the latency bound and the membership events drawn."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.plots.events import legend_handles, mark_times
from cohortsim.plots.style import color, label

PIPE_STYLE = {"clip": "-", "sam": "--", "yolo": ":"}


def timeline_figure(data: dict[str, Any], base: str | None, other: str) -> Figure:
    scheds = [s for s in (base, other) if s is not None]
    first = data["results"][other][0]
    hosts = list(first["hosts"])
    fig = Figure(figsize=(4.2 * len(hosts) + 1.6, 6.5), layout="constrained")
    axes = fig.subplots(2, len(hosts), squeeze=False, sharex=True)
    executors = [d for d, e in first["devices"].items() if e["role"] == "executor"]
    shown: set[str] = set()
    for col, host in enumerate(hosts):
        ax_f, ax_l = axes[0][col], axes[1][col]
        for j, s in enumerate(scheds):
            run = data["results"][s][0]
            bin_s = run["timeline"]["bin_s"]
            for name, series in run["timeline"]["pipelines"][host].items():
                t = (np.arange(len(series["fps"])) + 0.5) * bin_s / 60
                style = PIPE_STYLE.get(name, "-.")
                ax_f.plot(t, series["fps"], style, color=color(s, j), lw=1.2, label=f"{name} / {label(s)}")
                lat = np.where(np.array(series["fps"]) > 0, series["latency_mean_s"], np.nan)
                ax_l.plot(t, lat, style, color=color(s, j), lw=1.2)
        goals = {p["fps_goal"] for p in first["hosts"][host]["pipelines"].values()}
        # labels sit on a white box above the data, so no line hides them
        box = {"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 1.0}
        for g in sorted(goals):
            ax_f.axhline(g, color="grey", lw=0.8, ls=(0, (4, 3)))
            ax_f.text(0.99, g, f"goal {g:g} FPS", va="bottom", ha="right", fontsize=7, color="dimgrey",
                      transform=ax_f.get_yaxis_transform(), bbox=box, zorder=5)
        bound = max(p["latency_budget_s"] for p in first["hosts"][host]["pipelines"].values())
        ax_l.axhline(bound, color="black", lw=0.8, ls=(0, (4, 3)))
        ax_l.text(0.99, bound, f"{bound:g} s bound", va="bottom", ha="right", fontsize=7,
                  transform=ax_l.get_yaxis_transform(), bbox=box, zorder=5)
        # what happened to this robot, and to the executors every robot may offload to
        mine = [e for e in first["events"] if e[1] == host or e[1] in executors]
        for ax in (ax_f, ax_l):
            shown |= mark_times(ax, mine)
        ax_f.set_title(host.capitalize())
        ax_f.set_ylim(0, 1.3 * max(goals))
        ax_l.set_ylim(bottom=0)
        ax_l.set_xlabel("time (min)")
        if col == 0:
            ax_f.set_ylabel(f"achieved FPS (per {first['timeline']['bin_s']:g} s bin)")
            ax_l.set_ylabel("mean end-to-end latency (s)")
        for ax in (ax_f, ax_l):
            ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    events = legend_handles(shown)
    fig.legend(handles + events, labels + [h.get_label() for h in events], loc="outside right upper",
               fontsize=7, title="pipeline / scheduler, events", title_fontsize=7)
    fig.suptitle(f"{data['scenario']}: {' vs '.join(label(s) for s in scheds)} "
                 f"(seed {data['seeds'][0]}); solid CLIP, dashed SAM")
    return fig
