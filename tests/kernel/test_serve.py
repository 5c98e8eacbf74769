"""A stage on its processor line: queued stages start as the one ahead ends, a stage whose frame
fails while it waits gives up its place (and nobody else's), and a throttled processor stretches
the service time by its slowdown. One-slot textbook devices with deterministic 1 s stages."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink
from cohortsim.kernel.world import World
from tests.conftest import textbook_profile, write_profile


class _ToTheExecutor(cs.Scheduler):
    """Every stage to the executor ``x`` while it bids; else to the host."""

    def bids(self, request, bidders):
        return [0.0 if b.device.id == "x" else 1.0 for b in bidders]


def _world(tmp_path: Path, hosts: dict[str, float], faults: list[dict[str, Any]] | None = None,
           input_bytes: int | None = None, **thermal: float) -> tuple[World, ListSink]:
    """Hosts at the given frame rates (periodic) send every stage to one executor ``x``."""
    profile = textbook_profile({"kind": "deterministic", "value_s": 1.0})
    profile["thermal"].update(thermal)
    path = write_profile(tmp_path, profile)
    fleet = [{"id": h, "profile": path, "role": "host", "position_m": [5, 5],
              "pipelines": [{"name": "p", "stages": ["yolo"], "fps": fps, "arrival": "periodic",
                             "latency_budget_s": 100.0,
                             "input_bytes": {"yolo": input_bytes} if input_bytes else {}}]}
             for h, fps in hosts.items()]
    fleet.append({"id": "x", "profile": path, "role": "executor", "position_m": [5, 6]})
    sc = validate_scenario({
        "name": "line", "duration_s": 6.0, "area": {"width_m": 10, "height_m": 10},
        "network": {"topology": "access_point", "access_point_position_m": [5, 5],
                    "shadowing": {"sigma_db": 0.0}},
        "fleet": fleet, "faults": {"scheduled": faults or []}})
    trace = ListSink(TRACE_COLUMNS)
    world = World(sc, _ToTheExecutor(), 0, trace=trace)
    return world, trace


def test_queued_stages_start_one_after_another_as_the_one_ahead_ends(tmp_path):
    world, trace = _world(tmp_path, {"h": 2.0})  # two frames a second, one 1 s server
    world.run()
    done = [r for r in trace.records() if r["outcome"] == "done"]
    assert len(done) >= 4
    for ahead, behind in zip(done, done[1:], strict=False):
        assert behind["t_start"] == ahead["t_end"] and behind["queue_wait_s"] > 0.0
        assert behind["t_end"] - behind["t_start"] == pytest.approx(1.0, abs=1e-12)


def test_a_stage_whose_frame_fails_while_it_waits_gives_up_its_place_only(tmp_path):
    """Three hosts' stages meet on the executor: one runs, two wait. The host of the second
    waiter crashes while both wait: its stage leaves the line, and the first waiter still
    starts only when the running stage ends (one slot: never two stages at once)."""
    hosts = {"a": 0.5, "b": 0.5, "c": 0.5, "d": 0.5}
    calm, trace = _world(tmp_path, hosts)
    calm.run()
    running, first, second = trace.records()[:3]
    queued_at = second["t_start"] - second["queue_wait_s"]  # when it joined the line
    assert queued_at < running["t_end"] and second["t_start"] == first["t_end"]
    crash = (queued_at + running["t_end"]) / 2
    world, trace = _world(tmp_path, hosts, [{"at_s": crash, "kind": "fail", "device": second["host"]}])
    world.run()
    done = sorted((r for r in trace.records() if r["outcome"] == "done"), key=lambda r: r["t_start"])
    assert second["host"] not in {r["host"] for r in done[:2]}
    assert done[1]["host"] == first["host"] and done[1]["t_start"] == done[0]["t_end"]
    for ahead, behind in zip(done, done[1:], strict=False):
        assert behind["t_start"] >= ahead["t_end"]


def test_a_transfer_whose_frame_fails_while_it_waits_for_the_channel_gives_up_its_turn(tmp_path):
    """As on the processor line, on the radio channel: 20 MB inputs take 0.7 s on air, so the
    hosts' first inputs queue for the one channel. At 0.8 s d's is on air and a's and b's wait,
    in that order; b crashes then. The channel still carries one transfer at a time."""
    hosts = {"a": 0.5, "b": 0.5, "c": 0.5, "d": 0.5}
    big = 20_000_000
    calm, _ = _world(tmp_path, hosts, input_bytes=big)
    calm.run(until=0.8)
    line = calm.network.channels[0]
    assert (line.busy, line.waiting) == (1, 2)
    world, trace = _world(tmp_path, hosts, [{"at_s": 0.8, "kind": "fail", "device": "b"}], input_bytes=big)
    seen: list[tuple[int, int]] = []
    world.env.process(_watch(world, seen))
    world.run()
    assert max(on_air for on_air, _ in seen) == 1 and min(busy for _, busy in seen) >= 0
    assert {r["host"] for r in trace.records() if r["outcome"] == "done"} == {"a", "c", "d"}


def _watch(world: World, seen: list[tuple[int, int]]):
    """Every 10 ms: transfers on air, and the channel's servers taken."""
    while True:
        seen.append((world.network._on_air, world.network.channels[0].busy))
        yield world.env.timeout(0.01)


def test_a_processor_past_its_throttle_point_stretches_service_by_its_largest_slowdown(tmp_path):
    world, trace = _world(tmp_path, {"h": 0.25}, throttle_c=-200.0, max_slowdown=1.75)
    world.run()
    (stage, *_) = trace.records()
    assert stage["service_s"] == 1.75
