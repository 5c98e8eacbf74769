"""SuperSuit vector env + Stable-Baselines3 PPO, one policy shared by every device (needs the
``sb3`` and ``supersuit`` extras).

    pip install -e '.[env,sb3,supersuit]'
    python examples/supersuit_sb3_ppo.py [--scenario fault-sprint] [--steps 8192] [--seed 0]

SuperSuit turns the ParallelEnv's agents into the slots of one vector env, so PPO trains a single
network on every device's observations (parameter sharing). The env keeps every device as an
agent for the whole episode, which SuperSuit requires: a device that is down sees zeros and its
action is ignored. After training, the policy is evaluated on held-out seeds beside uniform
random actions, the ``local`` scheduler and the auction (team return of the episode, once).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

from cohortsim.env import FleetParallelEnv
from cohortsim.env.baselines import policy_return, random_policy, scheduler_return


def train(scenario: str, steps: int, seed: int) -> PPO:
    """PPO on the vectorised env; ``steps`` counts agent steps (one per device per auction)."""
    set_random_seed(seed)
    env = FleetParallelEnv(scenario, observations="normalised")
    # SB3's seed() does not reach through SuperSuit's wrapper: seed the env once instead, and
    # every later reset draws its episode seed from that generator
    env.reset(seed=seed)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")
    model = PPO("MlpPolicy", vec, n_steps=512, batch_size=512, learning_rate=1e-3, verbose=0,
                device="cpu")
    model.learn(total_timesteps=steps)
    return model


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="fault-sprint")
    ap.add_argument("--steps", type=int, default=8192, help="agent steps of PPO (default 8192)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-seeds", type=int, default=2, help="held-out episodes per policy")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    model = train(args.scenario, args.steps, args.seed)
    trained_s = time.perf_counter() - t0
    seeds = [10_000 + args.seed + k for k in range(args.eval_seeds)]
    env = FleetParallelEnv(args.scenario, observations="normalised")

    def ppo(agent: str, obs: np.ndarray) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    out = {
        "ppo": float(np.mean([policy_return(env, ppo, s) for s in seeds])),
        "random": float(np.mean([policy_return(env, random_policy(env, s), s) for s in seeds])),
        "local": float(np.mean([scheduler_return(args.scenario, "local", s) for s in seeds])),
        "auction": float(np.mean([scheduler_return(args.scenario, "auction", s) for s in seeds])),
        "steps": args.steps, "train_s": trained_s,
    }
    print(f"{args.scenario}, PPO with a shared policy after {args.steps} agent steps "
          f"({trained_s:.0f} s); team return per episode, mean of {len(seeds)} held-out seeds:")
    for name in ("ppo", "random", "local", "auction"):
        print(f"  {name:<8} {out[name]:9.1f}")
    return out


if __name__ == "__main__":
    main()
