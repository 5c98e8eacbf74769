"""A map of the fleet: paths over the area, radio link quality along them, and every membership
event (crash, battery cutoff, repair, join, leave, out of range and back) where it happened.

Each device has its own marker shape (the legend maps shapes to devices); the access point is a
black star, a shape no device uses. Events at the same place (a static robot that crashes and
rejoins, a laptop that joins and leaves) are fanned out side by side, so none hides another,
and the rings of the positions at which a device was down are drawn over them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.markers import MarkerStyle
from matplotlib.transforms import offset_copy

from cohortsim.plots.events import STYLES, event_class, legend_handles

MARKERS = ["o", "s", "^", "D", "h", "p", "8", "d"]
"""Device markers, in fleet order; none is the access point's star or an event's marker."""
AP_MARKER = "*"
DOWN_LABEL = "down, or not in the fleet"
RSSI_CMAP = colormaps["viridis"].with_extremes(bad="lightgrey")
"""RSSI colours; a position without a link (down, absent, or out of range) is grey, as the
colour bar says, not the colour of the weakest RSSI."""


def link_rssi(rssi: Any, up: Any) -> np.ndarray:  # noqa: ANN401 - sequences or arrays
    """RSSI where the device has a link, nan (grey under ``RSSI_CMAP``) where it is down or
    absent, or its link is down (the kernel reports -200 dBm then)."""
    r = np.asarray(rssi, dtype=float)
    return np.where((r < -150) | ~np.asarray(up, dtype=bool), np.nan, r)
FAN_PT = 13.0  # points between the centres of events drawn at the same place


def _groups(points: list[tuple[float, float]], tol: float) -> list[list[int]]:
    """Indices of points that lie within ``tol`` of a group's first point, in order."""
    groups: list[list[int]] = []
    for i, (x, y) in enumerate(points):
        for g in groups:
            gx, gy = points[g[0]]
            if abs(gx - x) <= tol and abs(gy - y) <= tol:
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def fleet_map_figure(summary: dict[str, Any], schedulers: str | None = None) -> Figure:
    """Paths (sampled per timeline bin) coloured by the device's RSSI, with the events where
    they happened and a legend of devices, access point and the event kinds shown.
    ``schedulers`` replaces the summary's scheduler in the title (a comparison's one map for
    every scheduler whose movement and events were the same)."""
    tl = summary["timeline"]
    devs = tl["devices"]
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.subplots()
    sc, handles, any_down = _draw_paths(ax, devs)
    w, h = tl.get("area_m") or (1.0, 1.0)
    shown = _draw_events(fig, ax, _event_places(summary["events"], devs), 0.01 * max(w, h))
    if tl.get("access_point_m"):
        handles.append(_draw_access_point(ax, tl["access_point_m"]))
    if tl.get("area_m"):
        ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color="black", lw=0.8)
    if sc is not None:
        cb = fig.colorbar(sc, ax=ax)
        cb.set_label("RSSI of the device's link (dBm); grey = no link")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if max(w, h) / min(w, h) <= 3:  # equal axes unless the area is a long corridor
        ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    _legend(fig, handles, shown, any_down, bool(tl.get("access_point_m")))
    seed = f" (seed {summary['seed']})" if "seed" in summary else ""  # an env's live map has none
    ax.set_title(f"{summary['scenario']} / {schedulers or summary['scheduler']}{seed}: positions every "
                 f"{tl['bin_s']:g} s, events where they happened", fontsize=10)
    return fig


def _draw_paths(ax: Any, devs: dict[str, Any]) -> tuple[Any, list[Line2D], bool]:  # noqa: ANN401 - Axes
    """The devices' paths: the last scatter (for the colour bar), legend entries, whether any was down."""
    sc = None
    handles: list[Line2D] = []
    any_down = False
    for k, (dev_id, d) in enumerate(devs.items()):
        x, y, r = np.array(d["x_m"]), np.array(d["y_m"]), link_rssi(d["rssi_dbm"], d["up"])
        down = ~np.array(d["up"], dtype=bool)
        marker = MARKERS[k % len(MARKERS)]
        ax.plot(x, y, "-", color="lightgrey", lw=1, zorder=1)
        sc = ax.scatter(x, y, c=r, cmap=RSSI_CMAP, vmin=-85, vmax=-35, s=18, zorder=2, marker=marker,
                        plotnonfinite=True)
        handles.append(Line2D([], [], marker=marker, ls="none", markerfacecolor="lightgrey",
                              markeredgecolor="black", markersize=6, label=dev_id))
        if down.any():
            any_down = True
            ax.scatter(x[down], y[down], facecolor="none", edgecolor="black", s=60, lw=0.7, zorder=5)
    return sc, handles, any_down


def _event_places(events: list[Any], devs: dict[str, Any]) -> list[tuple[float, float, str]]:
    """Each event of a mapped device as (x, y, event class), at the timeline sample nearest its time."""
    out = []
    for t, dev_id, kind in events:
        if dev_id not in devs:
            continue
        d = devs[dev_id]
        i = min(range(len(d["t"])), key=lambda j: abs(d["t"][j] - t))
        out.append((d["x_m"][i], d["y_m"][i], event_class(kind)))
    return out


def _draw_events(fig: Figure, ax: Any, events: list[tuple[float, float, str]], tol: float) -> set[str]:  # noqa: ANN401 - Axes
    """The events' markers, fanned out where within ``tol`` of each other; the event classes drawn."""
    shown = set()
    for group in _groups([(x, y) for x, y, _ in events], tol):
        for n, i in enumerate(group):
            x, y, key = events[i]
            st = STYLES[key]
            shift = offset_copy(ax.transData, fig=fig, x=FAN_PT * (n - (len(group) - 1) / 2), y=0.0,
                                units="points")
            # a filled marker is drawn hollow and a little larger than the device's, which shows
            # through it; a line marker (| x +) has no face to hide anything
            paint = {"facecolor": "none", "edgecolor": st.color} if MarkerStyle(st.marker).is_filled() \
                else {"color": st.color}
            ax.scatter([x], [y], marker=st.marker, s=130, lw=1.8, zorder=4, transform=shift, **paint)
            shown.add(key)
    return shown


def _draw_access_point(ax: Any, at: Any) -> Line2D:  # noqa: ANN401 - Axes, an (x, y) pair
    """The access point's star and label; its legend entry."""
    ax.scatter(*at, marker=AP_MARKER, s=260, color="black", zorder=6)
    ax.annotate("access point", at, textcoords="offset points", xytext=(10, -14),
                fontsize=8, zorder=6, bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1})
    return Line2D([], [], marker=AP_MARKER, ls="none", color="black", markersize=10, label="access point")


def _legend(fig: Figure, handles: list[Line2D], shown: set[str], any_down: bool, has_ap: bool) -> None:
    """The legend of devices, access point, event classes and down rings, titled by what it holds."""
    handles += legend_handles(shown)
    if any_down:
        handles.append(Line2D([], [], marker="o", ls="none", markerfacecolor="none", markeredgecolor="black",
                              label=DOWN_LABEL))
    parts = ["devices (marker; colour = RSSI)"] + (["access point"] if has_ap else []) \
        + (["events"] if shown or any_down else [])
    title = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
    fig.legend(handles=handles, fontsize=7, loc="outside lower center", ncol=min(len(handles), 6),
               title=title, title_fontsize=7)
