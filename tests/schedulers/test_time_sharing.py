"""The time-sharing what-if plugin (examples/plugins/time_sharing.py): its turns, its options,
and the claim docs/paper.md makes for it, that taking turns at carrying the CLIP vision
overflow beats the auction on every robot of paper-3robots."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from cohortsim import api
from cohortsim.metrics.summary import Summary
from tests.paths import ROOT, load_script

time_sharing = load_script(ROOT / "examples" / "plugins" / "time_sharing.py")


def test_the_sink_rotates_through_the_hosts_in_fleet_order_each_period() -> None:
    s = time_sharing.TimeSharing(period_s=30.0)
    s.hosts = ["husky", "jackal", "spot"]
    assert [s.sink(t) for t in (0.0, 29.9, 30.0, 59.9, 60.0, 90.0, 125.0)] == [
        "husky", "husky", "jackal", "jackal", "spot", "husky", "jackal"]


@pytest.mark.parametrize(("options", "message"), [
    ({"period_s": 0.0}, "period_s must be > 0, got 0.0"),
    ({"share": 1.5}, "share must be in [0, 1], got 1.5"),
    ({"share": -0.1}, "share must be in [0, 1], got -0.1"),
    ({"every": 0}, "every must be a whole number >= 1, got 0"),
    ({"every": 2.5}, "every must be a whole number >= 1, got 2.5"),
    ({"every": 7, "max_queue": 8}, "every and max_queue are two share rules: give one"),
])
def test_bad_options_are_refused_with_the_field_named(options: dict, message: str) -> None:
    with pytest.raises(ValueError) as err:
        time_sharing.TimeSharing(**options)
    assert str(err.value) == message


def test_with_no_share_nothing_leaves_its_host() -> None:
    s = api.run("paper-3robots", time_sharing.TimeSharing(share=0.0), seed=0, duration_s=60)
    assert [d["offload_share"] for d in s.devices.values()] == [0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def auction() -> Summary:
    return api.run("paper-3robots", "auction", seed=0, duration_s=600)


def test_taking_turns_beats_the_auction_on_every_robot(auction: Summary) -> None:
    # Measured at seed 0 over 600 s: +6.2 / +4.6 / +6.6 points on the auction (over the full
    # 70 minutes, seeds 0-2: +5.0 / +7.4 / +6.1). The margin leaves room for a CPU's rounding.
    turns = api.run("paper-3robots", time_sharing.TimeSharing(), seed=0, duration_s=600)
    gains = {h: 100 * (turns.success(h) - auction.success(h)) for h in auction.hosts}
    assert min(gains.values()) > 3.0, gains
    # only the CLIP vision stages move, a share of each non-sink host's
    for dev in turns.devices.values():
        assert 0.0 < dev["offload_share"] < 0.1 / 3


def test_a_share_by_frame_id_needs_no_draw_and_also_beats_the_auction(auction: Summary) -> None:
    """``every=7``: each other host sends the sink every 7th CLIP vision frame by frame id, a
    rule with no random draw (a deployed policy's argmin is deterministic too). Measured at seed
    0 over 600 s: 26.2 / 24.4 / 25.2 % against the auction's 20.2 / 15.2 / 14.0."""
    turns = api.run("paper-3robots", time_sharing.TimeSharing(every=7), seed=0, duration_s=600)
    gains = {h: 100 * (turns.success(h) - auction.success(h)) for h in auction.hosts}
    assert min(gains.values()) > 3.0, gains
    # the sink of each turn takes exactly the frames whose id is a multiple of 7
    s = time_sharing.TimeSharing(every=7)
    s.hosts, s.now = ["husky", "jackal", "spot"], lambda: 31.0  # Jackal's turn
    views = [SimpleNamespace(device=SimpleNamespace(id=i)) for i in s.hosts]
    husky = views[0].device

    def asked(frame_id: int, stage: str = "clip_vision", host: object = husky) -> int:
        return s.choose(SimpleNamespace(stage=stage, host=host, frame_id=frame_id), views)

    assert [asked(f) for f in (14, 15, 21)] == [1, 0, 1]
    assert asked(14, stage="sam_decoder") == 0 and asked(14, host=views[1].device) == 0


def test_a_share_by_the_sinks_queue_reads_only_the_clock_and_the_observation(auction: Summary) -> None:
    """``max_queue=8``: during its turn the sink takes every other host's CLIP vision frame
    while its device queue (the observation's ``queue``) is at most 8. Measured at seed 0 over
    600 s: 30.5 / 30.3 / 27.1 % against the auction's 20.2 / 15.2 / 14.0."""
    turns = api.run("paper-3robots", time_sharing.TimeSharing(max_queue=8), seed=0, duration_s=600)
    gains = {h: 100 * (turns.success(h) - auction.success(h)) for h in auction.hosts}
    assert min(gains.values()) > 3.0, gains
    s = time_sharing.TimeSharing(max_queue=8)
    s.hosts, s.now = ["husky", "jackal", "spot"], lambda: 61.0  # Spot's turn

    def winner(spot_queue: int) -> int:
        views = [SimpleNamespace(device=SimpleNamespace(id=i), queue=q)
                 for i, q in (("husky", 0), ("jackal", 0), ("spot", spot_queue))]
        return s.choose(SimpleNamespace(stage="clip_vision", host=views[0].device, frame_id=1), views)

    assert [winner(q) for q in (3, 8, 9)] == [2, 2, 0]
