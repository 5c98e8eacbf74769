"""PettingZoo and Gymnasium interfaces: official checkers, seeding, agents that fail and join."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest

from tests.paths import ROOT

pytest.importorskip("pettingzoo")
gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from cohortsim.env import ENV_ID, FleetEnv, FleetParallelEnv  # noqa: E402
from cohortsim.metrics.summary import summarize  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM, SLOT_DIM, state_dim  # noqa: E402

EXAMPLES = ROOT / "examples"


@pytest.mark.parametrize("scenario,duration", [("paper-3robots", 60.0), ("fault-storm", None)])
def test_parallel_api(scenario, duration):
    parallel_api_test(FleetParallelEnv(scenario, duration_s=duration), num_cycles=200_000)


def test_parallel_seed():
    parallel_seed_test(lambda: FleetParallelEnv("fault-storm", duration_s=120.0), num_cycles=400)


@pytest.mark.parametrize("scenario", ["paper-3robots", "fault-storm"])
def test_gymnasium_checker_and_registration(scenario):
    env = gymnasium.make(ENV_ID, scenario=scenario, duration_s=30.0)
    check_env(env.unwrapped, skip_render_check=True)
    assert isinstance(env.unwrapped, FleetEnv)
    # the module-qualified id works without importing cohortsim.env first
    other = gymnasium.make("cohortsim.env:" + ENV_ID, scenario=scenario, duration_s=5.0)
    assert isinstance(other.unwrapped, FleetEnv)


def _rollout(env, seed, steps=300):
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    trace = []
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: rng.uniform(0, 400, size=1).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        trace.append((sorted(rew.items()), sorted((a, o.tobytes()) for a, o in obs.items())))
    return trace


def test_same_seed_same_trajectory_and_different_seed_differs():
    a = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 3)
    b = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 3)
    c = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 4)
    assert a == b and a != c


def test_failed_devices_leave_and_rejoin_with_fresh_ids():
    env = FleetParallelEnv("fault-storm")
    obs, infos = env.reset(seed=0)
    rng = np.random.default_rng(0)
    seen, ended = set(env.agents), set()
    while env.agents:
        obs, rew, term, trunc, infos = env.step(
            {a: rng.uniform(0, 400, size=1).astype(np.float32) for a in env.agents})
        ended |= {a for a, t in term.items() if t}
        assert not (ended & set(env.agents))  # a terminated agent never comes back
        seen |= set(env.agents)
    assert "husky" in ended and "husky~1" in seen  # crashed at 120 s, rejoined at 200 s
    assert "laptop" in seen and "laptop" in ended  # joins at 150 s, leaves at 400 s
    assert set(seen) <= set(env.possible_agents)


def test_spaces_state_and_reward_bookkeeping():
    env = FleetParallelEnv("paper-3robots", duration_s=40.0)
    obs, infos = env.reset(seed=1)
    a = env.agents[0]
    assert env.observation_space(a) is env.observation_space(a)
    assert env.action_space(a) is env.action_space(a)
    assert obs[a].shape == (AGENT_DIM,) and obs[a].dtype == np.float32
    s = env.state()
    assert s.shape == (state_dim(3),)
    mask = [infos[x]["available"] for x in ("husky", "jackal", "spot")]
    assert [s[i * SLOT_DIM + SLOT_DIM - 1] for i in range(3)] == [float(m) for m in mask]
    total = {"successes": 0.0, "misses": 0.0}
    while env.agents:
        obs, rew, term, trunc, infos = env.step({x: np.array([10.0], np.float32) for x in env.agents})
        terms = next(iter(infos.values()))["reward_terms"]
        total["successes"] += terms["successes"]
        total["misses"] += terms["misses"]
    s = summarize(env.sim.world)
    pipes = [p for h in s.hosts.values() for p in h["pipelines"].values()]
    assert total["successes"] == sum(p["successes"] for p in pipes)
    assert total["misses"] == sum(p["completed"] - p["successes"] + p["dropped"] + p["failed"] for p in pipes)


def _load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_random_bid_example_runs():
    out = _load_example("random_bids").main(["--duration", "30"])
    assert out["steps"] > 100 and sum(out["wins"].values()) > 0


def test_sb3_example_runs():
    pytest.importorskip("stable_baselines3")
    out = _load_example("sb3_ppo").main(["--steps", "1024", "--duration", "30"])
    assert out["finite"]
