"""Cheap proofs that the RL pieces learn: synthetic BC and AWR, masking, duals, GAE."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from cohortsim.rl.awr import AWRConfig, train_awr  # noqa: E402
from cohortsim.rl.bc import BCConfig, agreement, bc_loss, train_bc  # noqa: E402
from cohortsim.rl.mappo import Duals, PPOConfig, ppo_losses  # noqa: E402
from cohortsim.rl.networks import Critic, RunningNorm, SharedActor, bid_to_u  # noqa: E402
from cohortsim.rl.returns import ShapedReward, gae  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM, C_DIM, LOCAL_DIM, state_dim  # noqa: E402

SLOTS = 3


def synthetic(n: int, seed: int, noise_share: float = 0.0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """One-decision chains whose expert bid is a fixed function of the bidder's observation.

    With ``noise_share`` > 0 that share of rows has uniformly random bids instead, and those
    chains fail (reward -1) while the expert's succeed (+1). Returns the dataset and the
    expert's bids.
    """
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, SLOTS, AGENT_DIM)).astype(np.float32)
    w = np.random.default_rng(99).normal(size=AGENT_DIM)
    expert = (200.0 * (np.tanh(obs @ w / np.sqrt(AGENT_DIM)) + 1.0)).astype(np.float32)
    mask = rng.random((n, SLOTS)) < 0.8
    mask[np.arange(n), rng.integers(0, SLOTS, n)] = True  # at least one bidder
    noisy = rng.random(n) < noise_share
    bids = np.where(noisy[:, None], rng.uniform(0, 400, (n, SLOTS)), expert).astype(np.float32)
    bids[~mask] = np.nan
    winner = np.where(mask, np.nan_to_num(bids, nan=1e9), 1e9).argmin(1)
    data = {"obs": obs, "bids": bids, "mask": mask, "winner": winner.astype(np.int16),
            "c": obs[np.arange(n), winner, LOCAL_DIM:LOCAL_DIM + C_DIM],
            "host": np.zeros(n, np.int16), "frame_id": np.arange(n), "seed": np.zeros(n, np.int64),
            "time_s": np.zeros(n), "t_end": np.zeros(n), "service_s": np.zeros(n),
            "done": np.ones(n, bool), "success": ~noisy}
    return data, expert


def test_bc_reaches_near_complete_agreement_on_a_synthetic_expert():
    a, _ = synthetic(3000, seed=0)
    test, _ = synthetic(1000, seed=1)
    t = {k: torch.as_tensor(test[k]) for k in ("obs", "mask")}
    win = torch.as_tensor(test["winner"].astype(np.int64))
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    chance = float(np.mean(1.0 / test["mask"].sum(1)))
    untrained = agreement(actor, t["obs"], t["mask"], win)
    assert untrained < chance + 0.1  # an untrained actor is no better than a coin
    train_bc(actor, a, np.ones(3000, bool), np.ones(3000), BCConfig(epochs=40),
             torch.Generator().manual_seed(0))
    assert agreement(actor, t["obs"], t["mask"], win) > 0.95


def test_awr_beats_bc_on_noisy_demonstrations():
    a, expert = synthetic(3000, seed=2, noise_share=0.5)
    rows = np.ones(3000, bool)
    reward = ShapedReward(deadline=1.0, energy_per_j=0.0, time=0.0)

    def error(actor: SharedActor) -> float:  # distance of the mean bid from the expert's, in u
        with torch.no_grad():
            mean, _ = actor(torch.as_tensor(a["obs"]))
        target = bid_to_u(torch.as_tensor(expert))
        return float(((mean - target) ** 2)[torch.as_tensor(a["mask"])].mean())

    torch.manual_seed(3)
    bc = SharedActor(AGENT_DIM)
    train_bc(bc, a, rows, np.ones(3000), BCConfig(epochs=15, temperature=1.0, nll_weight=1.0),
             torch.Generator().manual_seed(3))
    torch.manual_seed(3)
    awr = SharedActor(AGENT_DIM)
    awr.norm.update(torch.as_tensor(a["obs"][a["mask"]]))
    train_awr(awr, Critic(state_dim(SLOTS)), a, rows,
              AWRConfig(beta=1.0, critic_epochs=5, actor_epochs=15, lr=1e-3), reward,
              torch.Generator().manual_seed(3))
    assert error(awr) < 0.5 * error(bc)  # measured: 0.013 against 0.059


def _garbage_in_masked_slots(b: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    g = {k: v.clone() for k, v in b.items()}
    off = ~g["mask"]
    g["obs"][off] = 1e3
    for k in ("u", "logp", "bids"):
        if k in g:
            g[k][off] = 77.0
    return g


def _grads(module: torch.nn.Module) -> list[torch.Tensor]:
    return [p.grad.clone() for p in module.parameters() if p.grad is not None]


def test_masked_slots_change_neither_losses_nor_gradients():
    a, _ = synthetic(64, seed=4)
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    cfg = BCConfig()
    b = {"obs": torch.as_tensor(a["obs"]), "bids": torch.as_tensor(np.nan_to_num(a["bids"], nan=0.0)),
         "mask": torch.as_tensor(a["mask"])}
    results = []
    for batch in (b, _garbage_in_masked_slots(b)):
        actor.zero_grad()
        loss, _ = bc_loss(actor, batch["obs"], batch["bids"], batch["mask"],
                          torch.as_tensor(a["winner"].astype(np.int64)), torch.ones(64), cfg)
        loss.backward()
        results.append((float(loss.detach()), _grads(actor)))
    assert results[0][0] == results[1][0]
    assert all(torch.equal(x, y) for x, y in zip(results[0][1], results[1][1], strict=True))

    critic, vnorm = Critic(state_dim(SLOTS)), RunningNorm(1)
    with torch.no_grad():
        mean, std = actor(b["obs"])
        u = mean + 0.1 * torch.randn(mean.shape, generator=torch.Generator().manual_seed(1))
        logp = torch.distributions.Normal(mean, std).log_prob(u) - 0.05
    p = {"obs": b["obs"], "u": u, "logp": logp, "mask": b["mask"], "adv": torch.randn(64),
         "ret": torch.randn(64, dtype=torch.float64), "state": torch.randn(64, state_dim(SLOTS))}
    out = []
    for batch in (p, _garbage_in_masked_slots(p)):
        actor.zero_grad()
        per_slot, v_loss, ent, _ = ppo_losses(actor, critic, vnorm, batch, PPOConfig())
        (per_slot.sum() - 0.01 * ent).backward()
        out.append((float(per_slot.sum()), float(ent), _grads(actor)))
    assert out[0][:2] == out[1][:2]
    assert all(torch.equal(x, y) for x, y in zip(out[0][2], out[1][2], strict=True))


def test_dual_rises_while_violated_and_stays_zero_otherwise():
    d = Duals({"husky": 100.0}, miss_limit=0.1)
    for _ in range(5):
        d.step(0.1, {"husky": 150.0}, miss_rate=0.3)
    assert d.energy["husky"] == pytest.approx(5 * 0.1 * 0.5)
    assert d.deadline == pytest.approx(5 * 0.1 * 0.2)
    for _ in range(100):  # satisfied: projected back to 0, never below
        d.step(0.1, {"husky": 50.0}, miss_rate=0.0)
    assert d.energy["husky"] == 0.0 and d.deadline == 0.0
    free = Duals({"husky": 1e9}, miss_limit=1.0)
    for _ in range(10):
        free.step(0.1, {"husky": 300.0}, miss_rate=0.9)
    assert free.energy["husky"] == 0.0 and free.deadline == 0.0
    none = Duals()
    none.step(0.1, {"husky": 300.0}, miss_rate=1.0)
    assert none.energy == {} and none.deadline == 0.0


def test_gae_truncation_bootstraps_and_termination_does_not():
    r = np.array([1.0, 2.0, 0.5])
    v = np.array([0.3, 0.6, 0.4])
    chains = np.array([1, 1, 2])
    g, lam = 0.9, 0.5
    adv_t, _ = gae(r, v, chains, g, lam)  # both chains terminated
    boot = np.array([0.0, 5.0, 0.0])  # chain 1 truncated after row 1 with V(s') = 5
    adv_tr, ret_tr = gae(r, v, chains, g, lam, bootstrap=boot)
    d1_term, d1_trunc = 2.0 - 0.6, 2.0 + g * 5.0 - 0.6
    d0 = 1.0 + g * 0.6 - 0.3
    assert adv_t[1] == pytest.approx(d1_term) and adv_tr[1] == pytest.approx(d1_trunc)
    assert adv_t[0] == pytest.approx(d0 + g * lam * d1_term)
    assert adv_tr[0] == pytest.approx(d0 + g * lam * d1_trunc)
    assert adv_t[2] == adv_tr[2] == pytest.approx(0.5 - 0.4)
    assert np.allclose(ret_tr, adv_tr + v)
