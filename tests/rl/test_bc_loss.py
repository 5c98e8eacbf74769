"""Phase A's loss on hand-worked cases: the masked cross-entropy of the auction's winner under
the softmin of the mean bids, plus the squared error of the logged bids, weighted per row."""

from __future__ import annotations

import math

import pytest

torch = pytest.importorskip("torch")

from cohortsim.rl.bc import BCConfig, bc_loss  # noqa: E402

pytestmark = pytest.mark.torch


class FixedActor:
    """An actor whose mean bids (u in [-1, 1]) are given: the loss alone is under test."""

    def __init__(self, mean: list[list[float]]) -> None:
        self.mean = torch.tensor(mean)

    def __call__(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.mean, torch.ones_like(self.mean)


def _loss(mean, bids, mask, winner, weight, **cfg):  # noqa: ANN001, ANN202
    obs = torch.zeros(len(mean), len(mean[0]), 1)
    loss, parts = bc_loss(FixedActor(mean), obs, torch.tensor(bids, dtype=torch.float32), torch.tensor(mask),
                          torch.tensor(winner), torch.tensor(weight), BCConfig(temperature=0.05, **cfg))
    return float(loss), parts


def test_the_wrong_winner_costs_its_logit_gap_and_the_weight_scales_it():
    # u = -0.5 and 0.5 at temperature 0.05: logits 10 and -10; the bids are exactly the means
    loss, parts = _loss([[-0.5, 0.5]], [[100.0, 300.0]], [[True, True]], [1], [2.0])
    ce = 20.0 + math.log1p(math.exp(-20.0))
    assert parts["bid_mse"] == 0.0 and parts["ce"] == pytest.approx(ce)
    assert loss == pytest.approx(2.0 * ce)
    right, _ = _loss([[-0.5, 0.5]], [[100.0, 300.0]], [[True, True]], [0], [2.0])
    assert right == pytest.approx(0.0, abs=1e-6)  # 2 log(1 + e^-20), 4e-9: zero in float32


def test_the_bid_error_is_averaged_over_the_bidders_and_weighted_by_bid_weight():
    # the logged bids 200, 200 are u = 0, 0 against means -0.5, 0.5: squared errors 0.25 each
    for bid_weight in (1.0, 2.0):
        loss, parts = _loss([[-0.5, 0.5]], [[200.0, 200.0]], [[True, True]], [0], [1.0], bid_weight=bid_weight)
        assert parts["bid_mse"] == pytest.approx(0.25)
        assert loss == pytest.approx(math.log1p(math.exp(-20.0)) + bid_weight * 0.25)


def test_a_masked_bidder_neither_competes_nor_counts_in_the_bid_error():
    # slot 1 is masked out (its bid is NaN, as logged): the winner is certain, the error is slot 0's
    loss, parts = _loss([[-0.5, 0.9]], [[200.0, float("nan")]], [[True, False]], [0], [1.0])
    assert parts["ce"] == 0.0 and parts["bid_mse"] == pytest.approx(0.25)
    assert loss == pytest.approx(0.25)
