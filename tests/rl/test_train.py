"""Phase C and ``cohortsim train``: learning, duals, bit-for-bit resume, the CLI and its errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import cohortsim as cs  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.rl.awr import AWRConfig  # noqa: E402
from cohortsim.rl.bc import BCConfig  # noqa: E402
from cohortsim.rl.mappo import PPOConfig  # noqa: E402
from cohortsim.rl.trainer import Trainer, TrainSettings  # noqa: E402
from tests.config.test_bad_input import assert_bad, cli  # noqa: E402

TWO_ROBOTS = """
name: two-robots
description: Jackal hosts SAM at 4 FPS, far beyond its GPU; an idle Husky nearby can take it (stage model).
duration_s: 600
area: {width_m: 20.0, height_m: 20.0}
network: {topology: access_point, access_point_position_m: [10.0, 10.0]}
fleet:
  - id: jackal
    profile: stage/jackal
    role: host
    position_m: [8.0, 10.0]
    pipelines:
      - {name: sam, stages: [sam_detector, sam_encoder, sam_decoder], fps: 4.0, latency_budget_s: 1.8}
  - id: husky
    profile: stage/husky
    role: executor
    position_m: [12.0, 10.0]
"""


@pytest.fixture(scope="module")
def two_robots(tmp_path_factory):
    p = tmp_path_factory.mktemp("sc") / "two-robots.yaml"
    p.write_text(TWO_ROBOTS)
    return cs.load_scenario(p)


def _settings(sc, **kw) -> TrainSettings:
    base = dict(scenario=sc, phases=("C",), updates=6, episode_s=15.0, eval_seeds=(),
                ppo=PPOConfig(decisions_per_update=40))
    base.update(kw)
    return TrainSettings(**base)


@pytest.mark.slow
def test_phase_c_learns_beyond_its_phase_a_clone(tmp_path):
    """Seeded and small: 300 s of auction data, 5 BC epochs, 30 updates of 1024 decisions,
    without constraints, on the stage model (paper-3robots-stage), where a policy better than its
    clone on every robot exists and is found in 30 updates. On the callback model the trainer
    trades one robot's success for another's instead (tutorial 5, in `make test-slow`, shows
    that), so a claim of "every robot gains" there would test the scenario, not the trainer."""
    sc = cs.load_scenario("paper-3robots-stage")
    tr = Trainer(TrainSettings(scenario=sc, phases=("A", "C"), collect_seeds=1, collect_duration_s=300.0,
                               bc=BCConfig(epochs=5), updates=30, episode_s=300.0,
                               ppo=PPOConfig(decisions_per_update=1024, horizon_s=None), eval_seeds=(0,),
                               eval_duration_s=300.0), tmp_path / "p")
    tr.run()
    a, c = tr.metrics["A"]["eval"]["success"], tr.metrics["C"]["eval"]["success"]
    auction = tr.metrics["auction"]["eval"]["success"]
    # measured (seed 0): Phase A 11.7 / 48.0 / 34.3 %, Phase C 54.0 / 66.4 / 66.2 % (the kept
    # actor is the last update's), auction 27.3 / 22.5 / 26.8 %; team reward -9.5 per s over the
    # first 10 updates, -2.6 over the last. With 0.99 per decision (horizon_s=None), as this
    # test was built; with the default 5 s horizon the same 30 updates gave 31.0 / 64.6 / 53.8 %:
    # Husky only 3.7 points over the auction (a longer horizon learns slower here)
    for robot in ("husky", "jackal", "spot"):
        assert c[robot] > a[robot] + 10.0, (robot, a, c)
        assert c[robot] > auction[robot] + 10.0, (robot, auction, c)
    r = np.array([x["mean_reward"] for x in tr.log])
    assert r[-10:].mean() > r[:10].mean() + 3.0  # team reward per simulated second


def test_satisfied_constraints_leave_training_identical_to_unconstrained(two_robots, tmp_path):
    free = Trainer(_settings(two_robots), tmp_path / "free")
    free.run()
    loose = Trainer(_settings(two_robots, energy_limit_w={"husky": 1e6, "jackal": 1e6}, miss_limit=1.0),
                    tmp_path / "loose")
    loose.run()
    assert all(r["lambda_energy_husky"] == 0.0 and r["lambda_deadline"] == 0.0 for r in loose.log)
    for k, v in free.actor.state_dict().items():
        assert torch.equal(v, loose.actor.state_dict()[k]), k
    tight = Trainer(_settings(two_robots, energy_limit_w={"husky": 1.0}, miss_limit=0.0), tmp_path / "tight")
    tight.run()
    lam = [r["lambda_energy_husky"] for r in tight.log]
    # 1 W against about 100: K_p e alone is far above the cap, so the price sits at the cap
    assert lam[0] == 0.0 and lam[1:] == [PPOConfig().dual_cap] * (len(lam) - 1)
    assert not torch.equal(free.actor.state_dict()["mu.0.weight"], tight.actor.state_dict()["mu.0.weight"])


def _files(folder):
    state = torch.load(folder / "train_state.pt", weights_only=True)
    actor = torch.load(folder / "actor.pt", weights_only=True)
    return actor, (folder / "log.csv").read_text(), state


def test_resume_continues_bit_for_bit(two_robots, tmp_path):
    # 15 s episodes hold about 4 updates of 40 decisions: stopping at 6 cuts the second episode
    whole = Trainer(_settings(two_robots, updates=12), tmp_path / "whole")
    whole.run()
    part = tmp_path / "part"
    first = Trainer(_settings(two_robots, updates=6), part)
    first.run()
    assert first.episode >= 1 and first.update == 6
    again = Trainer(_settings(two_robots, updates=12), part)
    again.run(resume=True)
    a1, log1, s1 = _files(tmp_path / "whole")
    a2, log2, s2 = _files(part)
    assert log1 == log2
    for k in a1:
        assert torch.equal(a1[k], a2[k]), k
    for k in ("optimizers", "value_norm", "critic"):
        assert repr(s1[k]) == repr(s2[k])
    assert repr(whole.log) == repr(again.log)  # exact floats (NaN included), not log.csv's 9 digits
    assert repr(whole.metrics) == repr(again.metrics)  # the card's held-out numbers too
    with pytest.raises(ConfigError, match="different settings"):
        Trainer(_settings(two_robots, updates=12, seed=3), part).run(resume=True)


def test_train_cli_smoke_of_all_three_phases(tmp_path):
    out = tmp_path / "pol"
    args = ["train", "paper-3robots", "--out", out, "--updates", "3", "--collect-seeds", "1",
            "--collect-duration", "30", "--episode-s", "10", "--eval-seeds", "0", "--eval-duration", "20",
            "--bc-epochs", "2", "--awr-epochs", "2", "--decisions-per-update", "128",
            "--actor-lr", "0.0002", "--entropy", "0.02", "--quiet"]
    res = cli(*args)
    assert res.returncode == 0, res.stderr
    card = json.loads((out / "card.json").read_text())
    assert card["phases"] == ["A", "B", "C"] and card["updates"] == 3 and card["seed"] == 0
    assert card["schema_version"] == 1 and card["command"].startswith("cohortsim train")
    assert card["protocol_offer"] == "device"
    assert (card["settings"]["ppo"]["actor_lr"], card["settings"]["ppo"]["entropy"]) == (0.0002, 0.02)
    assert set(card["held_out"]) == {"A", "B", "C", "auction"}
    assert 0.0 <= card["held_out"]["A"]["held_out_agreement"] <= 1.0
    assert card["held_out"]["A"]["teacher"] == "auction" and card["held_out"]["A"]["teacher_options"] == {}
    assert "in_progress" not in card
    for f in ("actor.pt", "critic.pt", "train_state.pt", "log.csv", "offline.csv",
              "fig4-losses.png", "fig5-reward-duals.png", "success-constraints.png", "offline.png"):
        assert (out / f).is_file(), f
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    for col in ("actor_loss_husky", "actor_loss_spot", "critic_loss", "mean_reward", "lambda_deadline",
                "lambda_energy_husky", "mean_reward_jackal", "success_rate_sam", "tau", "entropy"):
        assert col in header
    run = cli("run", "paper-3robots", "--scheduler", "rl", "-o", f"policy={out}", "--duration", "10", "--json")
    assert run.returncode == 0, run.stderr
    assert_bad(cli(*args), "exists and is not empty", located=False)
    assert_bad(cli(*args[:-1], "--resume", "--seed", "4", "--quiet"), "different settings", located=False)


@pytest.mark.parametrize("extra, needle", [
    (["--phases", "A,X"], "--phases"),
    (["--phases", "C,C"], "--phases"),
    (["--updates", "-1"], "--updates"),
    (["--energy-limit-w", "husky=abc"], "--energy-limit-w"),
    (["--energy-limit-w", "rover=10"], "unknown device 'rover'"),
    (["--miss-limit", "2"], "--miss-limit"),
    (["--episode-s", "0"], "--episode-s"),
    (["--eval-seeds", "1,x"], "--eval-seeds"),
    (["--eval-seeds", "15000"], "training seeds"),
    (["--dataset", "nope.npz"], "--dataset"),
    (["--resume"], "no training state"),
    (["--decisions-per-update", "0"], "--decisions-per-update"),
    (["--dual-lr", "-1"], "--dual-lr"),
    (["--dual-kp", "-1"], "--dual-kp must be a finite number >= 0"),
    (["--dual-kd", "inf"], "--dual-kd must be a finite number >= 0"),
    (["--dual-cap", "0"], "--dual-cap must be > 0 or inf"),
    (["--horizon-s", "0"], "--horizon-s"),
    (["--actor-lr", "0"], "--actor-lr must be a finite number > 0"),
    (["--entropy", "-0.1"], "--entropy must be a finite number >= 0"),
    (["--episode-s", "2", "--phases", "C"], "fewer than one update's 2048"),
])
def test_train_cli_rejects_bad_flags(tmp_path, extra, needle):
    res = cli("train", "paper-3robots", "--out", tmp_path / "p", "--quiet", "--updates", "1", *extra)
    assert_bad(res, needle, located=False)
    assert not (tmp_path / "p").exists()


def test_offline_phases_honour_the_given_dataset(tmp_path):
    data = tmp_path / "d.npz"
    assert cli("collect", "paper-3robots", "--duration", "20", "--out", data).returncode == 0
    sc = cs.load_scenario("paper-3robots")
    tr = Trainer(TrainSettings(scenario=sc, phases=("A", "B"), dataset=str(data), eval_seeds=(),
                               bc=BCConfig(epochs=2), awr=AWRConfig(critic_epochs=1, actor_epochs=1)),
                 tmp_path / "p")
    tr.run()
    assert tr.metrics["A"]["train_rows"] > 100
    other = cs.with_changes(sc, {"fleet": sc.model_dump()["fleet"][:2], "constraints": {}})
    with pytest.raises(ConfigError, match="device slots"):
        Trainer(TrainSettings(scenario=other, phases=("A",), dataset=str(data), eval_seeds=()),
                tmp_path / "q").run()


def test_every_phase_c_setting_is_part_of_a_runs_identity(two_robots):
    """The time horizon and the PID gains change what training does, so a resumed run must
    share them."""
    plain = TrainSettings(scenario=two_robots).identity()["ppo"]
    assert plain["horizon_s"] == 5.0
    for change in ({"horizon_s": 2.0}, {"horizon_s": None}, {"dual_kp": 0.5}, {"dual_kd": 1.0},
                   {"dual_cap": float("inf")}, {"dual_lr": 0.1}, {"actor_lr": 1e-4}, {"entropy": 0.0}):
        other = TrainSettings(scenario=two_robots, ppo=PPOConfig(**change)).identity()["ppo"]
        (key,) = change
        assert other != plain and {k: v for k, v in other.items() if k != key} == \
            {k: v for k, v in plain.items() if k != key}, change


def test_the_policy_is_the_best_feasible_window_of_the_run(two_robots, tmp_path):
    """The kept actor is the one at the end of the best window of KEEP_WINDOW updates under
    ``window_score``; the policy folder holds it, and the card says which update it was. Where
    in the run the best window falls depends on the CPU's rounding, so the choice of a window
    other than the last is pinned by the test below, on a log built by hand."""
    from cohortsim.rl.checkpoint import load_policy
    from cohortsim.rl.mappo import window_score
    from cohortsim.rl.trainer import KEEP_WINDOW

    tr = Trainer(_settings(two_robots, updates=24, miss_limit=0.3, energy_limit_w={"husky": 60.0}),
                 tmp_path / "p")
    tr.run()
    scores = [window_score(tr.duals, tr.log[end - KEEP_WINDOW:end]) for end in range(KEEP_WINDOW, 25)]
    best = KEEP_WINDOW + max(range(len(scores)), key=lambda i: (scores[i], -i))  # the first best
    assert tr.learner.kept["update"] == best
    card = json.loads((tmp_path / "p" / "card.json").read_text())
    assert card["held_out"]["C"]["kept"]["update"] == best
    actor, _ = load_policy(tmp_path / "p")
    for k, v in actor.state_dict().items():
        assert torch.equal(v, tr.learner.kept["actor"][k]), k


def test_the_kept_actor_is_the_best_windows_not_the_last_updates():
    """On a log built by hand: updates 1-20 meet the miss limit with a team reward that peaks
    in the window ending at update 14, later ones break it. The kept actor is the one of update
    14, as it was then (a copy, not the live network), whatever came after."""
    from types import SimpleNamespace

    from cohortsim.rl.learner import KEEP_WINDOW, Learner
    from cohortsim.rl.mappo import Duals

    assert KEEP_WINDOW == 10
    actor = torch.nn.Linear(1, 1)
    run = SimpleNamespace(duals=Duals(miss_limit=0.5), actor=actor, kept=None)
    log = []
    for u in range(1, 31):
        reward = -abs(u - 9.5)  # windows ending at 14 are centred on 9.5: the highest mean
        log.append({"update": u, "mean_reward": reward, "miss_rate": 0.4 if u <= 20 else 0.9})
        with torch.no_grad():
            actor.weight.fill_(float(u))
        Learner.keep(run, log, u)
    assert run.kept["update"] == 14 and run.kept["violation"] == 0.0
    assert float(run.kept["actor"]["weight"]) == 14.0 and float(actor.weight.detach()) == 30.0
