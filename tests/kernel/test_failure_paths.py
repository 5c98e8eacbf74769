"""The frame's rare paths, each staged on purpose with scheduled crashes: a stage lost twice, an
executor and the host crashing at the same instant, a stage nobody can run, and the input of a
stage lost with its holder while the stage's bids are out.

The fleet: a host and two executors of one textbook profile (deterministic 2 s stages, no
shadowing), side by side; one frame every 10 s from t = 9.02 s (seed 0); a scheduler that
picks executors by a fixed preference. Crash times are read off the fault-free run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario, with_changes
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink
from cohortsim.kernel.world import World
from tests.conftest import textbook_profile, write_profile


class _Prefers(cs.Scheduler):
    """Stage i goes to the first device of ``order[i]`` (else of ``order[-1]``) that bids."""

    def __init__(self, order: tuple[tuple[str, ...], ...] = (("e1", "e2", "host"),)) -> None:
        super().__init__()
        self.order = order

    def bids(self, request, bidders):
        order = self.order[min(request.stage_index, len(self.order) - 1)]
        return [float(order.index(b.device.id)) for b in bidders]


def _scenario(tmp_path: Path, stages: tuple[str, ...] = ("yolo",), host_ram_mb: float = 16000.0,
              faults: list[dict[str, Any]] | None = None) -> cs.Scenario:
    profile = textbook_profile({"kind": "deterministic", "value_s": 2.0})
    for stage in stages:
        profile["stages"][stage] = dict(profile["stages"]["yolo"])
    path = write_profile(tmp_path, profile)
    profile["compute"]["ram_mb"] = host_ram_mb
    host_path = write_profile(tmp_path, profile, "host-profile")
    fleet = [{"id": "host", "profile": host_path, "role": "host", "position_m": [5, 5],
              "pipelines": [{"name": "p", "stages": list(stages), "fps": 0.1, "arrival": "periodic",
                             "latency_budget_s": 100.0}]}]
    fleet += [{"id": f"e{k}", "profile": path, "role": "executor", "position_m": [5, 5 + k]} for k in (1, 2)]
    return validate_scenario({
        "name": "staged", "duration_s": 16.0, "area": {"width_m": 10, "height_m": 10},
        "network": {"topology": "access_point", "access_point_position_m": [5, 5],
                    "shadowing": {"sigma_db": 0.0}},
        "fleet": fleet, "faults": {"scheduled": faults or []}})


def _run(sc: cs.Scenario, scheduler: cs.Scheduler | None = None) -> tuple[World, list[dict[str, Any]]]:
    trace = ListSink(TRACE_COLUMNS)
    world = World(sc, scheduler or _Prefers(), 0, trace=trace)
    world.run()
    return world, trace.records()


def _first_frame(rows: list[dict[str, Any]]) -> list[tuple[str, str, str]]:
    return [(r["stage"], r["executor"], r["outcome"]) for r in rows if r["frame_id"] == 1]


def _fail(at_s: float, device: str) -> dict[str, Any]:
    return {"at_s": at_s, "kind": "fail", "device": device}


def _pipeline(world: World) -> dict[str, Any]:
    return cs.summarize(world).hosts["host"]["pipelines"]["p"]


def test_a_stage_lost_twice_is_auctioned_twice_and_then_runs(tmp_path):
    """e1 crashes under the stage, the re-auction gives it to e2, e2 crashes too: each loss
    reaches the frame, and the host runs the stage the third time."""
    world, rows = _run(_scenario(tmp_path, faults=[_fail(10.0, "e1"), _fail(11.0, "e2")]))
    assert _first_frame(rows) == [("yolo", "e1", "lost"), ("yolo", "e2", "lost"), ("yolo", "host", "done")]
    lost_at = [r["t_end"] for r in rows if r["outcome"] == "lost"]
    assert lost_at == [10.0, 11.0]
    p = _pipeline(world)
    assert (p["reauctions"], p["completed"], p["failed"]) == (2, 1, 0)


def test_an_executor_and_the_host_crashing_at_one_instant_fail_the_frame(tmp_path):
    """e1's crash reaches the frame first; the host's, at the same instant, finds the frame
    already interrupted. Handling e1's loss, the frame finds its host gone: it fails."""
    world, rows = _run(_scenario(tmp_path, faults=[_fail(10.0, "e1"), _fail(10.0, "host")]))
    assert _first_frame(rows) == [("yolo", "e1", "lost")]
    p = _pipeline(world)
    assert (p["generated"], p["failed"], p["completed"], p["in_flight"]) == (1, 1, 0, 0)


