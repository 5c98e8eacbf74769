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


def _views(queues: dict[str, int], holder: str = "husky") -> list[SimpleNamespace]:
    return [SimpleNamespace(device=SimpleNamespace(id=i), queue=q, moves_input=i != holder)
            for i, q in queues.items()]


@pytest.mark.parametrize("follow_input", [False, True])
def test_the_bids_pick_what_choose_picks_and_each_reads_only_its_own_bidder(follow_input: bool) -> None:
    """``bids`` (for ``cohortsim collect`` and behaviour cloning) has the winner ``choose`` has;
    under ``max_queue`` a bidder's bid for the shared stage does not move with another's queue,
    so a policy that bids from its own observation can learn it."""
    from cohortsim.protocol.auction import winner_index

    s = time_sharing.TimeSharing(max_queue=8, follow_input=follow_input)
    s.hosts = ["husky", "jackal", "spot"]
    for now in (1.0, 31.0, 61.0):  # each host's turn
        s.now = lambda now=now: now
        for stage, holder in (("clip_vision", "husky"), ("clip_classify", "spot"), ("sam_encoder", "husky")):
            for spot_q in (0, 8, 9, 20):
                views = _views({"husky": 5, "jackal": 9, "spot": spot_q}, holder)
                req = SimpleNamespace(stage=stage, host=views[0].device, frame_id=3)
                bids = s.bids(req, views)
                assert winner_index(bids) == s.choose(req, views), (now, stage, spot_q, bids)
                assert set(bids) <= {0.0, 100.0, 200.0}
    s.now = lambda: 61.0  # Spot's turn: Husky's bid for CLIP vision is Husky's alone
    req = SimpleNamespace(stage="clip_vision", host=SimpleNamespace(id="husky"), frame_id=3)
    assert [s.bids(req, _views({"husky": 5, "jackal": 0, "spot": q})) for q in (8, 9)] == [
        [100.0, 200.0, 0.0], [100.0, 200.0, 200.0]]


def test_follow_input_runs_the_stage_after_the_shared_one_where_the_shared_one_ran() -> None:
    s = time_sharing.TimeSharing(max_queue=8, follow_input=True)
    s.hosts, s.now = ["husky", "jackal", "spot"], lambda: 61.0
    husky = SimpleNamespace(id="husky")
    classify = SimpleNamespace(stage="clip_classify", host=husky, frame_id=1)
    assert s.choose(classify, _views({"husky": 0, "jackal": 0, "spot": 0}, holder="spot")) == 2
    assert time_sharing.TimeSharing(max_queue=8).choose(  # without it, back to the host
        classify, _views({"husky": 0, "jackal": 0, "spot": 0}, holder="spot")) == 0


@pytest.mark.torch  # the rl scheduler
def test_the_turn_taking_policy_learned_the_schedule_and_beats_the_auction(auction: Summary) -> None:
    """``policies/turn-taking`` (``make policy-turn-taking``): the three phases started from this
    plugin's decisions (``max_queue=8``, ``follow_input``), with the clock in the actor's
    observation. Measured at seed 0 over 600 s: 31.0 / 25.3 / 28.9 % against the auction's
    20.2 / 15.2 / 14.0; CLIP 46 / 38 / 43 % against 30 / 23 / 21; SAM 0 under both."""
    from cohortsim.protocol.registry import make_scheduler
    from cohortsim.rl.checkpoint import load_policy

    _, card = load_policy(ROOT / "policies" / "turn-taking")
    assert card["clock_period_s"] == 90.0 and card["phases"] == ["A", "B", "C"]
    assert card["held_out"]["A"]["teacher"] == "time_sharing:TimeSharing"
    rl = api.run("paper-3robots", make_scheduler("rl", policy=str(ROOT / "policies" / "turn-taking")),
                 seed=0, duration_s=600)
    for h in auction.hosts:
        assert rl.success(h) > auction.success(h) + 0.05, h
        clip = (rl.hosts[h]["pipelines"]["clip"]["success_rate"], auction.hosts[h]["pipelines"]["clip"]["success_rate"])
        assert clip[0] > clip[1] + 0.05, (h, clip)
        assert rl.hosts[h]["pipelines"]["sam"]["success_rate"] == 0.0
        # it moves a share of CLIP vision only, as its teacher does, where the auction moves more
        assert 0.0 < rl.devices[h]["offload_share"] < 0.1 < auction.devices[h]["offload_share"]
