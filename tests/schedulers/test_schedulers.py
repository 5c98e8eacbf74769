"""The scheduler registry and plugin contract."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.protocol.auction import clip_bid, winner_index
from cohortsim.protocol.registry import SchedulerError, make_scheduler


class AlwaysHost(cs.Scheduler):
    """A plugin defined outside the package: bids 0 for the host and 400 for everyone else."""

    name = "always-host"

    def bids(self, request, bidders):
        return [0.0 if b.is_host else 400.0 for b in bidders]


def test_builtins_and_did_you_mean():
    assert {"local", "auction"} <= set(cs.available_schedulers())
    with pytest.raises(SchedulerError, match="did you mean 'auction'"):
        make_scheduler("aucton")


def test_module_class_string_loads_a_plugin():
    sched = make_scheduler("tests.schedulers.test_schedulers:AlwaysHost")
    s = cs.run("paper-3robots", sched, duration_s=30)
    assert all(s.devices[r]["offload_share"] == 0.0 for r in ("husky", "jackal", "spot"))
    assert s.network["control_messages"] > 0  # it still runs the auction protocol


def test_winner_rule_clips_and_breaks_ties_towards_the_host():
    assert clip_bid(-5) == 0.0 and clip_bid(1e9) == 400.0 and clip_bid(float("nan")) == 400.0
    assert winner_index([500.0, 400.0, 401.0]) == 0  # all clip to 400: the host keeps it
    assert winner_index([12.0, 3.0, 3.0]) == 1


def test_bad_options_are_reported():
    with pytest.raises(SchedulerError, match="energy_weight"):
        make_scheduler("auction", energy_weight=-1)
    with pytest.raises(SchedulerError, match="takes no options"):
        make_scheduler("local", foo=1)
