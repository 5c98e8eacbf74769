"""Membership events on the figures: one marker and colour per kind of event, with a legend.

The event log (``summary.events``) holds ``fail:<cause>``, ``repair``, ``join``, ``leave``,
``leave:out-of-range`` and ``join:in-range``. Timelines draw them as vertical lines at their
time, each named by its device at its top, fleet maps as markers where the device was; both add
a legend of the kinds shown. Events at the same time are drawn a few points apart, so no line
hides another. Time axes are in seconds for runs under ten minutes and in minutes otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NamedTuple

from matplotlib.lines import Line2D
from matplotlib.transforms import ScaledTranslation


class EventStyle(NamedTuple):
    label: str
    marker: str
    color: str
    line: tuple  # dash pattern of the vertical line on a timeline


STYLES: dict[str, EventStyle] = {
    "crash": EventStyle("crash", "X", "#d62728", (0, (1, 1))),
    "battery": EventStyle("battery cutoff", "v", "#9467bd", "-"),
    "repair": EventStyle("repair", "P", "#2ca02c", (0, (1, 1))),
    "join": EventStyle("join", "P", "#17becf", "-"),
    "leave": EventStyle("leave", "<", "#7f7f7f", "-"),
    "out": EventStyle("out of radio range", "|", "#ff7f0e", (0, (3, 2))),
    "back": EventStyle("back in range", "|", "#bcbd22", (0, (3, 2))),
}


def event_class(kind: str) -> str:
    """The style key of an event kind: ``fail:battery`` is a battery cutoff, any other
    ``fail:`` a crash, ``leave:out-of-range`` / ``join:in-range`` the radio range."""
    if kind == "fail:battery":
        return "battery"
    if kind.startswith("fail"):
        return "crash"
    if kind == "leave:out-of-range":
        return "out"
    if kind == "join:in-range":
        return "back"
    return kind if kind in STYLES else "leave"


def legend_handles(classes: Iterable[str]) -> list[Line2D]:
    """One legend entry per kind of event shown, in a fixed order."""
    shown = set(classes)
    return [Line2D([], [], color=st.color, marker=st.marker, ls=st.line, lw=1.2, label=st.label)
            for key, st in STYLES.items() if key in shown]


SHORT_RUN_S = 600.0
"""Runs shorter than this (10 minutes) get time axes in seconds; longer ones in minutes."""
SPREAD_PT = 3.0  # points between vertical lines drawn at the same time


def time_axis(duration_s: float) -> tuple[float, str]:
    """Seconds per axis unit and the axis label for a run of ``duration_s``."""
    return (1.0, "time (s)") if duration_s < SHORT_RUN_S else (60.0, "time (min)")


def run_duration_s(summary: dict[str, Any]) -> float:
    """A run's simulated length (its timeline's extent when the summary does not say)."""
    if summary.get("sim_time_s"):
        return float(summary["sim_time_s"])
    tl = summary["timeline"]
    return max((len(d["t"]) for d in tl["devices"].values()), default=0) * tl["bin_s"]


def mark_times(ax: Any, events: Iterable[tuple[float, str, str]], scale_s: float = 60.0,  # noqa: ANN401
               names: bool = False) -> set[str]:
    """Vertical lines at each event's time (in units of ``scale_s``); returns the kinds drawn.

    Lines less than half a percent of the axis apart are spread a few points, so both show.
    With ``names``, each line is labelled with its device at the top of the axes (beside the
    line; a pair at one time is labelled left and right)."""
    events = sorted(events, key=lambda e: e[0])
    if not events:
        return set()
    lo, hi = ax.get_xlim() if ax.lines else (0.0, events[-1][0] / scale_s)
    tol = 0.005 * max(hi - lo, events[-1][0] / scale_s, 1e-9)
    groups: list[list[tuple[float, str, str]]] = []
    for e in events:
        if groups and e[0] / scale_s - groups[-1][0][0] / scale_s <= tol:
            groups[-1].append(e)
        else:
            groups.append([e])
    drawn = set()
    fig = ax.figure
    box = {"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 0.3}
    for group in groups:
        n = len(group)
        for k, (t, dev, kind) in enumerate(group):
            key = event_class(kind)
            st = STYLES[key]
            dx = SPREAD_PT * (k - (n - 1) / 2) / 72.0
            shift = ScaledTranslation(dx, 0.0, fig.dpi_scale_trans)
            line = ax.axvline(t / scale_s, color=st.color, ls=st.line, lw=1.0, alpha=0.9, zorder=1.5)
            if dx:
                line.set_transform(line.get_transform() + shift)
            drawn.add(key)
            if names and (n <= 2 or k == n - 1):
                left = n == 2 and k == 0
                text = dev if n <= 2 else " / ".join(e[1] for e in group)
                pad = ScaledTranslation((-2.0 if left else 2.0) / 72.0, 0.0, fig.dpi_scale_trans)
                ax.text(t / scale_s, 0.98, text, rotation=90, va="top", ha="right" if left else "left",
                        fontsize=6.5, color="black", bbox=box, zorder=5, clip_on=True,
                        transform=ax.get_xaxis_transform() + shift + pad)
    return drawn
