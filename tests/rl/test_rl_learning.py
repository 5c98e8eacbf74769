"""Cheap proofs that the RL pieces learn: synthetic BC and AWR, masking, duals, the numpy actor."""

from __future__ import annotations

import numpy as np
import pytest

from tests.paths import ROOT

torch = pytest.importorskip("torch")

from cohortsim.rl.awr import AWRConfig, train_awr  # noqa: E402
from cohortsim.rl.bc import BCConfig, agreement, bc_loss, train_bc  # noqa: E402
from cohortsim.rl.mappo import (  # noqa: E402
    Duals,
    PPOConfig,
    actor_loss,
    combined_advantage,
    violation,
    window_score,
)
from cohortsim.rl.networks import Critic, NumpyActor, RunningNorm, SharedActor  # noqa: E402
from cohortsim.rl.reward import RewardWeights  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM, C_DIM, LOCAL_DIM, state_dim  # noqa: E402

SLOTS = 3


def synthetic(n: int, seed: int, noise_share: float = 0.0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """One-decision chains whose expert bid is a fixed function of the bidder's observation.

    With ``noise_share`` > 0 that share of rows has uniformly random bids instead, and those
    decisions are followed by a miss (reward -1) while the expert's are followed by a success
    (+1). Returns the dataset and the expert's bids.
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
            "done": np.ones(n, bool), "success": ~noisy, "successes": (~noisy).astype(float),
            "misses": noisy.astype(float), "energy_j": np.zeros((n, SLOTS))}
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
    a, _ = synthetic(3000, seed=2, noise_share=0.5)
    clean, _ = synthetic(1000, seed=5)
    rows = np.ones(3000, bool)
    t = {k: torch.as_tensor(clean[k]) for k in ("obs", "mask")}
    win = torch.as_tensor(clean["winner"].astype(np.int64))

    torch.manual_seed(3)
    bc = SharedActor(AGENT_DIM)
    train_bc(bc, a, rows, np.ones(3000), BCConfig(epochs=15), torch.Generator().manual_seed(3))
    torch.manual_seed(3)
    awr = SharedActor(AGENT_DIM)
    awr.norm.update(torch.as_tensor(a["obs"][a["mask"]]))
    # gamma 0: each decision's own reward is its return (the rows are unrelated auctions)
    train_awr(awr, Critic(state_dim(SLOTS)), RunningNorm(1), a, rows,
              AWRConfig(gamma=0.0, beta=1.0, critic_epochs=5, actor_epochs=15, lr=1e-3),
              RewardWeights(energy_per_j=0.0), torch.Generator().manual_seed(3))
    bc_ok, awr_ok = agreement(bc, t["obs"], t["mask"], win), agreement(awr, t["obs"], t["mask"], win)
    assert awr_ok > bc_ok + 0.05, (awr_ok, bc_ok)


def _garbage_in_masked_slots(b: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    g = {k: v.clone() for k, v in b.items()}
    off = ~g["mask"]
    g["obs"][off] = 1e3
    if "bids" in g:  # per-slot actions (BC); PPO's winner and logp are per decision
        g["bids"][off] = 77.0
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

    with torch.no_grad():
        dist = actor.winner_dist(b["obs"], b["mask"])
        winner = dist.probs.argmax(-1)
        logp = dist.log_prob(winner) - 0.05
    p = {"obs": b["obs"], "mask": b["mask"], "winner": winner, "logp": logp, "adv": torch.randn(64)}
    out = []
    for batch in (p, _garbage_in_masked_slots(p)):
        actor.zero_grad()
        surr, ent, pen, _ = actor_loss(actor, batch, PPOConfig())
        (surr.sum() - 0.01 * ent + pen).backward()
        out.append((float(surr.sum().detach()), float(ent.detach()), float(pen.detach()), _grads(actor)))
    assert out[0][:3] == out[1][:3]
    assert all(torch.equal(x, y) for x, y in zip(out[0][3], out[1][3], strict=True))


ASCENT = PPOConfig(dual_lr=0.1, dual_kp=0.0, dual_kd=0.0, dual_cap=float("inf"))  # plain dual ascent


def test_dual_rises_while_violated_and_stays_zero_otherwise():
    """K_p = K_d = 0 without a cap is the projected sub-gradient step [lambda + K_i e]_+."""
    d = Duals({"husky": 100.0}, miss_limit=0.1)
    for _ in range(5):
        d.step(ASCENT, {"husky": 150.0}, miss_rate=0.3)
    assert d.energy["husky"] == pytest.approx(5 * 0.1 * 0.5)
    assert d.deadline == pytest.approx(5 * 0.1 * 0.2)
    for _ in range(100):  # satisfied: projected back to 0, never below
        d.step(ASCENT, {"husky": 50.0}, miss_rate=0.0)
    assert d.energy["husky"] == 0.0 and d.deadline == 0.0
    free = Duals({"husky": 1e9}, miss_limit=1.0)
    for _ in range(10):
        free.step(ASCENT, {"husky": 300.0}, miss_rate=0.9)
    assert free.energy["husky"] == 0.0 and free.deadline == 0.0
    none = Duals()
    none.step(ASCENT, {"husky": 300.0}, miss_rate=1.0)
    assert none.energy == {} and none.deadline == 0.0 and none.keys() == []


def test_pid_dual_answers_at_once_and_falls_with_the_violation():
    """K_p alone: lambda = K_p e while violated, 0 as soon as the constraint holds."""
    cfg = PPOConfig(dual_lr=0.0, dual_kp=2.0, dual_kd=0.0)
    d = Duals(miss_limit=0.5)
    d.step(cfg, {}, miss_rate=0.8)
    assert d.deadline == pytest.approx(0.6)
    d.step(cfg, {}, miss_rate=0.7)
    assert d.deadline == pytest.approx(0.4)
    d.step(cfg, {}, miss_rate=0.4)
    assert d.deadline == 0.0


def test_pid_dual_derivative_acts_on_a_rise_only():
    cfg = PPOConfig(dual_lr=0.0, dual_kp=1.0, dual_kd=5.0)
    d = Duals(miss_limit=0.5)
    d.step(cfg, {}, miss_rate=0.6)  # the first error has no predecessor: no rise
    assert d.deadline == pytest.approx(0.1)
    d.step(cfg, {}, miss_rate=0.7)
    assert d.deadline == pytest.approx(0.2 + 5.0 * 0.1)
    d.step(cfg, {}, miss_rate=0.65)  # still violated but falling: the D term is 0, not negative
    assert d.deadline == pytest.approx(0.15)


def test_pid_dual_is_capped_without_wind_up():
    """At the cap the integral stops growing, so one satisfied update brings lambda under the
    cap (plain ascent would sit at the cap for as many updates as it spent above it)."""
    cfg = PPOConfig(dual_lr=0.1, dual_kp=0.0, dual_kd=0.0, dual_cap=1.0)
    d = Duals(miss_limit=0.1)
    for _ in range(200):
        d.step(cfg, {}, miss_rate=0.6)
        assert d.deadline <= 1.0
    assert d.deadline == 1.0
    assert d.integral["deadline"] == pytest.approx(10.0)  # cap / K_i, not 200 * 0.5
    d.step(cfg, {}, miss_rate=0.05)
    assert d.deadline == pytest.approx(0.1 * (10.0 - 0.05))
    again = Duals(miss_limit=0.1)
    again.load(d.state())
    assert again.integral == d.integral and again.deadline == d.deadline


def test_pipeline_and_host_duals_leave_nan_windows_alone():
    d = Duals(pipeline_miss_limit={"sam": 0.5}, host_miss_limit={"spot": 0.6})
    one = PPOConfig(dual_lr=1.0, dual_kp=0.0, dual_kd=0.0, dual_cap=float("inf"))
    d.step(one, {}, miss_rate=0.9, pipeline_miss={"sam": 0.8, "clip": 0.99}, host_miss={"spot": 0.9})
    assert d.pipeline == {"sam": pytest.approx(0.3)} and d.host == {"spot": pytest.approx(0.3)}
    d.step(one, {}, miss_rate=0.9, pipeline_miss={"sam": float("nan")}, host_miss={"spot": float("nan")})
    assert d.pipeline == {"sam": pytest.approx(0.3)} and d.host == {"spot": pytest.approx(0.3)}
    for _ in range(10):  # satisfied: back to 0, never below
        d.step(one, {}, miss_rate=0.0, pipeline_miss={"sam": 0.1}, host_miss={"spot": 0.1})
    assert d.pipeline == {"sam": 0.0} and d.host == {"spot": 0.0}
    assert "host" not in Duals().state()  # unconstrained runs save no host duals


def test_cost_columns_follow_the_constraint_keys():
    """One cost column per constraint, in keys() order: energy over the limit's joules, the
    fleet's graded cost, a pipeline's, a host's."""
    d = Duals({"spot": 200.0}, miss_limit=0.5, pipeline_miss_limit={"sam": 0.5},
              host_miss_limit={"husky": 0.7})
    assert d.keys() == ["energy:spot", "deadline", "pipeline:sam", "host:husky"]
    b = {"time_s": np.array([0.0, 1.0]), "energy_j": np.array([[5.0, 400.0], [1.0, 100.0]]),
         "cost": np.array([1.5, 0.25]), "pipe_cost": np.array([[0.5, 1.0], [0.0, 0.25]]),
         "host_cost": np.array([[0.75, 0.0], [0.0, 0.0]])}
    c = d.costs(b, ["husky", "spot"], ["clip", "sam"], ["husky", "spot"])
    assert c.tolist() == [[2.0, 1.5, 1.0, 0.75], [0.5, 0.25, 0.25, 0.0]]
    assert Duals().costs(b, ["husky", "spot"]).shape == (2, 0)


def test_combined_advantage_moves_the_direction_not_the_size():
    """(A_r - sum lambda_i A_c,i) / (1 + sum lambda_i) on normalised advantages: lambda 0 is the
    reward's advantage; a large lambda points the step against the cost."""
    adv_r = np.array([1.0, -1.0, 1.0, -1.0])
    adv_c = np.array([[3.0], [3.0], [-1.0], [-1.0]])  # normalised: [1, 1, -1, -1]
    assert combined_advantage(adv_r, adv_c, np.array([0.0])) == pytest.approx(adv_r, abs=1e-7)
    assert combined_advantage(adv_r, adv_c, np.array([1.0])) == pytest.approx([0.0, -1.0, 1.0, 0.0], abs=1e-7)
    big = combined_advantage(adv_r, adv_c, np.array([1e6]))
    assert big == pytest.approx([-1.0, -1.0, 1.0, 1.0], abs=1e-5)
    assert combined_advantage(adv_r, np.zeros((4, 0)), np.zeros(0)) == pytest.approx(adv_r)


def test_window_score_prefers_feasible_then_reward_then_smaller_violation():
    d = Duals({"husky": 100.0}, miss_limit=0.5, host_miss_limit={"spot": 0.8})

    def row(w: float, miss: float, spot: float, reward: float) -> dict:
        return {"energy_w_husky": w, "miss_rate": miss, "success_rate_spot": spot, "mean_reward": reward}

    feasible_low = [row(90, 0.4, 0.3, 1.0), row(100, 0.5, 0.2, 2.0)]
    feasible_high = [row(90, 0.4, 0.3, 5.0)]
    slightly_off = [row(110, 0.4, 0.3, 50.0)]  # energy 10 % over its limit
    far_off = [row(100, 0.9, 0.1, 90.0)]  # misses 0.4 over, spot 0.1 under its floor
    assert violation(d, feasible_low) == 0.0
    assert violation(d, slightly_off) == pytest.approx(0.1)
    assert violation(d, far_off) == pytest.approx(0.4 + 0.1)
    order = sorted([far_off, slightly_off, feasible_low, feasible_high], key=lambda w: window_score(d, w))
    assert order == [far_off, slightly_off, feasible_low, feasible_high]
    nan = [row(90, 0.4, float("nan"), 1.0)]  # spot resolved nothing in the window: not counted
    assert violation(d, nan) == 0.0


def test_numpy_actor_matches_the_torch_actor():
    torch.manual_seed(0)
    actor = SharedActor(AGENT_DIM)
    obs = torch.as_tensor(np.random.default_rng(0).normal(3.0, 50.0, (500, AGENT_DIM)).astype(np.float32))
    actor.norm.update(obs[:300])
    with torch.no_grad():
        for p in actor.mu.parameters():
            p.mul_(3.0)  # saturate some tanh units too
        mean, tau = actor(obs)
    fast = NumpyActor(actor)
    got = fast(obs.numpy())
    assert np.max(np.abs(got - mean.numpy())) < 1e-5
    assert fast.tau == pytest.approx(float(tau[0]))
    assert np.std(got) > 0.1  # not a constant network


def test_numpy_actor_matches_the_shipped_policy_on_real_observations():

    import cohortsim as cs
    from cohortsim.rl.checkpoint import load_policy
    from cohortsim.rl.dataset import collect_run

    actor, _ = load_policy(ROOT / "policies" / "cohort-paper")
    _, a = collect_run(cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 60.0}),
                       "auction", 3)
    obs = a["obs"][a["mask"]]
    with torch.no_grad():
        mean, _ = actor(torch.as_tensor(obs))
    assert len(obs) > 1000
    assert np.max(np.abs(NumpyActor(actor)(obs) - mean.numpy())) < 1e-5  # measured: 9e-7
