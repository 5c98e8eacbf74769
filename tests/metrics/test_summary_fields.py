"""Summary fields that the golden runs do not reach: a host with no frames, timelines padded to
the run's length, an infeasible placement, the ad-hoc map, the wall time and the ratio guard."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.config.loading import resolve_profiles, with_changes
from cohortsim.kernel.world import World
from cohortsim.metrics.summary import _ratio
from cohortsim.protocol.registry import SchedulerError


def test_a_ratio_of_nothing_is_zero_and_of_one_is_itself():
    assert _ratio(0, 0) == 0.0 and _ratio(3, 0) == 0.0
    assert _ratio(1, 1) == 1.0 and _ratio(0.5, 1) == 0.5 and _ratio(1, 4) == 0.25


@pytest.fixture(scope="module")
def absent_host():
    """fault-sprint for 3 s with 0.1 s bins, husky only joining at 100 s: it makes no frame."""
    sc = with_changes(cs.load_scenario("fault-sprint"), {
        "duration_s": 3.0, "timeline_bin_s": 0.1,
        "faults.scheduled": [{"at_s": 100.0, "kind": "join", "device": "husky"}]})
    world = World(sc, "auction", 0)
    world.run()
    return world


def test_a_host_without_frames_has_zero_rates(absent_host):
    s = cs.summarize(absent_host)
    husky = s.hosts["husky"]
    assert husky["success_rate"] == 0.0
    for p in husky["pipelines"].values():
        assert (p["generated"], p["success_rate"], p["fps"], p["offload_share"]) == (0, 0.0, 0.0, 0.0)
    assert 0.0 < s.hosts["jackal"]["success_rate"] <= 1.0


def test_timelines_have_one_row_per_whole_bin_and_empty_bins_are_zero(absent_host):
    """3.0 / 0.1 is 29.999999999999996 in floating point: still 30 bins."""
    s = cs.summarize(absent_host)
    for host, pipelines in s.timeline["pipelines"].items():
        for series in pipelines.values():
            assert {len(v) for v in series.values()} == {30}, host
    for series in s.timeline["pipelines"]["husky"].values():
        assert series["fps"] == [0.0] * 30 and series["success"] == [0.0] * 30
        assert series["latency_mean_s"] == [0.0] * 30 and series["latency_max_s"] == [0.0] * 30


def test_the_wall_time_is_what_the_caller_measured(absent_host):
    assert cs.summarize(absent_host).wall_time_s == 0.0
    assert cs.summarize(absent_host, 1.25).wall_time_s == 1.25


def test_an_ad_hoc_map_has_no_access_point():
    s = cs.run("fault-sprint", "local", seed=0, duration_s=1.0)
    assert cs.load_scenario("fault-sprint").network.topology == "ad_hoc"
    assert s.timeline["access_point_m"] is None
    positioned = with_changes(cs.load_scenario("fault-sprint"), {"network.access_point_position_m": [5.0, 5.0]})
    assert cs.run(positioned, "local", seed=0, duration_s=1.0).timeline["access_point_m"] is None
    s = cs.run("paper-3robots", "local", seed=0, duration_s=1.0)
    assert s.timeline["access_point_m"] == [30.0, 20.0]


def test_a_stage_that_does_not_fit_is_an_infeasible_placement():
    sc = with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 1.0})
    profiles = resolve_profiles(sc, sc.base_dir)
    laptop = profiles["laptop"]
    profiles["laptop"] = laptop.model_copy(update={"compute": laptop.compute.model_copy(update={"ram_mb": 1.0})})
    world = World(sc, "auction", 0, profiles=profiles)
    world.run()
    placement = cs.summarize(world).devices["laptop"]["placement"]
    assert set(placement.values()) == {"infeasible"} and len(placement) > 0
    assert "infeasible" not in cs.summarize(world).devices["husky"]["placement"].values()


class _Masks(cs.Scheduler):
    """Stands in for the RL policy, which bids for a device of a profile it was not trained on
    with the policy of another, and says so through ``device_notes``."""

    masked = {"laptop": "husky"}  # an attribute of this name is not read: only the contract is

    def device_notes(self):
        return {"husky": {"policy_profile": "jackal"}}

    def bids(self, request, bidders):
        return [0.0 if b.is_host else float("inf") for b in bidders]


def test_a_device_bidding_with_another_profiles_policy_says_which():
    world = World(with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 1.0}), _Masks(), 0)
    world.run()
    devices = cs.summarize(world).devices
    assert devices["husky"]["policy_profile"] == "jackal"
    assert [d for d in devices if "policy_profile" in devices[d]] == ["husky"]


def test_a_note_that_is_not_a_summary_field_is_refused():
    class Typo(_Masks):
        def device_notes(self):
            return {"husky": {"policy_profil": "jackal"}}

    world = World(with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 1.0}), Typo(), 0)
    world.run()
    with pytest.raises(SchedulerError, match=r"failed in device_notes\(\).*'policy_profil' is not a field"):
        cs.summarize(world)


def test_a_hosts_success_is_its_success_rate(absent_host):
    s = cs.summarize(absent_host)
    assert s.success("jackal") == s.hosts["jackal"]["success_rate"] > 0.0
