"""Training curves of Phase C (the paper's Figs. 4 and 5) and of the offline phases.

- ``fig4-losses.png``: per robot, the actor loss and the critic loss against the update.
- ``fig5-reward-duals.png``: per robot, the team reward per simulated second earned by the
  frames it hosts (+1 per success, -lambda_D per miss; without the Lagrangian prices, which
  change as the duals move), and the dual variables (energy per robot, deadline, pipelines)
  against the update.
- ``success-constraints.png``: what the duals answer to. Per update, the success of each robot's
  frames and of each pipeline's, the share of frames missed against its limit, and each robot's
  compute power as a share of its limit. A dual rises while its quantity is over its limit.
- ``offline.png``: Phase A / B loss and agreement per epoch.

Curves are drawn raw (faint) and as a moving average over 1/20 of the run (solid).
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator


def _smooth(y: np.ndarray) -> np.ndarray:
    k = max(1, len(y) // 20)
    if k == 1 or len(y) < 3:
        return y
    y = np.nan_to_num(y, nan=np.nanmean(y) if np.isfinite(y).any() else 0.0)
    c = np.cumsum(np.insert(y, 0, 0.0))
    out = (c[k:] - c[:-k]) / k
    return np.concatenate([np.full(k - 1, np.nan), out])


def _curve(ax, x: np.ndarray, y: np.ndarray, color: str, name: str) -> None:  # noqa: ANN001
    ax.plot(x, y, color=color, alpha=0.25, lw=0.8)
    ax.plot(x, _smooth(y), color=color, lw=1.6, label=name)


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _col(log: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([float(r.get(key, np.nan)) for r in log], dtype=float)


def loss_figure(log: list[dict[str, Any]], robots: list[str]) -> Figure:
    fig = Figure(figsize=(4 * len(robots), 5.5), layout="constrained")
    axes = fig.subplots(2, len(robots), squeeze=False)
    x = _col(log, "update")
    critic = _col(log, "critic_loss")
    for j, rb in enumerate(robots):
        a, c = axes[0][j], axes[1][j]
        _curve(a, x, _col(log, f"actor_loss_{rb}"), "#2166ac", "actor loss")
        a.set_title(f"{rb.capitalize()}: actor loss")
        _curve(c, x, critic, "#b2182b", "critic loss")
        if log and "cost_critic_loss" in log[0]:
            _curve(c, x, _col(log, "cost_critic_loss"), "#762a83", "cost critic loss")
            c.legend(fontsize=7)
        c.set_title("critic losses (shared critics)")
        c.set_xlabel("update")
        for ax in (a, c):
            ax.grid(alpha=0.3)
    fig.suptitle("Phase C training losses (paper Fig. 4)")
    return fig


def reward_figure(log: list[dict[str, Any]], robots: list[str]) -> Figure:
    fig = Figure(figsize=(4 * (len(robots) + 1) + 2.2, 3.4), layout="constrained")
    axes = fig.subplots(1, len(robots) + 1, squeeze=False)[0]
    x = _col(log, "update")
    for j, rb in enumerate(robots):
        _curve(axes[j], x, _col(log, f"mean_reward_{rb}"), "#1b7837", "team reward / s")
        axes[j].set_title(f"{rb.capitalize()}: team reward per s of its frames")
        axes[j].set_xlabel("update")
        axes[j].grid(alpha=0.3)
    ax = axes[-1]
    keys = [k for k in (log[0] if log else {}) if k.startswith("lambda_")]
    for i, k in enumerate(keys):
        y = _col(log, k)
        still = not np.any(y)  # a dual that never left 0 would hide under the others: dashed
        ax.plot(x, y, lw=1.4, color=f"C{i}", ls=(0, (4, 2)) if still else "-",
                label=k.removeprefix("lambda_") + (" (0 throughout)" if still else ""))
    ax.set_title("dual variables")
    ax.set_xlabel("update")
    ax.grid(alpha=0.3)
    if keys:  # beside the panel, never over a curve
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle("Phase C mean reward and Lagrangian duals (paper Fig. 5)")
    return fig


def constraints_figure(log: list[dict[str, Any]], robots: list[str], miss_limit: float | None,
                       pipeline_miss_limit: dict[str, float], energy_limit_w: dict[str, float],
                       host_miss_limit: dict[str, float] | None = None) -> Figure:
    """Success per robot and per pipeline, and each constrained quantity against its limit
    (a robot's floor, 1 - its host miss limit, on the success panel)."""
    fig = Figure(figsize=(16, 3.6), layout="constrained")
    ax_r, ax_p, ax_m, ax_e = fig.subplots(1, 4)
    x = _col(log, "update")
    for i, rb in enumerate(robots):
        _curve(ax_r, x, 100 * _col(log, f"success_rate_{rb}"), f"C{i}", rb)
        if rb in (host_miss_limit or {}):
            ax_r.axhline(100 * (1.0 - host_miss_limit[rb]), color=f"C{i}", lw=0.8, ls=(0, (4, 3)),
                         label=f"floor ({rb})")
    pipes = sorted(k.removeprefix("success_rate_") for k in (log[0] if log else {})
                   if k.startswith("success_rate_") and k.removeprefix("success_rate_") not in robots)
    for i, p in enumerate(pipes):
        _curve(ax_p, x, 100 * _col(log, f"success_rate_{p}"), f"C{i + len(robots)}", p)
    _curve(ax_m, x, 100 * _col(log, "miss_rate"), "black", "all frames")
    if miss_limit is not None:
        ax_m.axhline(100 * miss_limit, color="black", lw=0.8, ls=(0, (4, 3)), label="limit (all frames)")
    for i, (p, limit) in enumerate(sorted(pipeline_miss_limit.items())):
        c = f"C{pipes.index(p) + len(robots)}" if p in pipes else f"C{i}"
        _curve(ax_m, x, 100 * (1.0 - _col(log, f"success_rate_{p}")), c, p)
        ax_m.axhline(100 * limit, color=c, lw=0.8, ls=(0, (4, 3)), label=f"limit ({p})")
    for i, rb in enumerate(robots):
        if rb in energy_limit_w:
            _curve(ax_e, x, _col(log, f"energy_w_{rb}") / energy_limit_w[rb], f"C{i}", rb)
    ax_e.axhline(1.0, color="black", lw=0.8, ls=(0, (4, 3)), label="limit")
    titles = ("success per robot (%)", "success per pipeline (%)", "frames missed (%) and the limit",
              "compute power / its limit")
    for ax, title in zip((ax_r, ax_p, ax_m, ax_e), titles, strict=True):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("update")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    for ax in (ax_r, ax_p, ax_m):
        ax.set_ylim(0, 100)
    ax_e.set_ylim(bottom=0)
    fig.suptitle("Phase C: success, and each constraint against its limit (a dual rises while its "
                 "quantity is over the limit)")
    return fig


def offline_figure(log: list[dict[str, Any]], teacher: str | None = None) -> Figure:
    """Phases A and B's losses, and Phase A's agreement with ``teacher``, the scheduler whose
    decisions the dataset holds (the auction's unless ``--dataset`` named another's)."""
    fig = Figure(figsize=(9, 3.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for i, phase in enumerate(("A", "B")):
        rows = [r for r in log if r.get("phase") == phase]
        if rows:
            ax1.plot(_col(rows, "epoch"), _col(rows, "loss"), marker="o", ms=3, color=f"C{i}",
                     label=f"Phase {phase} actor loss")
    a_rows = [r for r in log if r.get("phase") == "A"]
    if a_rows:
        agree = 100 * _col(a_rows, "train_agreement")
        ax2.plot(_col(a_rows, "epoch"), agree, marker="o", ms=3)
        # whole tens around the curve with at least 5 points of margin: a 1-point change over the
        # epochs must not fill the axis and look large
        ax2.set_ylim(max(0.0, 10 * math.floor((float(agree.min()) - 5) / 10)),
                     min(100.0, 10 * math.ceil((float(agree.max()) + 5) / 10)))
    ax1.set_xlabel("epoch")
    ax1.set_title("offline losses")
    ax1.legend(fontsize=8)
    ax2.set_xlabel("epoch")
    ax2.set_title(f"Phase A: agreement on the training rows (%)\nwith {teacher or 'the logged winners'}")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # epochs are whole numbers
    return fig


def training_figures(log: list[dict[str, Any]], offline: list[dict[str, Any]],
                     robots: list[str], limits: dict[str, Any] | None = None,
                     teacher: str | None = None) -> dict[str, bytes]:
    """PNG bytes by file name (only the figures that have data). ``limits``: the duals'
    ``miss_limit``, ``pipeline_miss_limit``, ``energy_limit_w`` and ``host_miss_limit``;
    ``teacher``: the scheduler that made the offline dataset."""
    out = {}
    if log:
        lim = limits or {}
        out["fig4-losses.png"] = _png(loss_figure(log, robots))
        out["fig5-reward-duals.png"] = _png(reward_figure(log, robots))
        out["success-constraints.png"] = _png(constraints_figure(
            log, robots, lim.get("miss_limit"), lim.get("pipeline_miss_limit", {}),
            lim.get("energy_limit_w", {}), lim.get("host_miss_limit", {})))
    if offline:
        out["offline.png"] = _png(offline_figure(offline, teacher))
    return out
