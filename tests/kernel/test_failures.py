"""Failure semantics: data held by a crashed device is lost, scheduled crashes stick."""

from __future__ import annotations

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.kernel import faults
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink


class PinEncoderToLaptop(cs.Scheduler):
    """SAM encoder on the laptop, decoder on Jackal, everything else on the host."""

    name = "pin"

    def choose(self, request, bidders):
        want = {"sam_encoder": "laptop", "sam_decoder": "jackal"}.get(request.stage, request.host.id)
        return next((i for i, b in enumerate(bidders) if b.device.id == want), 0)


def _three_devices() -> cs.Scenario:
    return validate_scenario({
        "name": "sender-crash", "duration_s": 20.0,
        "area": {"width_m": 60, "height_m": 40},
        "network": {"topology": "access_point", "access_point_position_m": [30, 20]},
        "fleet": [
            {"id": "husky", "profile": "husky", "role": "host", "position_m": [20, 15],
             "pipelines": [{"name": "sam", "stages": ["sam_detector", "sam_encoder", "sam_decoder"],
                            "fps": 0.5, "latency_budget_s": 5.0}]},
            {"id": "jackal", "profile": "jackal", "role": "executor", "position_m": [25, 20]},
            {"id": "laptop", "profile": "linux-laptop", "role": "executor", "position_m": [31, 22]},
        ],
    })


def test_input_is_lost_when_its_holder_crashes_mid_transfer():
    sink = ListSink(TRACE_COLUMNS)
    world = cs.World(_three_devices(), PinEncoderToLaptop(), seed=0, trace=sink)
    laptop = world.by_id["laptop"]
    original = world.network.transfer
    sent = []
    armed = [True]

    def transfer(src, dst, nbytes):
        if src is laptop and armed[0]:
            armed[0] = False
            def killer():
                yield world.env.timeout(0.01)  # mid-way through the 4 MiB embedding
                faults.crash(world, laptop, "fail")
            world.env.process(killer())
        ok = yield from original(src, dst, nbytes)
        sent.append((src.id, src.alive, ok))
        return ok

    world.network.transfer = transfer
    world.run()
    assert laptop.failures == 1
    assert not any(s == "laptop" and ok and not alive for s, alive, ok in sent)  # no data from the dead
    rows = sink.records()
    first = [r for r in rows if r["frame_id"] == 1]
    encoders = [r for r in first if r["stage"] == "sam_encoder" and r["outcome"] == "done"]
    assert len(encoders) == 2 and encoders[1]["executor"] != "laptop"  # produced again elsewhere
    assert [r["stage"] for r in first if r["outcome"] == "done"][-1] == "sam_decoder"
    world.check_conservation()


def test_scheduled_fail_is_not_undone_by_a_random_repair():
    # in fault-storm seed 3, husky crashes at random at 119.1 s, just before its scheduled fail
    s = cs.run("fault-storm", "local", seed=3)
    husky = [(t, k) for t, d, k in s.events if d == "husky"]
    assert (120.0, "fail:fail") not in husky  # it was already down...
    assert any(k == "fail:random" and 100 < t < 120 for t, k in husky)
    assert not any(k == "repair" and 120 < t < 200 for t, k in husky)  # ...and stays down
    assert (200.0, "join") in husky


def test_a_flat_battery_cannot_join():
    # Jackal starts outside the fleet (its first event is a join) with a charge below cutoff
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {
        "duration_s": 300.0, "fleet.jackal.initial_soc": 0.04,
        "faults": {"scheduled": [{"at_s": 100.0, "kind": "join", "device": "jackal"}]}})
    s = cs.run(sc, "auction", seed=0)
    assert not any(d == "jackal" for _, d, _ in s.events)
    assert s.devices["jackal"]["stages_run"] == 0 and s.devices["jackal"]["total_energy_wh"] == 0.0
