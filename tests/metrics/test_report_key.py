"""What the terminal says around its tables: the key that defines success, the event log of a
run, and the last line of a comparison, which names the figures it wrote."""

from __future__ import annotations

from pathlib import Path

from cohortsim.cli.compare import figures_line
from cohortsim.metrics.report import EVENTS_SHOWN, comparison_key, event_lines


def test_the_event_log_shows_the_first_events_and_counts_the_rest():
    events = [[1.5 * i, f"dev{i % 3}", "fail" if i % 2 else "repair"] for i in range(EVENTS_SHOWN + 5)]
    lines = event_lines(events)
    assert len(lines) == EVENTS_SHOWN + 1
    assert lines[0] == "      0.0 s  dev0         repair"
    assert lines[3] == "      4.5 s  dev0         fail"
    assert lines[-1].startswith("... and 5 more")
    assert event_lines(events[:3]) == lines[:3]  # nothing is counted when everything is shown
    assert event_lines([]) == []


def test_the_comparison_key_names_each_pipelines_budget_and_defines_success():
    pipe = {"fps": 2.0, "latency_p50_s": 1.0, "latency_p95_s": 1.5, "success_rate": 0.2, "fps_goal": 4.0}
    data = {"table": [{"pipelines": {"clip": {**pipe, "latency_budget_s": 1.8},
                                     "sam": {**pipe, "latency_budget_s": 2.5}}},
                      {"pipelines": {"clip": {**pipe, "latency_budget_s": 1.2}}}]}
    key = comparison_key(data["table"])
    assert "Latency budgets: clip 1.2/1.8 s, sam 2.5 s." in key
    assert key.startswith("success: frames that finished within their latency budget while their "
                          "pipeline kept its FPS goal")


def test_the_last_line_names_the_figures_that_are_there(tmp_path: Path):
    for stem in ("success", "energy", "timeline-auction"):
        (tmp_path / f"{stem}.png").write_bytes(b"")
        (tmp_path / f"{stem}.svg").write_bytes(b"")
    line = figures_line(tmp_path)
    assert f"the figures energy, success, timeline-auction (PNG + SVG); `cohortsim report {tmp_path}`" in line
