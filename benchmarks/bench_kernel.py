"""Kernel speed: stages executed per wall second on the paper mission, beside a bare SimPy loop.

    python benchmarks/bench_kernel.py [--duration 4200] [--scheduler auction] [--rl] [--stage-model]
                                      [--builds]

The bare loop is the floor of any SimPy model: Poisson jobs through one Resource with a timeout
per service, no bids, no network, no bookkeeping. Both are measured in the same process, so the
ratio is meaningful on a noisy machine even when the absolute rates are not. ``--rl`` also
runs the shipped ``rl`` policy on the same mission and prints its wall time over the auction's.
``--stage-model`` runs paper-3robots (stages as ROS 2 callbacks) and the same scenario with
the callback fields removed from its profiles (the stage model: one FIFO line per processor),
interleaved, and prints the wall time and the SimPy events per stage of each. ``--builds``
runs the mission from source (``COHORTSIM_PURE=1``) and compiled (``make accel``), interleaved
in fresh processes, and prints each one's wall time and whether their results are identical.
The first line says which build this process runs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import simpy
import yaml

import cohortsim as cs
from cohortsim.config.loading import bundled_devices
from cohortsim.core import accel

CALLBACK_FIELDS = ("gpu_sharing", "gpu_context_loss", "executor_threads", "cpu_cores",
                   "deserialize_s_per_mb", "serialize_s_per_mb", "cpu_phase_cv")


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


def stage_model_profiles(folder: Path, scenario: cs.Scenario) -> cs.Scenario:
    """``scenario`` with every bundled profile it uses stripped of the callback fields."""
    changes = {}
    for m in scenario.fleet:
        named = Path(m.profile)
        path = (scenario.base_dir / named if named.suffix == ".yaml" and scenario.base_dir is not None
                else bundled_devices()[m.profile])
        prof = yaml.safe_load(path.read_text())
        for key in CALLBACK_FIELDS:
            prof["compute"].pop(key, None)
        for cost in prof["stages"].values():
            cost.pop("pre_s", None)
            cost.pop("post_s", None)
        path = folder / f"{m.id}.yaml"
        path.write_text(yaml.safe_dump(prof))
        changes[f"fleet.{m.id}.profile"] = str(path)
    return cs.with_changes(scenario, changes)


def events_and_wall(scenario: cs.Scenario, scheduler: str) -> tuple[int, int, float]:
    """(SimPy events scheduled, stages executed, wall seconds) of one run."""
    world = cs.World(scenario, scheduler, seed=0)
    t0 = time.perf_counter()
    world.run()
    wall = time.perf_counter() - t0
    events = next(world.env._eid)  # SimPy numbers every event it schedules  # noqa: SLF001
    return events, cs.summarize(world).stages_executed, wall


def compare_models(sc: cs.Scenario, scheduler: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        models = {"callback": sc, "stage": stage_model_profiles(Path(tmp), sc)}
        best: dict[str, tuple[int, int, float]] = {}
        for name in ("stage", "callback", "stage", "callback"):  # interleaved against the noise
            got = events_and_wall(models[name], scheduler)
            if name not in best or got[2] < best[name][2]:
                best[name] = got
    for name, (events, stages, wall) in best.items():
        print(f"{name} model, {scheduler}: {wall:.2f} s (best of 2), {stages} stages, "
              f"{events / stages:.1f} SimPy events per stage")
    print(f"callback / stage model wall time: {best['callback'][2] / best['stage'][2]:.2f}; "
          f"per stage: {best['callback'][2] / best['callback'][1] / (best['stage'][2] / best['stage'][1]):.2f}")


def timed_run(sc: cs.Scenario, scheduler: str) -> None:
    """One run, printed as JSON: its wall time, stages and a digest of its summary."""
    t0 = time.perf_counter()
    s = cs.run(sc, scheduler, seed=0)
    wall = time.perf_counter() - t0
    doc = s.to_dict()
    doc.pop("wall_time_s")
    digest = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    print(json.dumps({"wall": wall, "stages": s.stages_executed, "digest": digest, "build": accel.state()}))


def compare_builds(args: argparse.Namespace) -> None:
    """The mission from source and compiled, alternating, each in a fresh process."""
    if not accel.decide({})[0]:
        print(f"no current compiled build to compare with ({accel.decide({})[1]})")
        return
    runs: dict[str, list[dict]] = {"source": [], "compiled": []}
    for _ in range(2):
        for build, pure in (("source", "1"), ("compiled", "0")):
            out = subprocess.run([sys.executable, __file__, "--duration", str(args.duration),
                                  "--scheduler", args.scheduler, "--child"],
                                 env={**os.environ, "COHORTSIM_PURE": pure}, check=True,
                                 capture_output=True, text=True).stdout
            runs[build].append(json.loads(out.splitlines()[-1]))
    best = {b: min(r["wall"] for r in rs) for b, rs in runs.items()}
    same = len({r["digest"] for rs in runs.values() for r in rs}) == 1
    stages = runs["source"][0]["stages"]
    for b in runs:
        print(f"{b}: {best[b]:.2f} s (best of 2), {stages / best[b]:,.0f} stages/s  [{runs[b][0]['build']}]")
    print(f"compiled / source wall time: {best['compiled'] / best['source']:.2f} "
          f"(speed-up {best['source'] / best['compiled']:.2f}x); results identical: {same}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=4200.0)
    ap.add_argument("--scheduler", default="auction")
    ap.add_argument("--memory", action="store_true", help="also report peak traced memory")
    ap.add_argument("--rl", action="store_true", help="also time the shipped rl policy against the auction")
    ap.add_argument("--stage-model", action="store_true",
                    help="only compare the callback model with the stage model (wall time, events per stage)")
    ap.add_argument("--builds", action="store_true",
                    help="only compare the source with the compiled accelerator (make accel)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": args.duration})
    if args.child:
        timed_run(sc, args.scheduler)
        return
    print(f"build: {accel.state()}")
    if args.builds:
        compare_builds(args)
        return
    if args.stage_model:
        compare_models(sc, args.scheduler)
        return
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
