"""Metrics against a swept parameter, one series per scheduler, with 95 % CI over seeds.

A numeric parameter gives a line per scheduler with a CI band; a categorical one (e.g.
``protocol.offer``) gives grouped bars with CI whiskers. Several metrics give one panel each.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from matplotlib.figure import Figure

from cohortsim.compare import mean_ci95
from cohortsim.metrics.catalogue import for_column
from cohortsim.plots.style import color, label


def _numeric(values: set[str]) -> bool:
    try:
        for v in values:
            float(v)
    except ValueError:
        return False
    return True


def _groups(rows: list[dict[str, str]], metric: str, param: str) -> dict[str, dict[str, list[float]]]:
    groups: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.get(metric, "") == "" or r.get(param, "") == "":
            continue
        groups[r["scheduler"]][r[param]].append(float(r[metric]))
    return groups


def _panel(ax, groups: dict[str, dict[str, list[float]]], numeric: bool, xs: list[str]) -> None:  # noqa: ANN001
    n = max(len(groups), 1)
    width = 0.8 / n
    for j, (sched, by_x) in enumerate(groups.items()):
        keys = [x for x in xs if x in by_x]
        stats = [mean_ci95(by_x[x]) for x in keys]
        m = np.array([s[0] for s in stats])
        h = np.nan_to_num(np.array([s[1] for s in stats]))
        c = color(sched, j)
        if numeric:
            xv = [float(x) for x in keys]
            ax.plot(xv, m, "o-", color=c, label=label(sched))
            ax.fill_between(xv, m - h, m + h, color=c, alpha=0.2)
        else:
            pos = np.array([xs.index(x) for x in keys]) - 0.4 + width * (j + 0.5)
            ax.bar(pos, m, width * 0.9, yerr=h, capsize=3, color=c, label=label(sched))
    if not numeric:
        ax.set_xticks(range(len(xs)), xs)


def sweep_figure(rows: list[dict[str, str]], metric: str | list[str], param: str, title: str = "") -> Figure:
    """Rows from a sweep file; other parameters (if any) are averaged over, like seeds."""
    metrics = [metric] if isinstance(metric, str) else list(metric)
    values = {r[param] for r in rows if r.get(param, "") != ""}
    numeric = _numeric(values)
    xs = sorted(values, key=float) if numeric else sorted(values)
    fig = Figure(figsize=(max(7.0, 4.2 * len(metrics)), 4.2), layout="constrained")
    axes = fig.subplots(1, len(metrics), squeeze=False)[0]
    for ax, m in zip(axes, metrics, strict=True):
        _panel(ax, _groups(rows, m, param), numeric, xs)
        ax.set_xlabel(param)
        ax.set_title(m if len(metrics) > 1 else "")
        ax.grid(alpha=0.3, axis="y" if not numeric else "both")
        known = for_column(m)  # the catalogue's unit, when the column is one of its metrics
        ax.set_ylabel(f"{m} ({known.unit})" if known is not None and known.unit else m)
    axes[-1].legend(fontsize=8)
    what = "95 % CI band" if numeric else "95 % CI whiskers"
    fig.suptitle(title or f"{', '.join(metrics)} against {param} (mean, {what} over seeds)")
    return fig
