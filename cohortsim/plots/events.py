"""Membership events on the figures: one marker and colour per kind of event, with a legend.

The event log (``summary.events``) holds ``fail:<cause>``, ``repair``, ``join``, ``leave``,
``leave:out-of-range`` and ``join:in-range``. Timelines draw them as vertical lines at their
time, fleet maps as markers where the device was; both add a legend of the kinds shown.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NamedTuple

from matplotlib.lines import Line2D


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


def mark_times(ax: Any, events: Iterable[tuple[float, str, str]], scale_s: float = 60.0) -> set[str]:
    """Vertical lines at each event's time (in units of ``scale_s``); returns the kinds drawn."""
    drawn = set()
    for t, _, kind in events:
        key = event_class(kind)
        st = STYLES[key]
        ax.axvline(t / scale_s, color=st.color, ls=st.line, lw=1.0, alpha=0.9, zorder=1.5)
        drawn.add(key)
    return drawn
