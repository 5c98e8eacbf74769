"""Bar charts: success per robot x scheduler (paper Fig. 8), offload share (Fig. 7), energy."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.paper import SUCCESS_PCT
from cohortsim.plots.style import color, label


def _grouped(ax, rows: list[dict], hosts: list[str], scheds: list[str], key: str,  # noqa: ANN001
             err: str | None = None) -> None:
    width = 0.8 / max(1, len(scheds))
    x = np.arange(len(hosts))
    for j, s in enumerate(scheds):
        vals = [next(r[key] for r in rows if r["host"] == h and r["scheduler"] == s) for h in hosts]
        errs = None
        if err is not None:
            errs = [next(r[err] for r in rows if r["host"] == h and r["scheduler"] == s) for h in hosts]
            errs = [0.0 if e != e else e for e in errs]  # nan (one seed): no whisker
        ax.bar(x + (j - (len(scheds) - 1) / 2) * width, vals, width, yerr=errs, capsize=3,
               color=color(s, j), label=label(s))
    ax.set_xticks(x, [h.capitalize() for h in hosts])
    ax.grid(axis="y", alpha=0.3)


def success_figure(data: dict[str, Any]) -> Figure:
    rows, scheds = data["table"], list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    fig = Figure(figsize=(7.5, 4.2))
    ax = fig.subplots()
    _grouped(ax, rows, hosts, scheds, "success_pct", "success_ci95_pct")
    width = 0.8 / max(1, len(scheds))
    # the paper's Fig. 8 numbers, as markers, only where they apply: its 3-host experiment
    paper = SUCCESS_PCT if data["scenario"] == "paper-3robots" else {}
    for j, s in enumerate(scheds):
        ref = paper.get(s, {})
        xs = [i + (j - (len(scheds) - 1) / 2) * width for i, h in enumerate(hosts) if h in ref]
        ys = [ref[h] for h in hosts if h in ref]
        if xs:
            ax.scatter(xs, ys, marker="D", facecolor="white", edgecolor="black", zorder=3,
                       label="paper (Fig. 8)" if j == 0 else None)
    n = len(data["seeds"])
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{data['scenario']}: frames meeting goal FPS and latency budget\n"
                 f"mean of {n} seed{'s' if n > 1 else ''}, whiskers = 95 % CI")
    ax.legend(fontsize=8, ncol=2)
    return fig


def offload_figure(data: dict[str, Any]) -> Figure:
    rows, scheds = data["table"], [s for s in data["results"] if s != "local"] or list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    fig = Figure(figsize=(7.5, 4.0))
    ax = fig.subplots()
    _grouped(ax, rows, hosts, scheds, "offload_pct")
    ax.set_ylabel("stages run on another device (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{data['scenario']}: offload share per host (paper Fig. 7; RL there: "
                 "Husky 14.2, Jackal 55.7, Spot 67.6 %)", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def energy_figure(data: dict[str, Any]) -> Figure:
    """SoC over time per robot (first seed) and compute energy per scheduler (Table I)."""
    rows, scheds = data["table"], list(data["results"])
    hosts = list(dict.fromkeys(r["host"] for r in rows))
    fig = Figure(figsize=(11, 4.2))
    ax_soc, ax_e = fig.subplots(1, 2)
    styles = ["-", "--", ":", "-."]
    for j, s in enumerate(scheds):
        devs = data["results"][s][0]["timeline"]["devices"]
        for k, h in enumerate(hosts):
            d = devs[h]
            ax_soc.plot(np.array(d["t"]) / 60, 100 * np.array(d["soc"]), styles[k % 4], color=color(s, j),
                        label=f"{h.capitalize()} / {label(s)}")
    ax_soc.set_xlabel("time (min)")
    ax_soc.set_ylabel("state of charge (%)")
    ax_soc.set_title(f"battery SoC over the mission (seed {data['seeds'][0]})")
    ax_soc.grid(alpha=0.3)
    ax_soc.legend(fontsize=7, ncol=2)
    _grouped(ax_e, rows, hosts, scheds, "energy_wh")
    ax_e.set_ylabel("compute energy (Wh)")
    ax_e.set_title("compute energy per robot (paper Table I)")
    ax_e.legend(fontsize=8)
    fig.suptitle(data["scenario"])
    return fig
