"""Environment speed: PettingZoo steps (stage auctions) per second with random bids, one core,
the cost of a reset, and the vector env's steps per second over n worlds against one.

    python benchmarks/bench_env.py [--duration 600] [--scenario paper-3robots] [--actions bids] [--worlds 4]
                                   [--workers 2]

Random actions are drawn up front from each agent's action space, so the loop times the env.
The vector comparison runs one world in this process and n worlds spread over w processes
(``cohortsim.env.vector_env(n, workers=w)``: this one steps the first block of worlds while
w - 1 worker processes step theirs) for the same wall time each, back to back, in
interleaved rounds; it reports world-steps per second (the best round of each), their ratio,
and the median of the rounds' own ratios (each round's pair ran within seconds of each
other, so the median is the least moved by this shared machine's swings). Last, the same for
w processes of pure CPU work against one: the machine's own ceiling for that ratio.
"""

from __future__ import annotations

import argparse
import multiprocessing
import statistics
import time
from typing import Any

import numpy as np

from cohortsim.env import FleetEnv, FleetParallelEnv, vector_env

SECONDS = 1.5  # wall time of each vector measurement
ROUNDS = 12

def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="paper-3robots")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--actions", default="unit", choices=["unit", "bids"])
    ap.add_argument("--worlds", type=int, default=4, help="worlds of the vector env (0: skip it)")
    ap.add_argument("--workers", type=int, default=2, help="processes of the vector env, this one included")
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
    if args.worlds:
        vector_rates(args.scenario, args.duration, args.actions, args.worlds, args.workers, vec)
        machine_ceiling(args.workers)


def _rate(env: Any, acts: np.ndarray, worlds: int) -> float:  # noqa: ANN401 - a vector env
    """World-steps per second of ``env`` (a vector env) over ``SECONDS`` of wall time."""
    env.reset(seed=0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < SECONDS:
        env.step(acts[n & 0xFFF])
        n += 1
    return n * worlds / (time.perf_counter() - t0)


def vector_rates(scenario: str, duration: float, actions: str, worlds: int, workers: int, vec: np.ndarray) -> None:
    """One world (in this process) against ``worlds`` over ``workers`` processes, interleaved."""
    one = vector_env(1, scenario, asynchronous=False, duration_s=duration, actions=actions)
    many = vector_env(worlds, scenario, duration_s=duration, actions=actions, workers=workers)
    try:
        a1 = vec[:, None, :]
        an = np.repeat(vec[:, None, :], worlds, axis=1)
        rounds = [(_rate(one, a1, 1), _rate(many, an, worlds)) for _ in range(ROUNDS)]
    finally:
        one.close()
        many.close()
    r1, rn = max(r[0] for r in rounds), max(r[1] for r in rounds)
    median = statistics.median(b / a for a, b in rounds)
    print(f"vector_env: 1 world {r1:,.0f} steps/s, {worlds} worlds in {workers} processes {rn:,.0f} world-steps/s "
          f"= {rn / r1:.2f}x (best of {ROUNDS} interleaved rounds of {SECONDS:g} s); median of the rounds' "
          f"ratios {median:.2f}x")


def _count(seconds: float) -> int:
    """Iterations of a pure-Python loop in ``seconds`` of wall time: CPU work and nothing else."""
    n, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        for _ in range(1000):
            n += 1
    return n


def machine_ceiling(workers: int) -> None:
    """What ``workers`` processes of pure CPU work get here against one, interleaved as the
    vector rounds are: the most any vector env could reach on this machine at this hour."""
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        rounds = [(_count(SECONDS), sum(pool.map(_count, [SECONDS] * workers))) for _ in range(ROUNDS // 2)]
    median = statistics.median(b / a for a, b in rounds)
    print(f"machine: {workers} processes of pure CPU work {median:.2f}x one (median of {ROUNDS // 2} "
          f"interleaved rounds of {SECONDS:g} s; the ceiling of the vector env's ratio)")


if __name__ == "__main__":
    main()
