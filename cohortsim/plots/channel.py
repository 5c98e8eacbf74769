"""The shared Wi-Fi channel over time: how much of it is on air, and how much airtime waits.

Top: utilisation, the share of channel time with a transfer on air in each timeline bin. Bottom:
the airtime queued or on air (what a new transfer would wait before its own bytes move, and the
load bidders sense in their RTT), as its mean over the bin and its peak within the bin. The
dashed line is the longest latency budget of the fleet's pipelines: once the queue alone is
longer, no offloaded stage can meet its deadline. Membership events are drawn as on the
timelines. One line per scheduler.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.plots.events import legend_handles, mark_times, run_duration_s, time_axis
from cohortsim.plots.style import color, label


def has_channel(summary: dict[str, Any]) -> bool:
    """Whether a summary holds the channel series (summaries written before it do not)."""
    return bool(summary["timeline"].get("channel", {}).get("utilisation"))


def channel_figure(data: dict[str, Any]) -> Figure:
    """Utilisation and queued airtime per bin, for the first run of each scheduler in ``data``
    (``Comparison.to_dict()`` shape) that has the series."""
    runs = {s: r[0] for s, r in data["results"].items() if has_channel(r[0])}
    if not runs:
        raise ValueError("no run in these results has the channel series; re-run them")
    first = next(iter(runs.values()))
    bin_s = first["timeline"]["bin_s"]
    scale_s, unit = time_axis(run_duration_s(first))
    fig = Figure(figsize=(9, 5.8), layout="constrained")
    ax_u, ax_q = fig.subplots(2, 1, sharex=True)
    for j, (sched, run) in enumerate(runs.items()):
        ch = run["timeline"]["channel"]
        t = (np.arange(len(ch["utilisation"])) + 0.5) * bin_s / scale_s
        c = color(sched, j)
        ax_u.plot(t, 100 * np.asarray(ch["utilisation"]), color=c, lw=1.4, label=label(sched))
        ax_q.plot(t, ch["queued_airtime_mean_s"], color=c, lw=1.4)
        ax_q.plot(t, ch["queued_airtime_peak_s"], color=c, lw=0.8, alpha=0.75, ls=(0, (1, 1)))
    ax_u.axhline(100, color="black", lw=0.8, ls=(0, (4, 3)))
    ax_u.set_ylim(0, 105)
    ax_u.set_ylabel(f"channel on air (% of each {bin_s:g} s bin)")
    budget = max(p["latency_budget_s"] for h in first["hosts"].values() for p in h["pipelines"].values())
    ax_q.axhline(budget, color="black", lw=0.8, ls=(0, (4, 3)))
    box = {"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 1.0}
    ax_q.text(0.99, budget, f"{budget:g} s latency budget", va="bottom", ha="right", fontsize=7,
              transform=ax_q.get_yaxis_transform(), bbox=box, zorder=5)
    # room above the budget line for its label, clear of the axis' top edge
    peak = max((max(r["timeline"]["channel"]["queued_airtime_peak_s"], default=0.0) for r in runs.values()),
               default=0.0)
    ax_q.set_ylim(0, max(1.15 * budget, 1.05 * peak))
    ax_q.set_ylabel("airtime queued or on air (s)")
    ax_q.set_xlabel(unit)
    shown: set[str] = set()
    for ax in (ax_u, ax_q):
        shown |= mark_times(ax, first["events"], scale_s, names=ax is ax_u)
        ax.grid(alpha=0.3)
    handles, labels = ax_u.get_legend_handles_labels()
    handles += [ax_q.plot([], [], color="grey", lw=1.4, label="mean over the bin")[0],
                ax_q.plot([], [], color="grey", lw=0.8, alpha=0.75, ls=(0, (1, 1)),
                          label="peak within the bin")[0]]
    handles += legend_handles(shown)
    fig.legend(handles=handles, loc="outside right upper", fontsize=7,
               title="scheduler, queue, events" if shown else "scheduler, queue", title_fontsize=7)
    n = first["timeline"]["channel"]["channels"]
    per = " (per channel, averaged over the " + f"{n} channels)" if n > 1 else ""
    fig.suptitle(f"{data['scenario']} (seed {data['seeds'][0]}): the shared Wi-Fi channel{per}",
                 fontsize=11)
    return fig
