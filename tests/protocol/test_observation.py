"""The bidder's observation o_t^i, field by field, and the auction's winner rule at its edges."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cohortsim.config.loading import load_scenario
from cohortsim.kernel.world import World
from cohortsim.models.radio import LinkState
from cohortsim.models.route import NO_ROUTE, SAME, Route
from cohortsim.protocol.auction import BID_MAX, clip_bid, winner_index
from cohortsim.protocol.observation import OBS_DIM, OBS_FIELDS, STAGE_ONEHOT, BidderView
from cohortsim.protocol.request import StageRequest

LINK = LinkState(True, -48.5, 2e8, 0.004, 7)


@pytest.fixture(scope="module")
def world():
    return World(load_scenario("fault-sprint"), "auction", 0)


def request(world, stage="sam_encoder", slack_s=0.75, input_bytes=921_600):
    host = world.devices[0]
    return StageRequest(frame_id=7, host=host, pipeline="sam", stage=stage, stage_index=1,
                        chain_length=3, input_bytes=input_bytes, output_bytes=64, source=host,
                        deadline_t=10.0 + slack_s, now=10.0)


def view(world, route, dev=1, wait_s=0.0, **req):
    return BidderView(world.devices[dev], request(world, **req), None, route, LINK, wait_s)


def test_the_network_part_is_rssi_and_rtt_to_the_input(world):
    # the input is here: the bidder's own link, nothing to wait for
    assert view(world, SAME).network() == (-48.5, 0.0)
    assert not view(world, SAME).moves_input
    # elsewhere: the weakest hop, and the route's RTT plus the airtime queued ahead, in ms
    r = Route(True, 4e-8, 0.012, -61.0)
    v = view(world, r, wait_s=0.03)
    assert v.moves_input
    assert v.network() == (-61.0, pytest.approx(1000.0 * (0.012 + 0.03)))
    assert (v.rssi_dbm, v.rtt_ms) == v.network()
    # a route with only RTT still moves the input; an unreachable input reads 1e4 ms
    assert view(world, Route(True, 0.0, 0.002, -50.0)).network() == (-50.0, pytest.approx(2.0))
    assert view(world, NO_ROUTE, wait_s=5.0).network() == (-200.0, 1e4)


def test_the_vector_holds_every_field_in_order(world):
    v = view(world, Route(True, 4e-8, 0.012, -61.0), wait_s=0.03, slack_s=0.25)
    d = world.devices[1]
    vec = v.vector()
    assert vec.dtype == np.float32 and vec.shape == (OBS_DIM,)
    got = dict(zip(OBS_FIELDS, vec.tolist(), strict=True))
    expected = {"battery_horizon_s": min(d.battery.horizon_s(d.mean_power_w), 604_800.0),
                "soc": d.battery.soc, "power_w": d.power_w, "temp_c": d.thermal.temp_c,
                "cpu": d.cpu_util, "gpu": d.gpu_util, "ram": d.ram_util, "queue": 0.0,
                "rssi_dbm": -61.0, "rtt_ms": 42.0, "deadline_ms": 250.0, "tensor_bytes": 921_600.0}
    for k, x in expected.items():
        assert got[k] == pytest.approx(x, rel=1e-6), k
    stages = [got[f] for f in OBS_FIELDS if f.startswith("stage_")]
    assert stages == list(STAGE_ONEHOT["sam_encoder"]) and sum(stages) == 1.0
    out = np.full(OBS_DIM, 9.0, np.float32)
    assert v.vector(out) is out and out.tolist() == vec.tolist()
    assert v.values() == pytest.approx(vec.tolist(), rel=1e-6)


def test_a_late_stage_has_negative_slack(world):
    v = view(world, SAME, slack_s=-0.5)
    assert v.deadline_ms == -500.0 and v.request.slack_s == -0.5


def test_the_lowest_clipped_bid_wins_and_the_first_wins_ties():
    assert winner_index([3.0, 1.0, 2.0]) == 1
    assert winner_index([5.0, 5.0]) == 0 and winner_index([7.0, 5.0, 5.0]) == 1
    assert winner_index([400.0, 399.5]) == 1  # just under the top of the range still wins
    assert winner_index([BID_MAX, BID_MAX]) == 0
    assert winner_index([500.0, 450.0]) == 0  # both clip to 400: a tie, to the first
    assert winner_index([math.nan, 399.0]) == 1 and winner_index([-3.0, 0.0]) == 0
    assert clip_bid(math.nan) == BID_MAX and clip_bid(-1.0) == 0.0 and clip_bid(401.0) == BID_MAX
    assert clip_bid(12.5) == 12.5


def test_the_base_scheduler_takes_no_options():
    from cohortsim.protocol.contract import Scheduler

    with pytest.raises(ValueError) as info:
        Scheduler(depth=3, width=2)
    assert str(info.value) == "scheduler 'base' takes no options (got depth, width)"


def test_the_expected_cost_spreads_the_backlog_over_the_slots_and_stretches_the_service(tmp_path):
    """The stage model: the processor's backlog over its slots, plus the stretched service."""
    from cohortsim.protocol.observation import expected_cost_s
    from tests.conftest import single_queue_scenario, textbook_profile, write_profile

    path = write_profile(tmp_path, textbook_profile({"kind": "deterministic", "value_s": 0.2}))
    dev = World(single_queue_scenario(path, fps=1.0, arrival="periodic", duration_s=10.0), "local").devices[0]
    gpu = dev.placement["yolo"]
    dev.backlog_s[gpu.processor] = 3.0
    dev.thermal.temp_c = dev.thermal._thr + 50.0  # 50 degrees past throttling
    slow = dev.thermal.slowdown()
    assert slow > 1.0
    assert expected_cost_s(dev, gpu) == pytest.approx(3.0 / gpu.slots + gpu.mean_s * slow, rel=1e-12)
    two = type(gpu)(gpu.processor, gpu.sampler, gpu.ram_mb, gpu.dyn_power_w, slots=2)
    assert expected_cost_s(dev, two) == pytest.approx(1.5 + gpu.mean_s * slow, rel=1e-12)


