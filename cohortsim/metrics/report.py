"""Human-readable output of a summary (rich tables; the only place metrics meet the terminal)."""

from __future__ import annotations

import sys
from typing import Any

from rich.console import Console
from rich.table import Table

from cohortsim.metrics.summary import Summary

PIPELINE_COLUMNS = ("host", "pipeline", "success %", "FPS (goal)", "p50 s", "p95 s", "generated",
                    "completed", "dropped", "failed", "late", "re-auctions", "offload %")
DEVICE_COLUMNS = ("device", "profile", "CPU %", "GPU %", "stages run", "compute Wh", "SoC drop %",
                  "mean W", "failures")


COMPARISON_COLUMNS = ("robot", "scheduler", "success %", "± 95 % CI", "FPS / goal", "latency p50/p95 s",
                      "offload %", "CPU %", "GPU %", "compute Wh", "SoC drop %")


def comparison_rows(table: list[dict[str, Any]]) -> list[list[str]]:
    """A comparison's table (``Comparison.table()``) as text, one row per robot and scheduler:
    the terminal's table and the report page's, with the same formats."""
    rows = []
    for r in table:
        ci = r["success_ci95_pct"]
        pipes = r["pipelines"].items()
        rows.append([r["host"], r["scheduler"], f"{r['success_pct']:.1f}", "" if ci != ci else f"{ci:.1f}",
                     " · ".join(f"{n} {p['fps']:.2f}/{p['fps_goal']:g}" for n, p in pipes),
                     " · ".join(f"{n} {p['latency_p50_s']:.2f}/{p['latency_p95_s']:.2f}" for n, p in pipes),
                     f"{r['offload_pct']:.1f}", f"{r['cpu_pct']:.1f}", f"{r['gpu_pct']:.1f}",
                     f"{r['energy_wh']:.1f}", f"{r['soc_drop_pct']:.1f}"])
    return rows


def comparison_key(table: list[dict[str, Any]]) -> str:
    """What the comparison table's columns mean: the table alone does not say what "success"
    is, and a pipeline can complete most frames and still succeed on few."""
    budgets: dict[str, set[float]] = {}
    for r in table:
        for n, p in r["pipelines"].items():
            budgets.setdefault(n, set()).add(p["latency_budget_s"])
    budget = ", ".join(f"{n} {'/'.join(f'{b:g}' for b in sorted(bs))} s" for n, bs in budgets.items())
    return ("success: frames that finished within their latency budget while their pipeline kept "
            "its FPS goal over its trailing window (fps_window_s, 2 s by default), over all frames that "
            f"ended (completed, dropped or failed); mean over seeds, ± the 95 % CI from 2 seeds on. "
            f"Latency budgets: {budget}. FPS: completed frames per second / the goal. offload: the "
            "host's stages run elsewhere. compute Wh: CPU, GPU and payload energy (the SoC also pays "
            "radio, platform and motion). `cohortsim metrics` defines every metric.")


def event_time(t: float) -> str:
    """An event's clock time as the terminal and the report page show it."""
    return f"{t:.1f} s"


def pipeline_rows(hosts: dict[str, Any]) -> list[list[str]]:
    """The per-pipeline table of a summary's ``hosts`` as text, with an ``all`` row per host
    (the terminal's table and the report page's)."""
    rows = []
    for host, h in hosts.items():
        for name, p in h["pipelines"].items():
            rows.append([host, name, f"{100 * p['success_rate']:.1f}", f"{p['fps']:.2f} ({p['fps_goal']:g})",
                         f"{p['latency_p50_s']:.2f}", f"{p['latency_p95_s']:.2f}", str(p["generated"]),
                         str(p["completed"]), str(p["dropped"]), str(p["failed"]), str(p["deadline_misses"]),
                         str(p["reauctions"]), f"{100 * p['offload_share']:.1f}"])
        rows.append([host, "all", f"{100 * h['success_rate']:.1f}", *[""] * (len(PIPELINE_COLUMNS) - 3)])
    return rows


def device_rows(devices: dict[str, Any]) -> list[list[str]]:
    """The per-device table of a summary's ``devices`` as text."""
    return [[dev, d["profile"], f"{100 * d['cpu_util']:.1f}", f"{100 * d['gpu_util']:.1f}", str(d["stages_run"]),
             f"{d['energy_wh']:.1f}", f"{d['soc_drop_pct']:.1f}", f"{d['mean_power_w']:.0f}", str(d["failures"])]
            for dev, d in devices.items()]


def summary_tables(s: Summary) -> list[Table]:
    """A per-pipeline QoS table and a per-device resource table."""
    qos = Table(title=f"{s.scenario} | scheduler {s.scheduler} | seed {s.seed} | "
                      f"{s.sim_time_s:g} s simulated in {s.wall_time_s:.1f} s")
    for col in PIPELINE_COLUMNS:
        qos.add_column(col, justify="right" if col not in ("host", "pipeline") else "left")
    for row in pipeline_rows(s.hosts):
        if row[1] == "all":  # the host's success over its pipelines: the paper's number
            row = [row[0], "[bold]all", f"[bold]{row[2]}", *row[3:]]
        qos.add_row(*row)
    res = Table(title="devices")
    for col in DEVICE_COLUMNS:
        res.add_column(col, justify="right" if col not in ("device", "profile") else "left")
    for row in device_rows(s.devices):
        res.add_row(*row)
    return [qos, res]


def print_summary(s: Summary, console: Console | None = None) -> None:
    # piped (a file, a CI log), rich would cut the tables at 80 columns
    console = console or Console(width=None if sys.stdout.isatty() else 200)
    for t in summary_tables(s):
        console.print(t)
    n = s.network
    console.print(f"network: {n['bytes_moved'] / 1e6:.1f} MB moved, {n['control_messages']} control "
                  f"messages, {n['auctions']} auctions")
    console.print(RUN_KEY, style="dim", highlight=False, markup=False)
    print_events(s.events, console)


RUN_KEY = ("success: frames that finished within their latency budget while their pipeline kept "
           "its FPS goal over its trailing window (fps_window_s, 2 s by default), over the frames that "
           "ended (completed + dropped + failed). A completed frame can fail both ways: late (after "
           "its budget) or on time while the pipeline was below its goal. compute Wh: CPU, GPU and "
           "payload (the SoC also pays radio, platform and motion). `cohortsim metrics` defines "
           "every metric.")
EVENTS_SHOWN = 20


def event_lines(events: list[list[Any]], shown: int = EVENTS_SHOWN) -> list[str]:
    """The run's membership events (crash, battery cutoff, repair, join, leave, out of range and
    back), one line each, the first ``shown`` of them and a count of the rest."""
    lines = [f"{event_time(t):>11}  {dev:<12} {kind}" for t, dev, kind in events[:shown]]
    if len(events) > shown:
        lines.append(f"... and {len(events) - shown} more (summary.json's \"events\", or the report page)")
    return lines


def print_events(events: list[list[Any]], console: Console) -> None:
    console.print(f"events: {len(events)}" if events else "events: none", highlight=False)
    for line in event_lines(events):
        console.print(line, highlight=False, markup=False)
