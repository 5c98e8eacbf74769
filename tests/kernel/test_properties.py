"""Properties of the kernel over random small scenarios (Hypothesis): frames are conserved,
a battery never gains charge, no stage runs on a device while it is down, and a rerun is
byte-identical."""

from __future__ import annotations

import json
import sys
from collections import Counter
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cohortsim as cs
from cohortsim.config.loading import validate_scenario

PROFILES = ["husky", "jackal", "spot", "linux-laptop"]
CHAINS = [["clip_text", "clip_vision", "clip_classify"], ["sam_detector", "sam_encoder", "sam_decoder"],
          ["yolo"]]


@st.composite
def scenarios(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(2, 4))
    fleet = []
    for i in range(n):
        host = i == 0 or draw(st.booleans())
        member: dict[str, Any] = {
            "id": f"d{i}", "profile": draw(st.sampled_from(PROFILES)),
            "role": "host" if host else "executor",
            "position_m": [draw(st.floats(0, 120)), draw(st.floats(0, 120))],
            "initial_soc": draw(st.floats(0.06, 1.0)),
        }
        if host:
            member["pipelines"] = [{"name": f"p{k}", "stages": chain, "fps": draw(st.floats(0.5, 4.0)),
                                    "latency_budget_s": draw(st.floats(0.3, 3.0)),
                                    "arrival": draw(st.sampled_from(["periodic", "poisson"]))}
                                   for k, chain in enumerate(draw(st.lists(st.sampled_from(CHAINS),
                                                                           min_size=1, max_size=2)))]
        fleet.append(member)
    faults = [{"at_s": draw(st.floats(1, 25)), "kind": draw(st.sampled_from(["fail", "leave", "join"])),
               "device": f"d{draw(st.integers(0, n - 1))}"} for _ in range(draw(st.integers(0, 3)))]
    return {"name": "property", "duration_s": 30.0, "seed": draw(st.integers(0, 2**16)),
            "area": {"width_m": 120, "height_m": 120},
            "network": {"topology": draw(st.sampled_from(["access_point", "ad_hoc"])),
                        "access_point_position_m": [60, 60]},
            "fleet": fleet,
            "faults": {"scheduled": faults,
                       "random": [{"device": "*", "mtbf_s": 15.0, "mttr_s": 3.0}] if draw(st.booleans()) else []}}


def _run(data: dict[str, Any], scheduler: str) -> tuple[cs.World, dict, list[dict], Counter]:
    rows: list[dict] = []
    world = cs.World(validate_scenario(data), scheduler)
    world.trace = lambda r: rows.append(r)
    soc: dict[str, float] = {d.id: d.battery.soc for d in world.devices}
    ends: Counter = Counter()

    def on_stage(frame, i, winner, t_req, t_end):  # noqa: ANN001, ANN202
        for d in world.devices:  # charge only ever falls, and never below empty
            d.advance(world.env.now)
            assert d.battery.energy_j >= 0.0 and d.total_j >= 0.0
            assert d.battery.soc <= soc[d.id] + 1e-15 or d.battery.mains
            soc[d.id] = d.battery.soc
        assert winner.alive and winner.present  # a crash would have interrupted the stage

    world.stage_hook = on_stage
    world.frame_hook = lambda src, frame, outcome, latency, ok: ends.update([(src.host.id, src.pipeline, outcome)])
    world.run()
    return world, cs.summarize(world).to_dict(), rows, ends


def _down_intervals(events: list) -> dict[str, list[tuple[float, float]]]:  # noqa: ANN001
    down: dict[str, list[tuple[float, float]]] = {}
    since: dict[str, float] = {}
    for t, dev, kind in events:
        if kind.startswith("fail:") and dev not in since:
            since[dev] = t
        elif kind in ("repair", "join") and dev in since:
            down.setdefault(dev, []).append((since.pop(dev), t))
    for dev, t in since.items():
        down.setdefault(dev, []).append((t, float("inf")))
    return down


# fewer examples under mutmut (make mutation), where every call costs ~5x more
@settings(max_examples=8 if "mutmut" in sys.modules else 25, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=scenarios(), scheduler=st.sampled_from(["local", "auction", "ga"]))
def test_kernel_properties_hold_on_random_scenarios(data, scheduler):
    world, summary, rows, ends = _run(data, scheduler)
    # conservation, from the frame hook and the hosts' holdings rather than the kernel's counters
    for src in world.sources:
        p = summary["hosts"][src.host.id]["pipelines"][src.pipeline]
        flying = sum(f.source is src for f in world.holdings.hosted_by(src.host))
        key = (src.host.id, src.pipeline)
        assert p["generated"] == sum(ends[(*key, o)] for o in ("completed", "dropped", "failed")) + flying
    # no stage ran on its executor while that executor was down
    down = _down_intervals(world.events)
    for r in rows:  # TRACE_COLUMNS: executor, t_request, t_start, t_end, ..., outcome, processor
        if r[12] == "done":
            executor, t_start, t_end = r[4], r[6], r[7]
            for a, b in down.get(executor, []):
                assert not (a < t_end and t_start < b), (executor, t_start, t_end, a, b)
    # the same seed gives a byte-identical summary
    _, again, rows2, _ = _run(data, scheduler)
    summary.pop("wall_time_s")
    again.pop("wall_time_s")
    assert json.dumps(again, sort_keys=True) == json.dumps(summary, sort_keys=True)
    assert rows2 == rows
