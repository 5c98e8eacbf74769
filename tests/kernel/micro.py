"""The micro golden: everything a few short runs hand to their observers, pinned value by value.

``tests.golden`` pins what a summary says. This pins what the kernel *does*, one record at a
time, for runs of a few simulated seconds: every trace row, every telemetry row, the membership
log, the per-device timelines, the arguments of the stage, frame and arrival hooks, the records
a scheduler's ``on_stage_done`` / ``on_frame_done`` receive, and the times ``progress`` is
called at. Each case takes a few tens of milliseconds, so in a mutation run it is the first
kernel test to run and the one that kills most kernel mutants.

Re-record only in a commit that moves results on purpose, and say why in that commit:

    python -m tests.kernel.micro --record
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import cohortsim as cs
from cohortsim.config.loading import with_changes
from cohortsim.kernel.telemetry import TELEMETRY_COLUMNS
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink
from cohortsim.kernel.world import World
from cohortsim.protocol.registry import make_scheduler

PATH = Path(__file__).parent.parent / "data" / "kernel-golden-micro.json"
CHUNKS = 7

CASES: dict[str, tuple[str, str, int, dict[str, Any]]] = {
    # husky crashes at 10 s; its lost stages are re-auctioned; the laptop joins at 15 s
    "fault-sprint auction 0": ("fault-sprint", "auction", 0, {"duration_s": 16.0}),
    # the same under local: nothing offloaded, the host's own queue
    "fault-sprint local 1": ("fault-sprint", "local", 1, {"duration_s": 12.0}),
    # a planner that places stages ahead of the calls, on four devices
    "paper-4devices ga 1": ("paper-4devices", "ga", 1, {"duration_s": 6.0}),
    # a shared channel that queues airtime
    "congested-channel auction 0": ("congested-channel", "auction", 0, {"duration_s": 6.0}),
    # random failures and repairs (MTBF shortened so that three happen within 40 s)
    "fault-storm auction 3": ("fault-storm", "auction", 3, {
        "duration_s": 40.0, "faults.random": [{"device": "*", "mtbf_s": 60.0, "mttr_s": 5.0}]}),
    # a battery cutoff at 13.3 s (a pack of 0.25 Wh), then the laptop joins
    "jackal-battery-dies auction 0": ("jackal-battery-dies", "auction", 0, {
        "duration_s": 16.0, "fleet.jackal.battery.capacity_wh": 0.25,
        "faults.scheduled": [{"at_s": 14.5, "kind": "join", "device": "laptop"}]}),
    # Spot walks out of radio range (leave:out-of-range at 28 s) and back (join:in-range at 88 s)
    "spot-out-of-range auction 0": ("spot-out-of-range", "auction", 0, {"duration_s": 90.0}),
}
LIGHT = {"spot-out-of-range auction 0", "fault-storm auction 3"}
"""Long cases whose per-stage records would make the file large: only their telemetry, events
and summary are kept."""


def _num(x: Any) -> Any:
    """JSON has no NaN: a NaN latency (a frame that did not complete) is written as null.
    """
    return None if isinstance(x, float) and math.isnan(x) else x


def _rounded(x: Any) -> Any:
    """Floats kept to 12 significant digits in the file: plenty for a comparison at 1e-9."""
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_rounded(v) for v in x]
    return float(f"{x:.12g}") if isinstance(x, float) else x


def _row(values: tuple | list) -> list[Any]:
    return [_num(v) for v in values]


def record(scenario: str, scheduler: str, seed: int, changes: dict[str, Any]) -> dict[str, Any]:
    """Run one case with every observer attached and return what each one saw."""
    sc = with_changes(cs.load_scenario(scenario), changes)
    seen: dict[str, list] = {"stage_done": [], "frame_done": []}
    base = type(make_scheduler(scheduler))

    class Recording(base):  # type: ignore[misc, valid-type]
        """The named scheduler, also writing down the feedback the kernel hands it."""

        def on_stage_done(self, rec: dict[str, Any]) -> None:
            seen["stage_done"].append({k: _num(v) for k, v in rec.items()})
            super().on_stage_done(rec)

        def on_frame_done(self, rec: dict[str, Any]) -> None:
            seen["frame_done"].append({k: _num(v) for k, v in rec.items()})
            super().on_frame_done(rec)

    Recording.name = base.name
    trace, telemetry = ListSink(TRACE_COLUMNS), ListSink(TELEMETRY_COLUMNS)
    world = World(sc, Recording(), seed, trace=trace, telemetry=telemetry, base_dir=sc.base_dir)
    hooks: dict[str, list] = {"stage": [], "frame": [], "arrival": []}
    world.stage_hook = lambda frame, i, winner, t_req, t_e: hooks["stage"].append(
        [frame.id, i, winner.id, t_req, t_e])
    world.frame_hook = lambda src, frame, outcome, latency, success: hooks["frame"].append(
        [src.host.id, src.pipeline, frame.id if frame is not None else None, outcome, _num(latency),
         success])
    world.arrival_hook = lambda host, pipeline, t: hooks["arrival"].append([host, pipeline, t])
    progress: list[float] = []
    world.run(progress=progress.append, chunks=CHUNKS)
    summary = cs.summarize(world)
    out = {
        "trace": [_row(r) for r in trace.rows], "telemetry": [_row(r) for r in telemetry.rows],
        "events": [list(e) for e in world.events], "timeline": world.device_timeline,
        "hooks": hooks, "feedback": seen, "progress": progress,
        "summary": json.loads(summary.to_json(indent=None)),
    }
    return out


def golden_part(name: str, run: dict[str, Any]) -> dict[str, Any]:
    """What the file keeps of a run: all but the stage hook and the stage feedback, which
    repeat the trace (``test_micro_golden`` checks them against it); light cases keep less."""
    keep = {k: v for k, v in run.items() if k not in ("feedback",)}
    keep["hooks"] = {k: v for k, v in run["hooks"].items() if k != "stage"}
    if name in LIGHT:
        for key in ("trace", "timeline", "hooks"):
            del keep[key]
    return _rounded(keep)


def main(argv: list[str]) -> int:
    if argv != ["--record"]:
        print("usage: python -m tests.kernel.micro --record", file=sys.stderr)
        return 2
    golden = {name: golden_part(name, record(*case)) for name, case in CASES.items()}
    PATH.write_text(json.dumps(golden, separators=(",", ":")) + "\n", encoding="utf-8")
    print(f"wrote {PATH} ({PATH.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
