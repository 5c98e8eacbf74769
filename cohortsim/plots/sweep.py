"""A metric against a swept parameter, one line per scheduler, with 95 % CI bands over seeds."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from matplotlib.figure import Figure

from cohortsim.compare import mean_ci95
from cohortsim.plots.style import color, label


def sweep_figure(rows: list[dict[str, str]], metric: str, param: str, title: str = "") -> Figure:
    """Rows from a sweep file; other parameters (if any) are averaged over, like seeds."""
    groups: dict[str, dict[float, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.get(metric, "") == "" or r.get(param, "") == "":
            continue
        groups[r["scheduler"]][float(r[param])].append(float(r[metric]))
    fig = Figure(figsize=(7, 4.2))
    ax = fig.subplots()
    for j, (sched, by_x) in enumerate(groups.items()):
        xs = sorted(by_x)
        stats = [mean_ci95(by_x[x]) for x in xs]
        m = np.array([s[0] for s in stats])
        h = np.nan_to_num(np.array([s[1] for s in stats]))
        ax.plot(xs, m, "o-", color=color(sched, j), label=label(sched))
        ax.fill_between(xs, m - h, m + h, color=color(sched, j), alpha=0.2)
    ax.set_xlabel(param)
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"{metric} against {param} (mean, 95 % CI band over seeds)")
    return fig
