"""Failure semantics: data held by a crashed device is lost, scheduled crashes stick."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.core.rng import Streams
from cohortsim.kernel import faults
from cohortsim.kernel.trace import TRACE_COLUMNS, ListSink


class PinEncoderToLaptop(cs.Scheduler):
    """SAM encoder on the laptop, decoder on Jackal, everything else on the host."""

    name = "pin"

    def choose(self, request, bidders):
        want = {"sam_encoder": "laptop", "sam_decoder": "jackal"}.get(request.stage, request.host.id)
        return next((i for i, b in enumerate(bidders) if b.device.id == want), 0)


def _three_devices(model: str = "") -> cs.Scenario:
    """Husky hosting a slow SAM chain, Jackal and the laptop as executors; ``model="stage/"``
    puts them on the stage model's profiles."""
    return validate_scenario({
        "name": "sender-crash", "duration_s": 20.0,
        "area": {"width_m": 60, "height_m": 40},
        "network": {"topology": "access_point", "access_point_position_m": [30, 20]},
        "fleet": [
            {"id": "husky", "profile": f"{model}husky", "role": "host", "position_m": [20, 15],
             "pipelines": [{"name": "sam", "stages": ["sam_detector", "sam_encoder", "sam_decoder"],
                            "fps": 0.5, "latency_budget_s": 5.0}]},
            {"id": "jackal", "profile": f"{model}jackal", "role": "executor", "position_m": [25, 20]},
            {"id": "laptop", "profile": f"{model}linux-laptop", "role": "executor", "position_m": [31, 22]},
        ],
    })


@pytest.mark.source_only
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


def _one_host(faults_cfg: dict, duration_s: float = 300.0) -> cs.Scenario:
    return validate_scenario({
        "name": "one-host", "duration_s": duration_s,
        "area": {"width_m": 20, "height_m": 20},
        "network": {"topology": "ad_hoc"},
        "fleet": [
            {"id": "husky", "profile": "husky", "role": "host", "position_m": [5, 5],
             "pipelines": [{"name": "clip", "stages": ["clip_text"], "fps": 1.0, "latency_budget_s": 2.0}]},
            {"id": "jackal", "profile": "jackal", "role": "executor", "position_m": [8, 5]},
        ],
        "faults": faults_cfg,
    })


def test_random_crashes_and_repairs_follow_the_devices_own_stream():
    """Up for Exp(1/MTBF), down for Exp(1/MTTR), alternating, drawn from the stream
    ("faults", device, rule index) of the run's root seed and from nothing else."""
    sc = _one_host({"random": [{"device": "jackal", "mtbf_s": 40.0, "mttr_s": 10.0}]})
    world = cs.World(sc, "auction", seed=3)
    world.run()
    rng = Streams(3).py("faults", "jackal", "0")
    expected, t = [], 0.0
    while True:
        t += rng.expovariate(1.0 / 40.0)
        if t >= 300.0:
            break
        expected.append((round(t, 6), "jackal", "fail:random"))
        t += rng.expovariate(1.0 / 10.0)
        if t >= 300.0:
            break
        expected.append((round(t, 6), "jackal", "repair"))
    got = [(round(e[0], 6), e[1], e[2]) for e in world.events]
    assert got == expected and len(expected) >= 6
    assert world.by_id["jackal"].failures == sum(k == "fail:random" for _, _, k in expected)


def test_a_leave_departs_once_its_work_is_done_and_a_join_brings_the_device_back():
    sc = _one_host({"scheduled": [{"at_s": 10.0, "kind": "leave", "device": "jackal"},
                                  {"at_s": 10.01, "kind": "join", "device": "jackal"},
                                  {"at_s": 30.0, "kind": "leave", "device": "jackal"}]}, 60.0)
    world = cs.World(sc, "auction", seed=0)
    jackal = world.by_id["jackal"]
    world.env.run(until=10.005)
    assert not jackal.accepting and not jackal.present  # it held no work: gone at once
    world.env.run(until=20.0)
    assert jackal.accepting and jackal.present and jackal.alive
    world.env.run(until=35.0)
    assert not jackal.present and not jackal.accepting  # this one went through
    world.run()
    # (husky, alone once jackal is gone, has no ad-hoc link: it goes out of range 5 s later)
    assert [(t, k) for t, d, k in world.events if d == "jackal"] == [(10.0, "leave"), (10.01, "join"),
                                                                      (30.0, "leave")]
    faults.join(world, jackal)  # joining twice logs once: a join of a device that is up does nothing
    faults.join(world, jackal)
    assert [k for _, d, k in world.events if d == "jackal"].count("join") == 2


def test_a_leaving_device_departs_at_the_instant_its_last_frame_leaves_it():
    """The drain waits on Holdings.when_empty, not on a poll: the departure lands on the event
    that released the device's last frame, at that same clock time. (On the stage model, whose
    encoder is on the laptop at 6.35 s.)"""
    sc = cs.with_changes(_three_devices("stage/"), {"faults": {"scheduled": [
        {"at_s": 6.35, "kind": "leave", "device": "laptop"}]}})
    world = cs.World(sc, PinEncoderToLaptop(), seed=0)
    laptop, env = world.by_id["laptop"], world.env
    env.run(until=6.35)
    held_until = None
    while laptop.present:
        if world.holdings.holds_any(laptop):
            held_until = None
        elif held_until is None:
            held_until = env.now  # the first instant it held nothing
        env.step()
    assert held_until is not None and env.now == held_until
    assert env.now > 6.35  # it held work when asked to leave: the encoder stage was on it


@pytest.mark.source_only
def test_when_empty_fires_for_work_and_hosted_frames_and_for_every_waiter():
    import simpy

    from cohortsim.kernel.holdings import Holdings

    class Dev:
        def __init__(self, index):
            self.index = index

    class Frame:
        def __init__(self, id_, host):
            self.id, self.host, self.on = id_, host, ()

    env, a, b = simpy.Environment(), Dev(0), Dev(1)
    h = Holdings(2)
    assert h.when_empty(a, env.event()).triggered  # nothing held: at once
    f, g = Frame(1, b), Frame(2, a)
    h.occupy(f, a, b)
    h.host(g)
    first, second = h.when_empty(a, env.event()), h.when_empty(a, env.event())
    h.occupy(f, b)  # f's work leaves a, but a still hosts g
    assert not first.triggered
    h.unhost(g)
    assert first.triggered and second.triggered
    on_b = h.when_empty(b, env.event())
    h.occupy(f, b)  # moving within b empties nothing
    assert not on_b.triggered
    h.occupy(f)
    assert on_b.triggered