def test_a_stage_that_nobody_can_run_fails_its_frame(tmp_path):
    """The host cannot hold the stage in its RAM and both executors are down before the first
    frame: every frame fails at its call for bids, and nothing is run or lost."""
    world, rows = _run(_scenario(tmp_path, host_ram_mb=1.0, faults=[_fail(5.0, "e1"), _fail(5.0, "e2")]))
    assert rows == []
    assert cs.summarize(world).devices["host"]["placement"] == {"yolo": "infeasible"}
    p = _pipeline(world)
    assert (p["generated"], p["failed"], p["reauctions"], p["in_flight"]) == (1, 1, 0, 0)


_TWO = ("yolo", "clip_classify")  # clip_classify reads yolo's output where yolo ran
_SPLIT = (("e1", "e2", "host"), ("e2", "e1", "host"))  # stage 0 to e1, stage 1 to e2


def _calm_stage_1(tmp_path: Path) -> dict[str, Any]:
    """Stage 1 of the first frame without faults: asked for at t_request, its bids are in after
    the window's wait, then e1 sends it the input (transfer_s), then it starts."""
    _, calm = _run(_scenario(tmp_path, _TWO), _Prefers(_SPLIT))
    assert _first_frame(calm) == [("yolo", "e1", "done"), ("clip_classify", "e2", "done")]
    return calm[1]


def test_an_input_lost_while_its_stage_is_being_auctioned_runs_the_stage_before_again(tmp_path):
    """e1 keeps stage 0's output and crashes while stage 1's bids are out: nothing was running,
    so no stage is lost, but stage 1 has no input. Stage 0 runs again (on e2, e1 being down)."""
    stage_1 = _calm_stage_1(tmp_path)
    bids_in = stage_1["t_start"] - stage_1["transfer_s"]
    crash = (stage_1["t_request"] + bids_in) / 2
    sc = with_changes(_scenario(tmp_path, _TWO), {"faults.scheduled": [_fail(crash, "e1")]})
    world, rows = _run(sc, _Prefers(_SPLIT))
    assert _first_frame(rows) == [("yolo", "e1", "done"), ("yolo", "e2", "done"), ("clip_classify", "e2", "done")]
    p = _pipeline(world)
    assert (p["reauctions"], p["completed"], p["failed"]) == (0, 1, 0)


def test_an_input_lost_while_it_is_being_sent_loses_the_stage_on_its_winner(tmp_path):
    """e1 crashes halfway through sending stage 1's input to e2: the stage is lost on e2 (which
    had it), auctioned again after the heartbeat timeout, and stage 0 runs again first."""
    stage_1 = _calm_stage_1(tmp_path)
    crash = stage_1["t_start"] - stage_1["transfer_s"] / 2
    sc = with_changes(_scenario(tmp_path, _TWO), {"faults.scheduled": [_fail(crash, "e1")]})
    world, rows = _run(sc, _Prefers(_SPLIT))
    assert _first_frame(rows) == [("yolo", "e1", "done"), ("clip_classify", "e2", "lost"),
                                  ("yolo", "e2", "done"), ("clip_classify", "e2", "done")]
    (lost,) = [r for r in rows if r["outcome"] == "lost"]
    redo = next(r for r in rows if r["frame_id"] == 1 and r["executor"] == "e2" and r["outcome"] == "done")
    assert lost["t_end"] == crash and redo["t_request"] == pytest.approx(crash + sc.network.failure_detect_timeout_s)
    assert _pipeline(world)["reauctions"] == 1


def test_a_winner_lost_while_its_input_is_being_sent_is_lost_there(tmp_path):
    """e2 crashes while e1 sends it stage 1's input: the stage is lost on e2 and, e1 still
    holding stage 0's output, stage 1 alone is auctioned again (to e1, e2 being down)."""
    stage_1 = _calm_stage_1(tmp_path)
    crash = stage_1["t_start"] - stage_1["transfer_s"] / 2
    sc = with_changes(_scenario(tmp_path, _TWO), {"faults.scheduled": [_fail(crash, "e2")]})
    world, rows = _run(sc, _Prefers(_SPLIT))
    assert _first_frame(rows) == [("yolo", "e1", "done"), ("clip_classify", "e2", "lost"),
                                  ("clip_classify", "e1", "done")]
    assert _pipeline(world)["reauctions"] == 1


def test_two_losses_at_one_instant_reach_the_frame_once(tmp_path):
    """Sender and receiver crash together halfway through the transfer: one interrupt reaches
    the frame, one stage is lost, and the host, the last one up, runs both stages again."""
    stage_1 = _calm_stage_1(tmp_path)
    crash = stage_1["t_start"] - stage_1["transfer_s"] / 2
    sc = with_changes(_scenario(tmp_path, _TWO), {"faults.scheduled": [_fail(crash, "e2"), _fail(crash, "e1")]})
    world, rows = _run(sc, _Prefers(_SPLIT))
    assert _first_frame(rows) == [("yolo", "e1", "done"), ("clip_classify", "e2", "lost"),
                                  ("yolo", "host", "done"), ("clip_classify", "host", "done")]
    assert _pipeline(world)["reauctions"] == 1


