"""RLlib multi-agent PPO, one policy shared by every device (needs the ``rllib`` extra).

    pip install -e '.[env,rllib]'
    python examples/rllib_ppo.py [--scenario fault-sprint] [--iterations 2] [--env-runners 2]
    python examples/rllib_ppo.py --address auto --env-runners 16    # on a running Ray cluster

RLlib's ``ParallelPettingZooEnv`` wraps the env; every agent maps to the one module "shared".
The env runners are Ray workers, each sampling its own copy of the env (``--env-runners 0``:
the driver samples). Without ``--address`` Ray starts here with one CPU per runner (at least
two); with it the script joins that cluster (``auto``: the one ``ray start --head`` made on
this machine, or ``ray://host:10001`` for a remote head), and the runners spread over its
nodes. Every node needs cohortsim installed. The env's agents are the scenario's devices for
the whole episode, so RLlib's spaces, built at the first reset, cover a device that joins later.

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


def config(scenario: str, seed: int, batch: int, env_runners: int = 2) -> PPOConfig:
    register_env("cohortsim-fleet", lambda cfg: ParallelPettingZooEnv(
        FleetParallelEnv(cfg["scenario"], observations="normalised")))
    return (
        PPOConfig()
        .environment("cohortsim-fleet", env_config={"scenario": scenario})
        .env_runners(num_env_runners=env_runners)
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
    ap.add_argument("--env-runners", type=int, default=2, help="Ray workers that sample (0: the driver)")
    ap.add_argument("--address", default=None, help="a Ray cluster to join (default: start Ray here)")
    args = ap.parse_args(argv)
    if args.env_runners < 0:
        ap.error(f"--env-runners must be >= 0, got {args.env_runners}")
    t0 = time.perf_counter()
    started = not ray.is_initialized()
    if started:
        where = ({"address": args.address} if args.address
                 else {"num_cpus": max(2, args.env_runners)})
        ray.init(**where, include_dashboard=False, log_to_driver=False, configure_logging=False)
    agents = len(FleetParallelEnv(args.scenario).possible_agents)
    algo = config(args.scenario, args.seed, args.batch, args.env_runners).build_algo()
    results = []
    workers = algo.env_runner_group.num_healthy_remote_workers()  # the Ray workers that sample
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
    return {"iterations": results, "agents": agents, "env_runners": workers,
            "wall_s": time.perf_counter() - t0}


if __name__ == "__main__":
    main()
