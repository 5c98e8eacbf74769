"""Phase B: returns, GAE over chains, and advantage-weighted regression."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from cohortsim.rl.awr import AWRConfig, train_awr  # noqa: E402
from cohortsim.rl.dataset import valid_rows  # noqa: E402
from cohortsim.rl.networks import Critic, SharedActor  # noqa: E402
from cohortsim.rl.returns import ShapedReward, decision_rewards, gae  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM, state_dim  # noqa: E402
from tests.test_bc import _data  # noqa: E402


def test_gae_matches_a_hand_computation_and_stops_at_chain_ends():
    r = np.array([1.0, 0.0, 2.0, 5.0])
    v = np.array([0.5, 0.2, 1.0, 3.0])
    chains = np.array([7, 7, 7, 9])
    g, lam = 0.9, 0.8
    adv, ret = gae(r, v, chains, g, lam)
    d2 = 2.0 - 1.0
    d1 = 0.0 + g * 1.0 - 0.2
    d0 = 1.0 + g * 0.2 - 0.5
    assert adv[2] == pytest.approx(d2)
    assert adv[1] == pytest.approx(d1 + g * lam * d2)
    assert adv[0] == pytest.approx(d0 + g * lam * (d1 + g * lam * d2))
    assert adv[3] == pytest.approx(5.0 - 3.0)  # a one-stage chain: no bootstrap from chain 7
    assert np.allclose(ret, adv + v)


def test_terminal_reward_counts_success_and_misses():
    a = _data(duration=40.0)
    r = decision_rewards(a, ShapedReward(deadline=2.0, energy_per_j=0.0, time=0.0))
    done = a["done"]
    assert np.all(r[~done] == 0.0)
    assert np.all(r[done & a["success"]] == 1.0) and np.all(r[done & ~a["success"]] == -2.0)


def test_awr_fits_the_critic_and_bounds_its_weights():
    a = _data(duration=60.0)
    torch.manual_seed(1)
    actor, critic = SharedActor(AGENT_DIM), Critic(state_dim(3))
    cfg = AWRConfig(beta=1.0, critic_epochs=6, actor_epochs=3)
    log = train_awr(actor, critic, a, valid_rows(a), cfg, ShapedReward(), torch.Generator().manual_seed(1))
    assert log["critic_loss"][-1] < log["critic_loss"][0]
    assert log["actor_loss"][-1] < log["actor_loss"][0]
    assert np.exp(-1) - 1e-6 <= log["weight_min"][0] and log["weight_max"][0] <= np.exp(1) + 1e-6
    assert log["critic_r2"][0] > 0.1