@pytest.mark.parametrize("stages", [("yolo",), ("yolo", "clip_classify")])
def test_without_faults_every_frame_runs_where_it_is_sent(tmp_path, stages):
    world, rows = _run(_scenario(tmp_path, stages))
    assert {(r["executor"], r["outcome"]) for r in rows} == {("e1", "done")}
    assert _pipeline(world)["completed"] == 1


def test_the_local_baseline_fails_a_frame_whose_stage_its_host_cannot_hold(tmp_path):
    world, rows = _run(_scenario(tmp_path, host_ram_mb=1.0), cs.make_scheduler("local"))
    assert rows == []
    p = _pipeline(world)
    assert (p["generated"], p["failed"], p["in_flight"]) == (1, 1, 0)


@pytest.mark.parametrize("arrival, cv", [("poisson", 1.0), ("periodic", 0.0)])
def test_poisson_arrivals_are_irregular_and_periodic_ones_are_not(tmp_path, arrival, cv):
    """Inter-arrival times of 400 frames at 40 FPS: a CV near 1 for Poisson, 0 for periodic."""
    import statistics

    sc = with_changes(_scenario(tmp_path), {"duration_s": 10.0, "fleet.host.pipelines.p.fps": 40.0,
                                            "fleet.host.pipelines.p.arrival": arrival})
    world = World(sc, cs.make_scheduler("local"), 0)
    seen: list[float] = []
    world.stage_path.arrival_hook = lambda *_: seen.append(world.env.now)
    world.env.run(until=10.0)
    gaps = [b - a for a, b in zip(seen, seen[1:], strict=False)]
    assert len(gaps) > 300
    assert statistics.pstdev(gaps) / statistics.fmean(gaps) == pytest.approx(cv, abs=0.1)


def test_an_output_whose_holder_crashed_and_came_back_is_gone_all_the_same(tmp_path):
    """As the bid-window case, but e1 rejoins before the window closes: it is up again, yet
    what it held died with it (its failure count moved on). Stage 0 runs again, on e1."""
    stage_1 = _calm_stage_1(tmp_path)
    bids_in = stage_1["t_start"] - stage_1["transfer_s"]
    crash = stage_1["t_request"] + (bids_in - stage_1["t_request"]) / 3
    back = stage_1["t_request"] + 2 * (bids_in - stage_1["t_request"]) / 3
    sc = with_changes(_scenario(tmp_path, _TWO), {"faults.scheduled": [
        _fail(crash, "e1"), {"at_s": back, "kind": "join", "device": "e1"}]})
    world, rows = _run(sc, _Prefers(_SPLIT))
    assert _first_frame(rows) == [("yolo", "e1", "done"), ("yolo", "e1", "done"), ("clip_classify", "e2", "done")]


class _Defers(_Prefers):
    """Decides later: the pick arrives as an event 0.25 s after the call (an outside agent)."""

    env = None

    def decide(self, request, offers):
        self.deadlines.append((request.stage_index, request.deadline_t, request.now))
        return self.env.timeout(0.25, value=0)


def test_a_decision_that_arrives_later_is_waited_for_and_the_request_carries_the_deadline(tmp_path):
    scheduler = _Defers()
    scheduler.deadlines = []
    sc = _scenario(tmp_path)
    trace = ListSink(TRACE_COLUMNS)
    world = World(sc, scheduler, 0, trace=trace)
    scheduler.env = world.env
    world.run()
    rows = trace.records()
    (stage, *_), (asked, *_) = rows, scheduler.deadlines
    # bidder 0 is the host; the stage starts after the decision and then the window's wait
    waited = stage["t_start"] - stage["t_request"]
    assert stage["executor"] == "host" and 0.25 < waited <= 0.25 + sc.network.bid_window_s
    assert asked == (0, stage["t_request"] + 100.0, stage["t_request"])


def test_a_device_that_rejoins_after_a_scheduled_fail_is_repaired_after_random_crashes(tmp_path):
    """A scheduled fail keeps e1 down whatever random repairs come, until it joins; once it has
    joined, its random crashes are repaired again."""
    sc = with_changes(_scenario(tmp_path, faults=[_fail(1.0, "e1"), {"at_s": 5.0, "kind": "join", "device": "e1"}]),
                      {"duration_s": 60.0, "faults.random": [{"device": "e1", "mtbf_s": 4.0, "mttr_s": 0.5}]})
    world = World(sc, _Prefers(), 0)
    world.run()
    e1 = [(t, kind) for t, dev, kind in world.events if dev == "e1"]
    repairs = [t for t, kind in e1 if kind == "repair"]
    crashes = [t for t, kind in e1 if kind == "fail:random"]
    assert all(t > 5.0 for t in repairs) and len(repairs) >= 3
    assert len(crashes) - len(repairs) in (0, 1)  # each crash after the join is repaired
