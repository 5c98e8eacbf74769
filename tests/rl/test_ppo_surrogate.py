"""PPO's clipped surrogate on hand-worked cases: both signs of the advantage, each side of the
clip, the share of clipped ratios, and no gradient through a decision the clip holds."""

from __future__ import annotations

import math

import pytest

torch = pytest.importorskip("torch")

from cohortsim.rl.mappo import PPOConfig, actor_loss  # noqa: E402
from cohortsim.rl.networks import SharedActor  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM  # noqa: E402

pytestmark = pytest.mark.torch

RATIOS = [1.5, 1.5, 0.5, 0.5, 1.1]
ADVANTAGES = [1.0, -1.0, 1.0, -1.0, 2.0]
# -min(r A, clip(r, 0.8, 1.2) A), worked by hand
EXPECTED = [-1.2, 1.5, -0.5, 0.8, -2.2]


def _batch(actor: SharedActor) -> dict:
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(len(RATIOS), 3, AGENT_DIM, generator=gen)
    mask = torch.ones(len(RATIOS), 3, dtype=torch.bool)
    winner = torch.tensor([0, 1, 2, 0, 1])
    with torch.no_grad():
        now = actor.winner_dist(obs, mask).log_prob(winner)
    # the old policy's log-probability that makes exp(logp_now - logp_old) the wanted ratio
    old = now - torch.log(torch.tensor(RATIOS))
    return {"obs": obs, "mask": mask, "winner": winner, "logp": old, "adv": torch.tensor(ADVANTAGES)}


def test_the_surrogate_takes_the_pessimistic_side_of_the_clip_for_either_sign():
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    surr, _, _, clipped = actor_loss(actor, _batch(actor), PPOConfig(clip=0.2))
    assert surr.detach().tolist() == pytest.approx(EXPECTED, abs=1e-5)
    assert float(clipped) == pytest.approx(4 / 5)  # every ratio but 1.1 is outside [0.8, 1.2]


def test_a_decision_the_clip_holds_gives_no_gradient_and_one_it_does_not_hold_does():
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    b = _batch(actor)
    for i, held in ((0, True), (1, False), (2, False), (3, True), (4, False)):
        actor.zero_grad()
        surr, _, _, _ = actor_loss(actor, b, PPOConfig(clip=0.2))
        surr[i].backward()
        norm = math.sqrt(sum(float((p.grad ** 2).sum()) for p in actor.parameters() if p.grad is not None))
        assert (norm == 0.0) == held, (i, norm)


def test_a_wider_clip_lets_the_same_ratios_count_in_full():
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    surr, _, _, clipped = actor_loss(actor, _batch(actor), PPOConfig(clip=0.6))
    assert surr.detach().tolist() == pytest.approx([-1.5, 1.5, -0.5, 0.5, -2.2], abs=1e-5)
    assert float(clipped) == 0.0
