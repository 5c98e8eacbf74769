"""Train Stable-Baselines3 PPO against the Gymnasium env (needs the ``sb3`` extra).

    pip install -e '.[env,sb3]'
    python examples/sb3_ppo.py [--steps 4096] [--duration 120]

The agent sets one bid per device slot for every auction, plus a ``keep`` switch that leaves the
stage on its host (centralised control; all in [-1, 1]). After training it
is evaluated on a held-out seed against the heuristic auction. A minute of PPO will not beat the
auction; the point is that an off-the-shelf agent plugs in unchanged.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO

import cohortsim.env  # noqa: F401 - registers cohortsim/Fleet-v0


def evaluate(model: PPO, duration: float, seed: int) -> float:
    env = gym.make("cohortsim/Fleet-v0", scenario="paper-3robots", duration_s=duration)
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, r, term, trunc, _ = env.step(action)
        total += r
        done = term or trunc
    return total


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=4096)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env = gym.make("cohortsim/Fleet-v0", scenario="paper-3robots", duration_s=args.duration)
    model = PPO("MlpPolicy", env, n_steps=1024, batch_size=256, seed=args.seed, verbose=0,
                device="cpu")
    model.learn(total_timesteps=args.steps)
    ret = evaluate(model, args.duration, seed=10_000 + args.seed)
    print(f"PPO trained {args.steps} steps; held-out team return {ret:.1f}")
    return {"return": ret, "finite": bool(np.isfinite(ret))}


if __name__ == "__main__":
    main()
