"""The clock what-if (``--clock-period``): the actor also sees the phase of the run's clock.
Its fields, that the critic's state ignores them, the card and the checks that load it, the
deployed scheduler's observation, and a training run end to end."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import cohortsim as cs  # noqa: E402
from cohortsim.config.loading import load_scenario, with_changes  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.kernel.world import World  # noqa: E402
from cohortsim.rl.checkpoint import load_policy, save_policy  # noqa: E402
from cohortsim.rl.mappo import PPOConfig  # noqa: E402
from cohortsim.rl.networks import SharedActor  # noqa: E402
from cohortsim.rl.scheduler import RLScheduler  # noqa: E402
from cohortsim.rl.spec import (  # noqa: E402
    AGENT_DIM,
    AGENT_FIELDS,
    CLOCK_FIELDS,
    actor_fields,
    clock_phase,
    global_state,
    with_clock,
)
from cohortsim.rl.trainer import Trainer, TrainSettings  # noqa: E402
from tests.config.test_bad_input import assert_bad, cli  # noqa: E402


def test_the_clock_fields_are_the_phase_of_each_decisions_time_in_its_period():
    assert actor_fields(None) == AGENT_FIELDS and actor_fields(90.0) == AGENT_FIELDS + CLOCK_FIELDS
    obs = np.arange(2 * 3 * AGENT_DIM, dtype=np.float32).reshape(2, 3, AGENT_DIM)
    assert with_clock(obs, np.array([0.0, 1.0]), None) is obs
    out = with_clock(obs, np.array([22.5, 135.0]), 90.0)  # a quarter and a half (mod 90) of the period
    assert out.shape == (2, 3, AGENT_DIM + 2) and out.dtype == np.float32
    np.testing.assert_array_equal(out[..., :AGENT_DIM], obs)
    np.testing.assert_allclose(out[0, :, AGENT_DIM:], [[1.0, 0.0]] * 3, atol=1e-7)
    np.testing.assert_allclose(out[1, :, AGENT_DIM:], [[0.0, -1.0]] * 3, atol=1e-7)
    assert [round(float(x), 9) for x in clock_phase(180.0 + 22.5, 90.0)] == [1.0, 0.0]


def test_the_critics_state_is_the_same_with_or_without_the_clock():
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(3, AGENT_DIM)).astype(np.float32)
    clocked = with_clock(obs[None], np.array([40.0]), 90.0)[0]
    mask = [True, False, True]
    np.testing.assert_array_equal(global_state(list(clocked), mask), global_state(list(obs), mask))


def test_a_clock_policys_card_names_its_fields_and_loads_back_with_its_width(tmp_path):
    actor = SharedActor(AGENT_DIM + 2, hidden=8)
    save_policy(tmp_path / "p", actor, {"profiles": ["husky"], "clock_period_s": 90.0})
    card = json.loads((tmp_path / "p" / "card.json").read_text())
    assert card["observation_fields"][-2:] == list(CLOCK_FIELDS) and card["clock_period_s"] == 90.0
    back, _ = load_policy(tmp_path / "p")
    assert back.mu[0].in_features == AGENT_DIM + 2
    with pytest.raises(ValueError, match=f"the actor takes {AGENT_DIM} fields, the card names {AGENT_DIM + 2}"):
        save_policy(tmp_path / "q", SharedActor(AGENT_DIM, hidden=8), {"profiles": [], "clock_period_s": 90.0})
    card["observation_fields"] = list(AGENT_FIELDS)  # a card edited to drop the clock's fields
    (tmp_path / "p" / "card.json").write_text(json.dumps(card))
    with pytest.raises(ConfigError, match="observation_fields do not match this cohortsim's observation spec "
                                          rf"\({AGENT_DIM + 2} fields\)"):
        load_policy(tmp_path / "p")
    card["clock_period_s"] = 0.0
    (tmp_path / "p" / "card.json").write_text(json.dumps(card))
    with pytest.raises(ConfigError, match="clock_period_s"):
        load_policy(tmp_path / "p")


def test_the_deployed_scheduler_appends_the_clock_of_each_auction():
    seen = []

    class Probe(RLScheduler):
        def bids(self, request, bidders):  # noqa: ANN001, ANN201
            seen.append((request.now, self.observe(bidders)))
            return super().bids(request, bidders)

    actor = SharedActor(AGENT_DIM + 2, hidden=8)
    sched = Probe.__new__(Probe)
    sched._setup(actor, {"clock_period_s": 7.0}, sample=False)
    sc = with_changes(load_scenario("paper-3robots"), {"duration_s": 10.0})
    World(sc, sched, 0, base_dir=sc.base_dir).run()
    assert len(seen) > 50
    for now, obs in seen:
        assert obs.shape[1] == AGENT_DIM + 2
        np.testing.assert_allclose(obs[:, AGENT_DIM:], [[math.sin(2 * math.pi * (now % 7) / 7),
                                                         math.cos(2 * math.pi * (now % 7) / 7)]] * len(obs),
                                   atol=1e-6)


@pytest.mark.slow
def test_training_with_a_clock_writes_a_policy_that_sees_it(tmp_path):
    sc = with_changes(load_scenario("fault-sprint"), {"duration_s": 30.0})
    tr = Trainer(TrainSettings(scenario=sc, phases=("A", "C"), collect_seeds=1, collect_duration_s=30.0,
                               updates=2, episode_s=30.0, eval_seeds=(), clock_period_s=12.0,
                               ppo=PPOConfig(decisions_per_update=32)), tmp_path / "p")
    tr.run()
    card = json.loads((tmp_path / "p" / "card.json").read_text())
    assert card["clock_period_s"] == 12.0 and card["settings"]["clock_period_s"] == 12.0
    assert tr.actor.mu[0].in_features == AGENT_DIM + 2
    s = cs.run(sc, RLScheduler(policy=str(tmp_path / "p")), seed=0, duration_s=10)
    assert s.stages_executed > 0
    assert TrainSettings(scenario=sc, clock_period_s=12.0).identity() != TrainSettings(scenario=sc).identity()
    with pytest.raises(ConfigError, match=r"--clock-period: must be > 0 s, got -1"):
        Trainer(TrainSettings(scenario=sc, clock_period_s=-1.0, eval_seeds=()), tmp_path / "bad")


def test_the_cli_refuses_a_clock_period_that_is_not_a_positive_number(tmp_path):
    assert_bad(cli("train", "fault-sprint", "--out", str(tmp_path / "p"), "--clock-period", "0"),
               "--clock-period must be a finite number > 0 (got 0)")
