"""Metrics against a swept parameter, one series per scheduler, with 95 % CI over seeds.

A numeric parameter gives a line per scheduler with a CI band; a categorical one (e.g.
``protocol.offer``) gives grouped bars with CI whiskers. Several metrics give one panel each.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from cohortsim.core.stats import mean_ci95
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


def sweep_figure(rows: list[dict[str, str]], metric: str | list[str], param: str,
                 swept: Sequence[str] = (), title: str = "") -> Figure:
    """Rows from a sweep file: ``metric`` (one panel each) against ``param``, one series per
    scheduler. ``swept`` names every swept parameter column (``sweep.rows.parameter_columns``):
    a second one that varies gives one row of panels per value, rather than being averaged in
    silently; any further ones are averaged over, and the title says so."""
    metrics = [metric] if isinstance(metric, str) else list(metric)
    values = {r[param] for r in rows if r.get(param, "") != ""}
    numeric = _numeric(values)
    xs = sorted(values, key=float) if numeric else sorted(values)
    others = [c for c in swept if c != param and len({r.get(c) for r in rows}) > 1]
    facet = others[0] if others else None
    pooled = others[1:]
    levels = sorted({r[facet] for r in rows}, key=lambda v: (not _numeric({v}), float(v) if _numeric({v}) else 0, v)) \
        if facet else [None]
    fig = Figure(figsize=(max(7.0, 4.2 * len(metrics)), 3.4 * len(levels) + 0.8), layout="constrained")
    grid = fig.subplots(len(levels), len(metrics), squeeze=False)
    for row, level in zip(grid, levels, strict=True):
        part = rows if facet is None else [r for r in rows if r[facet] == level]
        for ax, m in zip(row, metrics, strict=True):
            _panel(ax, _groups(part, m, param), numeric, xs)
            ax.set_xlabel(param)
            heading = [m] if len(metrics) > 1 else []
            if facet is not None:
                heading.append(f"{facet} = {level}")
            ax.set_title(", ".join(heading), fontsize=10)
            ax.grid(alpha=0.3, axis="y" if not numeric else "both")
            known = for_column(m)  # the catalogue's unit, when the column is one of its metrics
            ax.set_ylabel(f"{m} ({known.unit})" if known is not None and known.unit else m)
    grid[0][-1].legend(fontsize=8)
    seeds = {r.get("seed") for r in rows}
    if len(seeds) > 1:
        what = f"mean and 95 % CI {'band' if numeric else 'whiskers'} over {len(seeds)} seeds"
    else:
        what = "one seed: no confidence interval"
    if pooled:
        what += f"; averaged over {', '.join(pooled)}"
    fig.suptitle(title or f"{', '.join(metrics)} against {param} ({what})")
    return fig
