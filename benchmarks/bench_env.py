"""Environment speed: PettingZoo steps (stage auctions) per second with random bids, one core,
and the cost of a reset.

    python benchmarks/bench_env.py [--duration 600] [--scenario paper-3robots] [--actions bids]

Random actions are drawn up front from each agent's action space, so the loop times the env.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cohortsim.env import FleetEnv, FleetParallelEnv


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="paper-3robots")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--actions", default="unit", choices=["unit", "bids"])
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    env = FleetParallelEnv(args.scenario, duration_s=args.duration, actions=args.actions)
    env.reset(seed=0)
    space = env.action_space(env.possible_agents[0])
    bids = rng.uniform(space.low, space.high, size=(1 << 16, *space.shape)).astype(np.float32)
    n, t0 = 0, time.perf_counter()
    while env.agents:
        env.step({a: bids[(n + i) & 0xFFFF] for i, a in enumerate(env.agents)})
        n += 1
    dt = time.perf_counter() - t0
    print(f"FleetParallelEnv {args.scenario} ({args.actions}): {n} steps in {dt:.2f} s = {n / dt:,.0f} steps/s")
    genv = FleetEnv(args.scenario, duration_s=args.duration, actions=args.actions)
    genv.reset(seed=0)
    gs = genv.action_space
    vec = rng.uniform(gs.low, gs.high, size=(1 << 12, *gs.shape)).astype(np.float32)
    n, t0, done = 0, time.perf_counter(), False
    while not done:
        _, _, term, trunc, _ = genv.step(vec[n & 0xFFF])
        done = term or trunc
        n += 1
    dt = time.perf_counter() - t0
    print(f"FleetEnv (Gymnasium) {args.scenario} ({args.actions}): {n} steps in {dt:.2f} s = {n / dt:,.0f} steps/s")
    t0 = time.perf_counter()
    for seed in range(1, 21):
        env.reset(seed=seed)
    print(f"FleetParallelEnv reset() after the first: {(time.perf_counter() - t0) / 20 * 1e3:.1f} ms "
          "(mean of 20)")


if __name__ == "__main__":
    main()
