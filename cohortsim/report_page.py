"""One self-contained HTML page for a run folder or a compare folder (``cohortsim report``).

Everything is inside the file: the style sheet, every figure as an embedded PNG, the tables,
the event log, the resolved scenario and the command that made the folder. It opens from disk
with no server and no network (the page links nothing outside itself).
"""

from __future__ import annotations

import base64
import csv
import html
import json
from pathlib import Path
from typing import Any

from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.core.version import __version__
from cohortsim.metrics.report import (
    COMPARISON_COLUMNS,
    DEVICE_COLUMNS,
    PIPELINE_COLUMNS,
    comparison_key,
    comparison_rows,
    device_rows,
    event_time,
    pipeline_rows,
)
from cohortsim.metrics.summary import read_summary

STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 2rem auto; max-width: 72rem; padding: 0 1rem;
       color: #222; }
h1 { font-size: 1.6rem; margin-bottom: 0.2rem; } h2 { margin-top: 2.2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.6rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.55rem; text-align: right; }
th { background: #f3f3f3; } td.text, th.text { text-align: left; }
p.key { font-size: 0.85em; color: #555; max-width: 60em; }
figure { margin: 1.2rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.9rem; }
pre { background: #f7f7f7; padding: 0.8rem; overflow-x: auto; font-size: 0.8rem; }
code.command { background: #f3f3f3; padding: 0.15rem 0.4rem; }
nav a { margin-right: 1rem; }
"""

CAPTIONS = {
    "success": "Success per robot and scheduler: frames on time while the pipeline kept its frame-rate goal.",
    "offload": "Share of each host's stages run on another device.",
    "energy": "State of charge over the mission, one panel per robot, and compute energy per scheduler.",
    "timeline": "Frame rate and latency over time per robot, with the goals, the budget and every event.",
    "fleet-map": "Where each device went, coloured by its link quality, with every event where it happened.",
    "latency-breakdown": "Where a frame's time goes: bid window, input transfer, executor wait, then the callback's phases (deserialize, pre-process, kernels, post-process, serialize).",
    "latency-over-time": "The latency breakdown over time: the same parts per frame, stacked, in bins of the frames' start times, so a queue that builds shows as a growing band.",
    "channel": "The shared Wi-Fi channel: share of time on air, and the airtime queued (what a new "
               "transfer waits), against the latency budget.",
}


def _caption(stem: str) -> str:
    for key, text in CAPTIONS.items():
        if stem == key or stem.startswith(key + "-"):
            who = stem[len(key) + 1:]
            return f"{text}{f' ({who})' if who else ''}"
    return stem


def _table(header: list[str], rows: list[list[Any]], text_cols: int = 1) -> str:
    def cell(tag: str, i: int, v: Any) -> str:
        cls = ' class="text"' if i < text_cols else ""
        if isinstance(v, float):
            v = f"{v:.3g}" if abs(v) < 1e4 else f"{v:,.0f}"
        return f"<{tag}{cls}>{html.escape(str(v))}</{tag}>"
    head = "".join(cell("th", i, h) for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(cell("td", i, v) for i, v in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _run_tables(s: dict[str, Any]) -> str:
    """The terminal report's two tables (``metrics.report``), as HTML."""

    n = s["network"]
    net = (f"<p>Network: {n['bytes_moved'] / 1e6:.1f} MB moved, {n['control_messages']:,} control "
           f"messages, {n['auctions']:,} auctions.</p>")
    qos = _table(list(PIPELINE_COLUMNS), pipeline_rows(s["hosts"]), text_cols=2)
    dev = _table(list(DEVICE_COLUMNS), device_rows(s["devices"]), text_cols=2)
    return f"<h3>Per pipeline</h3>{qos}<h3>Per device</h3>{dev}{net}"


def _compare_table(data: dict[str, Any]) -> str:
    """The terminal's comparison table (``metrics.report``), its seeds and its key."""
    n = len(data["seeds"])
    note = (f"<p>Mean of {n} seeds {data['seeds']}; ± is the half-width of the 95 % confidence interval.</p>"
            if n > 1 else f"<p>One seed ({data['seeds'][0]}): no confidence interval.</p>")
    key = f"<p class=\"key\">{html.escape(comparison_key(data['table']))}</p>"
    return note + _table(list(COMPARISON_COLUMNS), comparison_rows(data["table"]), text_cols=2) + key


def _events(events: list[list[Any]]) -> str:
    if not events:
        return "<p>No membership events: every device stayed up and in range.</p>"
    return _table(["t", "device", "event"], [[event_time(t), d, k] for t, d, k in events], text_cols=0)


def _order(png: Path) -> tuple[int, str]:
    """Figures in reading order: the headline bars, then time, place and the breakdown."""
    keys = ("success", "offload", "energy", "timeline", "latency-breakdown", "latency-over-time", "channel", "fleet-map")
    rank = next((i for i, k in enumerate(keys) if png.stem == k or png.stem.startswith(k + "-")), len(keys))
    return rank, png.stem


def _figures(folder: Path) -> str:
    out = []
    for png in sorted(folder.glob("*.png"), key=_order):
        data = base64.b64encode(png.read_bytes()).decode()
        out.append(f'<figure id="fig-{html.escape(png.stem)}"><img alt="{html.escape(png.stem)}" '
                   f'src="data:image/png;base64,{data}"><figcaption><b>{html.escape(png.stem)}</b>: '
                   f"{html.escape(_caption(png.stem))}</figcaption></figure>")
    return "".join(out) or "<p>No figures in this folder (run <code>cohortsim plot</code> on it).</p>"


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError([f"{path}: cannot read it as JSON ({exc.__class__.__name__})"]) from None


def build_report(folder: Path) -> str:
    """The page's HTML for ``folder`` (written by ``run --out`` or ``compare --out``)."""

    folder = Path(folder)
    if (folder / "results.json").is_file():
        data = _read_json(folder / "results.json")
        for sched, runs in data.get("results", {}).items():
            for i, summary in enumerate(runs):
                read_summary(summary, f"{folder / 'results.json'}: results.{sched}[{i}]")
        kind, title = "comparison", f"{data['scenario']}: {', '.join(data['results'])}"
        tables = _compare_table(data)
        first = next(iter(data["results"].values()))[0]
        events = first["events"]
        events_note = f"<p>From {first['scheduler']}, seed {first['seed']}.</p>"
    elif (folder / "summary.json").is_file():
        first = _read_json(folder / "summary.json")
        read_summary(first, str(folder / "summary.json"))
        kind, title = "run", f"{first['scenario']} / {first['scheduler']} / seed {first['seed']}"
        tables, events, events_note = _run_tables(first), first["events"], ""
    else:
        raise ConfigError([f"{folder}: no results.json or summary.json (give a folder written by "
                           "`cohortsim compare --out` or `cohortsim run --out`)"])
    command = (folder / "command.txt").read_text(encoding="utf-8").strip() if (folder / "command.txt").is_file() \
        else "(not recorded)"
    scenario = (folder / "scenario.yaml").read_text(encoding="utf-8") if (folder / "scenario.yaml").is_file() \
        else "(not in this folder)"
    trace_rows = ""
    if kind == "run" and (folder / "trace.csv").is_file():
        with (folder / "trace.csv").open(newline="", encoding="utf-8") as fh:
            n = sum(1 for _ in csv.reader(fh)) - 1
        trace_rows = f"<p>The folder's <code>trace.csv</code> has {n:,} stage records.</p>"

    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>cohortsim {kind}: {html.escape(title)}</title><style>{STYLE}</style></head>
<body>
<h1>cohortsim {kind}: {html.escape(title)}</h1>
<p>Made by <code class="command">{html.escape(command)}</code> with cohortsim {__version__}.</p>
<nav><a href="#tables">Tables</a><a href="#figures">Figures</a><a href="#events">Events</a><a href="#scenario">Scenario</a></nav>
<h2 id="tables">Tables</h2>{tables}{trace_rows}
<h2 id="figures">Figures</h2>{_figures(folder)}
<h2 id="events">Event log</h2>{events_note}{_events(events)}
<h2 id="scenario">The resolved scenario</h2><pre>{html.escape(scenario)}</pre>
</body></html>
"""


def write_report(folder: Path, out: Path | None = None) -> Path:
    """Write the page (``folder/report.html`` unless ``out``), atomically; returns its path."""
    page = build_report(folder)
    target = Path(out) if out is not None else Path(folder) / "report.html"
    atomic.write_text(target, page)
    return target
