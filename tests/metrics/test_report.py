"""The terminal report of a run, pinned as text: its columns, their order and alignment, and
each number's format. Re-record with ``python -m tests.metrics.test_report`` when the report
changes on purpose."""

from __future__ import annotations

import dataclasses
import io

from rich.console import Console

import cohortsim as cs
from cohortsim.metrics.report import print_summary
from tests.paths import DATA

GOLDEN = DATA / "report-golden.txt"


def rendered() -> str:
    s = cs.run("fault-sprint", "auction", seed=0, duration_s=30.0)
    s = dataclasses.replace(s, wall_time_s=1.25)  # the one field that is not reproducible
    out = io.StringIO()
    print_summary(s, Console(file=out, width=160, color_system=None))
    return out.getvalue()


def test_the_report_is_the_recorded_text():
    assert rendered() == GOLDEN.read_text()


if __name__ == "__main__":
    GOLDEN.write_text(rendered())
    print(f"wrote {GOLDEN}")
