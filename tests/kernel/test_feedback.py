"""What a scheduler hears back: one ``on_stage_done`` record per executed stage (the trace row's
numbers, under the names the plugin contract gives), one ``on_frame_done`` record per finished
frame (NaN latency for a frame that did not complete), the deadline met at exactly the deadline,
and a hook that raises named in one line."""

from __future__ import annotations

import math

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario, with_changes
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink
from cohortsim.kernel.world import World
from cohortsim.protocol.registry import SchedulerError
from tests.conftest import textbook_profile, write_profile


class _Listens(cs.Scheduler):
    """Runs every stage on its host and keeps what it is told."""

    def __init__(self) -> None:
        super().__init__()
        self.stages: list[dict] = []
        self.frames: list[dict] = []

    def bids(self, request, bidders):
        return [0.0 if b.is_host else math.inf for b in bidders]

    def on_stage_done(self, record):
        self.stages.append(record)

    def on_frame_done(self, outcome):
        self.frames.append(dict(outcome, heard_at=self.now()))

    def start(self, ctx):
        self.now = ctx.now


# the trace's columns that a stage record repeats, under the same names
SHARED = ("frame_id", "host", "pipeline", "stage", "executor", "processor", "t_request", "t_start",
          "t_end", "queue_wait_s", "service_s", "transfer_s", "deadline_met")


def test_each_executed_stage_and_finished_frame_is_reported_once_with_the_records_numbers():
    sc = with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 12.0})  # husky crashes at 10 s
    trace, listens = ListSink(TRACE_COLUMNS), _Listens()
    world = World(sc, listens, 0, trace=trace)
    world.run()
    rows = trace.records()
    done = [row for row in rows if row["outcome"] == "done"]
    assert len(listens.stages) == len(done) == world.collector.stages_executed > 100
    for record, row in zip(listens.stages, done, strict=True):
        assert {k: record[k] for k in SHARED} == {k: row[k] for k in SHARED}
        assert set(record) == {*SHARED, "stage_index"}
        (pipeline,) = [p for p in sc.member(record["host"]).pipelines if p.name == record["pipeline"]]
        assert pipeline.stages[record["stage_index"]] == record["stage"]
    outcomes = {f["outcome"] for f in listens.frames}
    assert {"completed", "failed"} <= outcomes  # the crash fails husky's frames in flight
    for f in listens.frames:
        assert set(f) == {"frame_id", "host", "pipeline", "outcome", "latency_s", "success", "t", "heard_at"}
        assert f["t"] == f["heard_at"]
        if f["outcome"] == "completed":
            assert 0.0 < f["latency_s"] <= f["t"]
        else:
            assert math.isnan(f["latency_s"]) and f["success"] is False
    stats = world.collector
    completed = sum(p.completed for p in stats.pipelines.values())
    assert sum(f["outcome"] == "completed" for f in listens.frames) == completed


def test_a_stage_that_ends_exactly_at_the_deadline_meets_it(tmp_path):
    """A 1 s deterministic stage, run locally the moment its frame arrives, with a 1 s budget: it
    ends at the deadline itself, and that is on time."""
    profile = write_profile(tmp_path, textbook_profile({"kind": "deterministic", "value_s": 1.0}))
    sc = validate_scenario({
        "name": "on-the-line", "duration_s": 2.0, "area": {"width_m": 10, "height_m": 10},
        "network": {"topology": "access_point", "access_point_position_m": [5, 5]},
        "fleet": [{"id": "dev", "profile": profile, "role": "host", "position_m": [5, 5],
                   "pipelines": [{"name": "p", "stages": ["yolo"], "fps": 0.5, "arrival": "periodic",
                                  "latency_budget_s": 1.0}]}]})
    trace, listens = ListSink(TRACE_COLUMNS), _Listens()
    World(sc, listens, 0, trace=trace).run()
    record, (frame,) = listens.stages[0], listens.frames
    assert record["t_end"] == record["t_request"] + 1.0 and frame["latency_s"] == 1.0
    assert record["deadline_met"] is True and frame["success"] is True
    assert trace.rows[0][TRACE_COLUMNS.index("deadline_met")] is True


class _RaisesIn(_Listens):
    def __init__(self, hook: str) -> None:
        super().__init__()
        self.hook = hook

    def on_stage_done(self, record):
        if self.hook == "on_stage_done":
            raise KeyError("t_end")

    def on_frame_done(self, outcome):
        if self.hook == "on_frame_done":
            raise ZeroDivisionError("no frames yet")


@pytest.mark.parametrize("hook, what", [("on_stage_done", "KeyError: 't_end'"),
                                        ("on_frame_done", "ZeroDivisionError: no frames yet")])
def test_a_feedback_hook_that_raises_stops_the_run_naming_the_hook_and_its_line(hook, what):
    scheduler = _RaisesIn(hook)
    world = World(with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 3.0}), scheduler, 0)
    with pytest.raises(SchedulerError) as info:
        world.run()
    method = getattr(_RaisesIn, hook)
    line = method.__code__.co_firstlineno + 2
    assert str(info.value) == (f"scheduler '_RaisesIn' ({__name__}._RaisesIn) failed in {hook}() at "
                               f"{__file__}:{line} in {hook}(): {what}")
