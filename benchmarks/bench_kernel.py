"""Kernel speed: stages executed per wall second on the paper mission, beside a bare SimPy loop.

    python benchmarks/bench_kernel.py [--duration 4200] [--scheduler auction] [--rl]

The bare loop is the floor of any SimPy model: Poisson jobs through one Resource with a timeout
per service, no bids, no network, no bookkeeping. Both are measured in the same process, so the
ratio is meaningful on a noisy machine even when the absolute rates are not. ``--rl`` also
runs the shipped ``rl`` policy on the same mission and prints its wall time over the auction's.
"""

from __future__ import annotations

import argparse
import random
import time
import tracemalloc

import simpy

import cohortsim as cs


def bare_simpy(jobs: int) -> float:
    """Wall seconds for ``jobs`` request/serve cycles through one simpy.Resource."""
    env = simpy.Environment()
    res = simpy.Resource(env, capacity=1)
    rng = random.Random(0)

    def job():
        with res.request() as req:
            yield req
            yield env.timeout(rng.expovariate(12.0))

    def source():
        for _ in range(jobs):
            env.process(job())
            yield env.timeout(rng.expovariate(10.0))

    env.process(source())
    t0 = time.perf_counter()
    env.run()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=4200.0)
    ap.add_argument("--scheduler", default="auction")
    ap.add_argument("--memory", action="store_true", help="also report peak traced memory")
    ap.add_argument("--rl", action="store_true", help="also time the shipped rl policy against the auction")
    args = ap.parse_args()
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": args.duration})
    t0 = time.perf_counter()
    s = cs.run(sc, args.scheduler, seed=0)
    wall = time.perf_counter() - t0
    bare = bare_simpy(s.stages_executed)
    rate, bare_rate = s.stages_executed / wall, s.stages_executed / bare
    print(f"cohortsim {args.scheduler}: {s.stages_executed} stages in {wall:.2f} s "
          f"({rate:,.0f} stages/s) for {args.duration:g} simulated s")
    print(f"bare SimPy: {s.stages_executed} jobs in {bare:.2f} s ({bare_rate:,.0f} jobs/s)")
    print(f"ratio cohortsim / bare SimPy: {rate / bare_rate:.2f}")
    t0 = time.perf_counter()
    for _ in range(20):
        cs.World(sc, args.scheduler, seed=0)
    print(f"World() construction (profiles cached): {(time.perf_counter() - t0) / 20 * 1e3:.1f} ms "
          "(mean of 20)")
    if args.rl:
        walls = {}
        for name in ("auction", "rl", "auction", "rl"):  # interleaved: the machine's noise hits both
            t0 = time.perf_counter()
            cs.run(sc, name, seed=0)
            walls.setdefault(name, []).append(time.perf_counter() - t0)
        a, r = min(walls["auction"]), min(walls["rl"])
        print(f"rl: {r:.2f} s against the auction's {a:.2f} s (best of 2): ratio rl / auction {r / a:.2f}")
    if args.memory:
        for dur in (args.duration / 4, args.duration):
            tracemalloc.start()
            cs.run(cs.with_changes(sc, {"duration_s": dur}), args.scheduler, seed=0)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            print(f"peak traced memory, {dur:g} s run: {peak / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
