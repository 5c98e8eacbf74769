"""Short runs pinned record by record (``tests.kernel.micro``): the trace, telemetry, events,
timelines, frame-hook arguments and progress calls of each case, and the stage hook and the
scheduler feedback checked against the trace they must repeat, all in the test that runs it."""

from __future__ import annotations

import json
import math

import pytest

from tests.jsondiff import differences
from tests.kernel.micro import CASES, CHUNKS, LIGHT, PATH, golden_part, record

GOLDEN = json.loads(PATH.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def runs() -> dict[str, dict]:
    """Each case run once per session. Not a module-level cache: a mutation run forks its
    mutants from a process that has run the tests once, and a cache would hand them the
    results of the unmutated code."""
    return {}


@pytest.fixture
def run(runs):  # noqa: ANN001, ANN201
    def get(name: str) -> dict:
        if name not in runs:
            runs[name] = json.loads(json.dumps(record(*CASES[name])))  # tuples to lists, NaN to null
        return runs[name]
    return get


def test_the_micro_golden_covers_every_case():
    assert sorted(GOLDEN) == sorted(CASES)


@pytest.mark.parametrize("name", list(CASES))
def test_a_short_run_hands_its_observers_the_recorded_values(name, run):
    """The recorded values, and (for the cases that keep them) the stage hook, the scheduler
    feedback and the frame hook against the trace and the summary. All in the one test that
    runs the case: mutmut maps a test to the functions it calls, and the tests that reuse a
    session's run would not be given the mutants of the code that made it."""
    got = run(name)
    off = differences(golden_part(name, got), GOLDEN[name])
    assert not off, f"{name} moved: " + "; ".join(off[:8])
    end = CASES[name][3]["duration_s"]  # progress: once per chunk, up to the end
    assert got["progress"] == pytest.approx([end * k / CHUNKS for k in range(1, CHUNKS + 1)])
    if name not in LIGHT:
        stage_hook_and_feedback_repeat_the_trace(got)
        frame_feedback_repeats_the_frame_hook_and_adds_up_to_the_summary(got)


def stage_hook_and_feedback_repeat_the_trace(g: dict) -> None:
    """Each executed stage is one trace row, one stage-hook call and one on_stage_done record,
    with the same frame, executor and times."""
    done = [r for r in g["trace"] if r[12] == "done"]
    assert len(done) == len(g["hooks"]["stage"]) == len(g["feedback"]["stage_done"]) > 0
    for row, hook, fb in zip(done, g["hooks"]["stage"], g["feedback"]["stage_done"], strict=True):
        fid, host, pipeline, stage, executor, t_req, t_s, t_e, wait, service, transfer, met, _, proc, *phases = row
        assert hook == [fid, fb["stage_index"], executor, t_req, t_e]
        assert (fb["frame_id"], fb["host"], fb["pipeline"], fb["stage"], fb["executor"], fb["processor"]) == (
            fid, host, pipeline, stage, executor, proc)
        assert proc in ("gpu", "cpu")
        assert (fb["t_request"], fb["t_start"], fb["t_end"], fb["deadline_met"]) == (t_req, t_s, t_e, met)
        assert (fb["queue_wait_s"], fb["service_s"], fb["transfer_s"]) == (wait, service, transfer)
        assert math.isclose(service, t_e - t_s, abs_tol=1e-12) and wait >= 0.0 and transfer >= 0.0
        assert len(phases) == 5 and min(phases) >= 0.0 and math.isclose(sum(phases), service, abs_tol=1e-12)


def frame_feedback_repeats_the_frame_hook_and_adds_up_to_the_summary(g: dict) -> None:
    frames, feedback = g["hooks"]["frame"], g["feedback"]["frame_done"]
    assert len(frames) == len(feedback) > 0
    for hook, fb in zip(frames, feedback, strict=True):
        assert hook == [fb["host"], fb["pipeline"], fb["frame_id"], fb["outcome"], fb["latency_s"],
                        fb["success"]]
        assert (fb["latency_s"] is None) == (fb["outcome"] != "completed")
        assert (fb["frame_id"] is None) == (fb["outcome"] == "dropped")
        assert fb["success"] is False or fb["outcome"] == "completed"
    for host, entry in g["summary"]["hosts"].items():
        for pipeline, p in entry["pipelines"].items():
            mine = [fb for fb in feedback if (fb["host"], fb["pipeline"]) == (host, pipeline)]
            for outcome in ("completed", "failed", "dropped"):
                assert sum(fb["outcome"] == outcome for fb in mine) == p[outcome]
            assert sum(fb["success"] for fb in mine) == p["successes"]
            arrivals = [a for a in g["hooks"]["arrival"] if a[:2] == [host, pipeline]]
            assert len(arrivals) >= p["generated"]  # arrivals are drawn while a host is down too
