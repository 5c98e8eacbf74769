"""RLlib multi-agent PPO, one policy shared by every device (needs the ``rllib`` extra).

    pip install -e '.[env,rllib]'
    python examples/rllib_ppo.py [--scenario fault-sprint] [--iterations 2]

RLlib's ``ParallelPettingZooEnv`` wraps the env; every agent maps to the one module "shared".
Ray starts locally with no extra workers (``num_env_runners=0``: the driver samples). The env's
agents are the scenario's devices for the whole episode, so RLlib's spaces, built at the first
reset, cover a device that joins later.

RLlib sums rewards over agents: its ``episode_return_mean`` is the team return times the number
of devices. ``main`` reports both.
"""

from __future__ import annotations

import argparse
import time

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
from ray.rllib.core.rl_module.rl_module import RLModuleSpec
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

from cohortsim.env import FleetParallelEnv


def config(scenario: str, seed: int, batch: int) -> PPOConfig:
    register_env("cohortsim-fleet", lambda cfg: ParallelPettingZooEnv(
        FleetParallelEnv(cfg["scenario"], observations="normalised")))
    return (
        PPOConfig()
        .environment("cohortsim-fleet", env_config={"scenario": scenario})
        .env_runners(num_env_runners=0)
        .multi_agent(policies={"shared"}, policy_mapping_fn=lambda agent_id, *args, **kw: "shared")
        .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={"shared": RLModuleSpec()}))
        .training(train_batch_size_per_learner=batch, minibatch_size=batch // 4, num_epochs=1)
        .debugging(seed=seed)
    )


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="fault-sprint")
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--batch", type=int, default=2048, help="env steps (auctions) per iteration")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    agents = len(FleetParallelEnv(args.scenario).possible_agents)
    algo = config(args.scenario, args.seed, args.batch).build_algo()
    results = []
    try:
        for i in range(args.iterations):
            r = algo.train()
            runners = r.get("env_runners", {})
            summed = runners.get("episode_return_mean")
            results.append({"iteration": i, "env_steps": int(r["num_env_steps_sampled_lifetime"]),
                            "episode_return_mean": summed,
                            "team_return_mean": None if summed is None else summed / agents})
            print(f"iteration {i}: {results[-1]['env_steps']} env steps, RLlib return "
                  f"{summed if summed is not None else 'n/a (no episode finished yet)'}")
    finally:
        algo.stop()
        if started:
            ray.shutdown()
    return {"iterations": results, "agents": agents, "wall_s": time.perf_counter() - t0}


if __name__ == "__main__":
    main()
