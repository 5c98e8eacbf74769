"""A map of the fleet: paths over the area, radio link quality along them, failures marked."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]


def fleet_map_figure(summary: dict[str, Any]) -> Figure:
    """Paths (sampled per timeline bin) coloured by the device's RSSI; failures as red crosses."""
    devs = summary["timeline"]["devices"]
    fig = Figure(figsize=(8, 5.5))
    ax = fig.subplots()
    sc = None
    for k, (dev_id, d) in enumerate(devs.items()):
        x, y, r = np.array(d["x_m"]), np.array(d["y_m"]), np.array(d["rssi_dbm"])
        r = np.where(r < -150, np.nan, r)
        ax.plot(x, y, "-", color="lightgrey", lw=1, zorder=1)
        sc = ax.scatter(x, y, c=r, cmap="viridis", vmin=-85, vmax=-35, s=14, zorder=2,
                        marker=MARKERS[k % len(MARKERS)])
        ax.annotate(dev_id, (x[0], y[0]), textcoords="offset points", xytext=(6, 6), fontsize=9,
                    weight="bold")
        down = ~np.array(d["up"], dtype=bool)
        if down.any():
            ax.scatter(x[down], y[down], facecolor="none", edgecolor="black", s=40, lw=0.6, zorder=3)
    labelled = 0
    for t, dev_id, kind in summary["events"]:
        if dev_id not in devs or not kind.startswith(("fail", "leave")):
            continue
        d = devs[dev_id]
        i = min(range(len(d["t"])), key=lambda j: abs(d["t"][j] - t))
        xy = (d["x_m"][i], d["y_m"][i])
        if kind == "leave:out-of-range":  # radio leaves: many, so small and unlabelled
            ax.scatter(*xy, marker="|", color="darkorange", s=60, zorder=4)
            continue
        ax.scatter(*xy, marker="x", color="red", s=80, zorder=4)
        if labelled < 8:  # label the first few; the rest are in summary.json "events"
            ax.annotate(f"{dev_id} {kind} @ {t / 60:.1f} min", xy, fontsize=7, color="red",
                        textcoords="offset points", xytext=(5, -10 - 9 * (labelled % 3)))
            labelled += 1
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
    ax.set_title(f"{summary['scenario']} / {summary['scheduler']}: positions every "
                 f"{summary['timeline']['bin_s']:g} s\nopen circle = device down, red x = crash or leave, "
                 "orange bar = out of radio range", fontsize=10)
    return fig