@pytest.mark.source_only
def test_a_callbacks_expected_cost_is_its_executor_line_plus_its_phases():
    """The callback model: what waits in the module's executor line over its threads, plus the
    callback's CPU phases and its stretched kernels; the processor's backlog is not read."""
    from cohortsim.protocol.observation import expected_cost_s, quickest

    world = World(load_scenario("paper-3robots"), "auction", seed=0)
    dev = world.devices[0]
    gpu = dev.placement["sam_encoder"]
    assert dev.callbacks and gpu.cpu_in_s > 0 and gpu.cpu_out_s > 0
    dev.line_backlog_s["sam_encoder"] = 3.0
    dev.backlog_s[gpu.processor] = 7.0
    dev.thermal.temp_c = dev.thermal._thr + 50.0
    slow = dev.thermal.slowdown()
    threads = dev.executors["sam_encoder"].capacity
    assert expected_cost_s(dev, gpu) == pytest.approx(
        3.0 / threads + gpu.cpu_in_s + gpu.cpu_out_s + gpu.mean_s * slow, rel=1e-12)
    # two kernels already on the time-sliced GPU: a third would run at rate(3) of it
    for _ in range(2):
        dev.gpu_shared.start(10.0)
    assert expected_cost_s(dev, gpu) == pytest.approx(
        3.0 / threads + gpu.cpu_in_s + gpu.cpu_out_s + gpu.mean_s * slow / dev.gpu_shared.rate(3), rel=1e-12)
    assert dev.gpu_shared.rate(3) == pytest.approx(1 / 3 / (1 + 2 * dev.profile.compute.gpu_context_loss))
    for job in list(dev.gpu_shared._heap):
        dev.gpu_shared.cancel(job)
    dev.line_backlog_s["sam_encoder"] = 0.0
    dev.backlog_s[gpu.processor] = 0.0
    dev.thermal.temp_c = dev.thermal._thr
    # the offered processor wins a tie
    twin = dataclasses.replace(gpu)  # an equal copy: the same cost
    kept, dev.placements["sam_encoder"] = dev.placements["sam_encoder"], [gpu, twin]
    try:
        assert quickest(dev, "sam_encoder", gpu) == (gpu, expected_cost_s(dev, gpu))
        assert quickest(dev, "sam_encoder", gpu)[0] is gpu
    finally:
        dev.placements["sam_encoder"] = kept
