"""Bar charts: success per robot x scheduler (paper Fig. 8), offload share (Fig. 7), energy."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.paper import OFFLOAD_PCT, SUCCESS_PCT
from cohortsim.plots.events import run_duration_s, time_axis
from cohortsim.plots.style import color, label

DASHES = ["-", (0, (4, 3)), (0, (1, 2)), (0, (6, 2, 1, 2)), (0, (3, 3))]
"""Line styles by scheduler on the SoC panels: lines that coincide (schedulers that draw the
same power) stay distinguishable. The first, solid, is drawn wide and underneath."""


def _grouped(ax, rows: list[dict], hosts: list[str], scheds: list[str], key: str,  # noqa: ANN001
             err: str | None = None) -> None:
    width = 0.8 / max(1, len(scheds))
    x = np.arange(len(hosts))
    for j, s in enumerate(scheds):
        vals = [next(r[key] for r in rows if r["host"] == h and r["scheduler"] == s) for h in hosts]
        errs = None
        if err is not None:
            errs = [next(r[err] for r in rows if r["host"] == h and r["scheduler"] == s) for h in hosts]
            # nan (one seed): no whisker, and no cap drawn at the bar's top either
            errs = None if all(e != e for e in errs) else [0.0 if e != e else e for e in errs]
        ax.bar(x + (j - (len(scheds) - 1) / 2) * width, vals, width, yerr=errs, capsize=3,
               color=color(s, j), label=label(s))
    ax.set_xticks(x, [h.capitalize() for h in hosts])
    ax.grid(axis="y", alpha=0.3)


def _paper_markers(ax, hosts: list[str], scheds: list[str], ref: dict[str, dict[str, float]],  # noqa: ANN001
                   what: str) -> None:
    """The paper's values as white diamonds on the bars they correspond to."""
    width = 0.8 / max(1, len(scheds))
    first = True
    for j, s in enumerate(scheds):
        mine = ref.get(s, {})
        xs = [i + (j - (len(scheds) - 1) / 2) * width for i, h in enumerate(hosts) if h in mine]
        ys = [mine[h] for h in hosts if h in mine]
        if xs:
            ax.scatter(xs, ys, marker="D", facecolor="white", edgecolor="black", zorder=3,
                       label=f"paper ({what})" if first else None)
            first = False


def _spread(n: int) -> str:
    return f"mean of {n} seeds, whiskers = 95 % CI" if n > 1 else "one seed: no confidence interval"


def success_figure(data: dict[str, Any]) -> Figure:
    rows, scheds = data["table"], list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    fig = Figure(figsize=(8.5, 4.2), layout="constrained")
    ax = fig.subplots()
    _grouped(ax, rows, hosts, scheds, "success_pct", "success_ci95_pct")
    title = f"{data['scenario']}: frames meeting goal FPS and latency budget\n{_spread(len(data['seeds']))}"
    # the paper's Fig. 8 numbers, only where they apply: its 3-robot experiment, whose runs were
    # 70 minutes long; a shorter run says that its bars are not under the paper's conditions
    if data["scenario"] == "paper-3robots":
        _paper_markers(ax, hosts, scheds, SUCCESS_PCT, "Fig. 8, 70 min")
        minutes = run_duration_s(data["results"][scheds[0]][0]) / 60
        if minutes < 69.5:
            title += f"; these runs are {minutes:.3g} min, the paper's 70"
    ax.set_ylabel("success rate (%)")
    # a whisker may reach below 0 (a wide interval on a low mean): show it whole
    low = min([r["success_pct"] - r["success_ci95_pct"] for r in rows
               if r["success_ci95_pct"] == r["success_ci95_pct"]] + [0.0])
    ax.set_ylim(0 if low >= 0 else low - 2, 100)
    ax.set_title(title)
    fig.legend(loc="outside right upper", fontsize=8)  # beside the bars, never over them
    return fig


def offload_figure(data: dict[str, Any]) -> Figure:
    rows, scheds = data["table"], [s for s in data["results"] if s != "local"] or list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    fig = Figure(figsize=(8.5, 4.0), layout="constrained")
    ax = fig.subplots()
    _grouped(ax, rows, hosts, scheds, "offload_pct")
    if data["scenario"] == "paper-3robots":
        _paper_markers(ax, hosts, scheds, OFFLOAD_PCT, "Fig. 7")
    ax.set_ylabel("stages run on another device (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{data['scenario']}: offload share per host ({_spread(len(data['seeds'])).split(',')[0]})",
                 fontsize=10)
    fig.legend(loc="outside right upper", fontsize=8)
    return fig


def energy_figure(data: dict[str, Any]) -> Figure:
    """SoC over time, one panel per robot (first seed), and compute energy per scheduler
    (Table I, the mean over the seeds). The SoC panels share one y-range, so their slopes compare
    (Spot's pack drains far faster than Husky's). Each scheduler has its own colour and dash
    style; the legend sits below."""
    rows, scheds = data["table"], list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    seed, n = data["seeds"][0], len(data["seeds"])
    scale_s, unit = time_axis(run_duration_s(data["results"][scheds[0]][0]))
    fig = Figure(figsize=(3.2 * len(hosts) + 4.5, 4.4), layout="constrained")
    axes = fig.subplots(1, len(hosts) + 1, squeeze=False)[0]
    lowest = 100.0
    for k, h in enumerate(hosts):
        ax = axes[k]
        for j, s in enumerate(scheds):
            d = data["results"][s][0]["timeline"]["devices"][h]
            soc = 100 * np.array(d["soc"])
            lowest = min(lowest, float(soc.min()) if soc.size else 100.0)
            ax.plot(np.array(d["t"]) / scale_s, soc, color=color(s, j),
                    lw=3.2 if j == 0 else 1.5, ls=DASHES[j % len(DASHES)], label=label(s), zorder=2 + j)
        ax.set_title(f"{h.capitalize()}: SoC at seed {seed}", fontsize=10)
        ax.set_xlabel(unit)
        ax.grid(alpha=0.3)
        if k == 0:
            ax.set_ylabel("state of charge (%)")
    # one range for every SoC panel, from a little under the lowest charge to a full pack
    low = max(0.0, 5.0 * math.floor((lowest - 2.0) / 5.0))
    for ax in axes[:-1]:
        ax.set_ylim(low, 101.0)
    ax_e = axes[-1]
    _grouped(ax_e, rows, hosts, scheds, "energy_wh")
    ax_e.set_ylabel("compute energy (Wh)")
    over = f"mean of {n} seeds" if n > 1 else f"seed {seed}"
    ax_e.set_title(f"compute energy, {over} (paper Table I)", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(handles), fontsize=8,
               handlelength=3.5)  # lines on the left, the same colours on the bars
    fig.suptitle(data["scenario"])
    return fig
