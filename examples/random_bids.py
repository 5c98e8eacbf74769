"""A plain random-bid loop against the PettingZoo ParallelEnv (no learning library needed).

    python examples/random_bids.py [--scenario paper-3robots] [--duration 120] [--seed 0]

Every agent bids uniformly in [0, 400] (the raw protocol bid: ``actions="bids"``); the lowest
available bid wins each stage. Prints the number of auctions, the return, and how often each
device won.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from cohortsim.env import FleetParallelEnv


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="paper-3robots")
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env = FleetParallelEnv(args.scenario, duration_s=args.duration, actions="bids")
    obs, infos = env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    steps, ret, wins = 0, 0.0, Counter()
    while env.agents:
        available = [a for a in env.agents if infos[a]["available"]]
        actions = {a: rng.uniform(0, 400, size=1).astype(np.float32) for a in env.agents}
        if available:
            wins[min(available, key=lambda a: float(actions[a][0]))] += 1
        obs, rewards, terms, truncs, infos = env.step(actions)
        ret += next(iter(rewards.values()), 0.0)
        steps += 1
    print(f"{steps} auctions, team return {ret:.1f}, wins: {dict(wins)}")
    return {"steps": steps, "return": ret, "wins": dict(wins)}


if __name__ == "__main__":
    main()
