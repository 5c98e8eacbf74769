"""The whole run summary of two short runs, pinned: every key, every count exactly and every float
to 1e-9, the timelines and the event log included. Re-record with
``python -m tests.metrics.test_summary`` only when results move on purpose (as the kernel golden)."""

from __future__ import annotations

import json
from typing import Any

import cohortsim as cs
from tests.jsondiff import differences
from tests.paths import DATA

GOLDEN = DATA / "summary-golden.json"
UNPINNED = ("wall_time_s", "cohortsim_version")  # the machine's time, and the release


def document() -> dict[str, Any]:
    """Two short runs: ad hoc with a crash, a join and a leave; and one behind an access point."""
    runs = {"fault-sprint": cs.run("fault-sprint", "auction", seed=2, duration_s=40.0),
            "paper-3robots": cs.run("paper-3robots", "local", seed=0, duration_s=20.0)}
    return {name: {k: v for k, v in s.to_dict().items() if k not in UNPINNED} for name, s in runs.items()}


def test_the_summary_is_the_recorded_document():
    got = json.loads(json.dumps(document()))  # as written to summary.json
    assert differences(got, json.loads(GOLDEN.read_text())) == []


if __name__ == "__main__":
    GOLDEN.write_text(json.dumps(document(), indent=1) + "\n")
    print(f"wrote {GOLDEN}")
