"""What a run writes down: lost stages in the trace, the CSV sinks, the summary's JSON and the
refusal of documents that do not fit."""

from __future__ import annotations

import csv
import json

import pytest

import cohortsim as cs
from cohortsim.core.errors import ConfigError
from cohortsim.kernel.trace import TRACE_COLUMNS, CsvSink, ListSink
from cohortsim.metrics.summary import read_summary


@pytest.fixture(scope="module")
def sprint():
    """fault-sprint on the stage model's profiles, whose crash at seed 0 loses stages of both
    kinds (held, and awarded in a call still open); on the callback model it loses two, held."""
    sc = cs.load_scenario("fault-sprint")
    sc = cs.with_changes(sc, {f"fleet.{m.id}.profile": f"stage/{m.profile}" for m in sc.fleet})
    return cs.run(sc, "auction", seed=0, trace=True)


def test_every_stage_lost_to_the_crash_is_one_trace_row_and_one_reauction(sprint):
    """fault-sprint: husky crashes at 10 s. The stages it held are booked lost at that instant
    (and those awarded to it in a call for bids still open then, as the frame finds out), on
    husky, with nothing served, and each is auctioned again."""
    lost = [r for r in sprint.trace if r["outcome"] == "lost"]
    reauctions = sum(p["reauctions"] for h in sprint.hosts.values() for p in h["pipelines"].values())
    assert len(lost) == reauctions == 6
    assert sum(r["t_end"] == 10.0 for r in lost) == 4
    for r in lost:
        assert r["executor"] == "husky" and r["t_request"] == r["t_start"] == r["t_end"]
        assert 10.0 <= r["t_end"] < 10.05
        assert (r["queue_wait_s"], r["service_s"], r["transfer_s"], r["deadline_met"]) == (0.0, 0.0, 0.0, False)
    done = [r for r in sprint.trace if r["outcome"] == "done"]
    assert len(done) == sprint.stages_executed
    assert set(sprint.trace[0]) == set(TRACE_COLUMNS)


def test_the_csv_sink_writes_the_header_then_each_row(tmp_path):
    path = tmp_path / "t.csv"
    sink = CsvSink(path, ("a", "b"))
    sink((1, "x"))
    sink((2.5, ""))
    sink.close()
    assert path.read_text(encoding="utf-8").splitlines() == ["a,b", "1,x", "2.5,"]
    with path.open(newline="", encoding="utf-8") as fh:
        assert list(csv.reader(fh)) == [["a", "b"], ["1", "x"], ["2.5", ""]]
    mem = ListSink(("a",))
    mem((1,))
    assert mem.columns == ("a",) and mem.rows == [(1,)]


def test_the_summary_json_reads_back_and_a_foreign_document_is_refused(sprint):
    text = sprint.to_json()
    assert text.startswith('{\n  "')  # indented by 2, keys in the summary's order
    assert list(json.loads(text)) == list(sprint.to_dict())
    assert json.loads(sprint.to_json(indent=None)) == json.loads(text)
    assert "\n" not in sprint.to_json(indent=None)
    doc = read_summary(json.loads(text), "s.json")
    assert doc.scheduler == "auction" and doc.seed == 0
    with pytest.raises(ConfigError) as info:
        read_summary([1], "s.json")
    assert info.value.problems == ["s.json: not a run summary (expected a JSON object)"]
    old = json.loads(text) | {"schema_version": 0}
    with pytest.raises(ConfigError) as info:
        read_summary(old, "s.json")
    assert info.value.problems == ["s.json: schema_version 0 is not 2, the version this cohortsim "
                                   "reads: a run summary written by another version"]
    bad = json.loads(text) | {"seed": "zero"}
    with pytest.raises(ConfigError) as info:
        read_summary(bad, "s.json")
    assert str(info.value) == "s.json: seed: must be an integer (got 'zero')"
