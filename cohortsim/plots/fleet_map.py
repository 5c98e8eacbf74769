"""A map of the fleet: paths over the area, radio link quality along them, and every membership
event (crash, battery cutoff, repair, join, leave, out of range and back) where it happened."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from cohortsim.plots.events import STYLES, event_class, legend_handles

MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]


def fleet_map_figure(summary: dict[str, Any]) -> Figure:
    """Paths (sampled per timeline bin) coloured by the device's RSSI; failures as red crosses."""
    devs = summary["timeline"]["devices"]
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.subplots()
    sc = None
    for k, (dev_id, d) in enumerate(devs.items()):
        x, y, r = np.array(d["x_m"]), np.array(d["y_m"]), np.array(d["rssi_dbm"])
        r = np.where(r < -150, np.nan, r)
        ax.plot(x, y, "-", color="lightgrey", lw=1, zorder=1)
        sc = ax.scatter(x, y, c=r, cmap="viridis", vmin=-85, vmax=-35, s=14, zorder=2,
                        marker=MARKERS[k % len(MARKERS)])
        # names alternate above and below their start, so neighbours' names do not overlap
        ax.annotate(dev_id, (x[0], y[0]), textcoords="offset points", xytext=(6, 6 if k % 2 == 0 else -14),
                    fontsize=9, weight="bold", zorder=6,
                    bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.5})
        down = ~np.array(d["up"], dtype=bool)
        if down.any():
            ax.scatter(x[down], y[down], facecolor="none", edgecolor="black", s=40, lw=0.6, zorder=3)
    shown = set()
    for t, dev_id, kind in summary["events"]:
        if dev_id not in devs:
            continue
        d = devs[dev_id]
        i = min(range(len(d["t"])), key=lambda j: abs(d["t"][j] - t))
        key = event_class(kind)
        st = STYLES[key]
        ax.scatter(d["x_m"][i], d["y_m"][i], marker=st.marker, color=st.color, s=90, lw=2, zorder=4)
        shown.add(key)
    tl = summary["timeline"]
    if tl.get("access_point_m"):
        ax.scatter(*tl["access_point_m"], marker="^", s=160, color="black", zorder=5)
        ax.annotate("access point", tl["access_point_m"], textcoords="offset points",
                    xytext=(8, -4), fontsize=8)
    if tl.get("area_m"):
        w, h = tl["area_m"]
        ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color="black", lw=0.8)
    if sc is not None:
        cb = fig.colorbar(sc, ax=ax)
        cb.set_label("RSSI of the device's link (dBm); grey = no link")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    w, h = tl.get("area_m") or (1.0, 1.0)
    if max(w, h) / min(w, h) <= 3:  # equal axes unless the area is a long corridor
        ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    handles = legend_handles(shown)
    handles.append(Line2D([], [], marker="o", ls="none", markerfacecolor="none", markeredgecolor="black",
                          label="device down"))
    fig.legend(handles=handles, fontsize=7, loc="outside lower center", ncol=len(handles), title="events",
               title_fontsize=7)
    ax.set_title(f"{summary['scenario']} / {summary['scheduler']}: positions every "
                 f"{summary['timeline']['bin_s']:g} s, events where they happened", fontsize=10)
    return fig
