"""Phase A (behaviour cloning) learns the auction's winners, deterministically under the seed."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import cohortsim as cs  # noqa: E402
from cohortsim.rl.bc import BCConfig, agreement, train_bc  # noqa: E402
from cohortsim.rl.dataset import (  # noqa: E402
    collect_run,
    split_by_chain,
    valid_rows,
    winner_weights,
)
from cohortsim.rl.networks import RunningNorm, SharedActor  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM  # noqa: E402


def _data(duration=60.0, seed=0):
    _, a = collect_run(cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": duration}),
                       "auction", seed)
    a["seed"] = np.full(len(a["winner"]), seed)
    return a


def _fit(a, seed):
    torch.manual_seed(seed)
    actor = SharedActor(AGENT_DIM)
    v = valid_rows(a)
    train, val = split_by_chain(a, seed=seed)
    log = train_bc(actor, a, train & v, winner_weights(a["winner"], 3), BCConfig(epochs=8),
                   torch.Generator().manual_seed(seed))
    t = {k: torch.as_tensor(a[k][val & v]) for k in ("obs", "mask")}
    ag = agreement(actor, t["obs"], t["mask"], torch.as_tensor(a["winner"][val & v].astype(np.int64)))
    return actor, log, ag


def test_bc_learns_the_auctions_winner_and_is_deterministic():
    a = _data()
    _, val = split_by_chain(a, seed=0)
    rows = val & valid_rows(a)
    host_always = float(np.mean(a["winner"][rows] == a["host"][rows]))  # the simplest rule
    actor, log, val_agreement = _fit(a, 0)
    assert log[-1]["loss"] < log[0]["loss"]
    # measured 0.84 against 0.79 (60 s, seed 0). Under the callback model the auction keeps
    # most stages home (every CLIP node is nearly full with its own frames), so the host is
    # already a strong rule; the margin is what BC learns beyond it
    assert val_agreement > host_always + 0.025 and val_agreement > 0.8
    _, log2, val2 = _fit(a, 0)
    assert [e["loss"] for e in log] == [e["loss"] for e in log2] and val2 == val_agreement


def test_running_norm_matches_batch_statistics():
    x = torch.randn(1000, 5, dtype=torch.float64) * 3 + 7
    norm = RunningNorm(5)
    for chunk in x.split(137):
        norm.update(chunk)
    assert torch.allclose(norm.mean, x.mean(0), atol=1e-6)
    assert torch.allclose(norm.var, x.var(0, unbiased=False), atol=1e-4)


def test_multi_head_view_of_an_auction():
    bids = torch.tensor([[10.0, 50.0, 400.0]])
    mask = torch.tensor([[True, True, False]])
    local, target = SharedActor.views(bids, mask, torch.tensor([0]))
    assert 0.5 < float(local) < 1.0
    assert torch.allclose(target, torch.tensor([[0.0, 1.0, 0.0]]))  # the only available peer
