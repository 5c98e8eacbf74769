"""The 'Bring your own agent' recipes run as written: SuperSuit + SB3 PPO (and it learns),
RLlib multi-agent PPO, and a TorchRL rollout, each with one policy shared by every device, on
fault-sprint (a crash, a rejoin, a join and a leave in one minute)."""

from __future__ import annotations

import pytest

from tests.paths import ROOT, load_script

pytest.importorskip("pettingzoo")
pytestmark = pytest.mark.torch  # SB3, RLlib and TorchRL import torch


def example(name: str):  # noqa: ANN201 - the example's module
    return load_script(ROOT / "examples" / f"{name}.py")


@pytest.mark.slow
def test_supersuit_sb3_ppo_learns_to_keep_stages_home():
    """8,192 agent steps of PPO (about 1.2 episodes) learn to keep stages on their hosts: PPO
    lands on the local policy. Under the callback model that is worse than random winners, which
    spread the load of nearly full CLIP lines; the auction, which places stages by queue and
    link, is far ahead of all three (docs/environments.md)."""
    pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    out = example("supersuit_sb3_ppo").main(["--steps", "8192", "--eval-seeds", "2"])
    assert abs(out["ppo"] - out["local"]) < 0.05 * abs(out["local"]), out  # measured: 0.8 %
    assert out["auction"] > out["random"] + 0.5 * abs(out["random"]), out
    assert out["random"] > out["local"] + 0.05 * abs(out["local"]), out  # the ladder the numbers sit on


@pytest.mark.slow
def test_rllib_multi_agent_ppo_with_a_shared_policy():
    pytest.importorskip("ray.rllib")
    out = example("rllib_ppo").main(["--iterations", "2", "--batch", "512"])
    steps = [r["env_steps"] for r in out["iterations"]]
    assert steps == [512, 1024]
    assert out["env_runners"] == 2  # sampled by two Ray workers, not the driver
    assert out["agents"] == 4  # the laptop, absent at the first reset, has its spaces too


def test_torchrl_rollout_with_a_shared_policy_group():
    pytest.importorskip("torchrl")
    out = example("torchrl_rollout").main(["--steps", "600"])
    assert out["steps"] == 600 and out["agents"] == 4
    # the laptop is absent until 15 s and husky down from 10 s: some slots are down
    assert 0.5 < out["up_share"] < 1.0
