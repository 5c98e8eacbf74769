"""Fit the callback model's free scalars on the paper's local Baseline (paper-3robots, 70 min).

    python benchmarks/fit_baseline.py [--seeds 0,1,2] [--duration 4200] [--rounds 8] [--jobs 2]

Everything in ``devices/*.yaml`` (the callback-model profiles of ``paper-3robots``) that a source gives
stays as it is. Three scalars per robot
have no published figure and are fitted here, each to the one Table I / Fig. 8 number it moves
most (the others move a little, so the fit goes round until nothing changes):

| free scalar | what it is | fitted to |
|---|---|---|
| ``stages.clip_vision.pre_s`` | the CLIP node's CPU work per frame outside its kernels | the robot's success % (Fig. 8) |
| ``stages.sam_detector.pre_s`` | the Grounding DINO node's CPU work per frame (its processors) | the robot's GPU % (Table I) |
| ``compute.cpu_base_util`` | background CPU load (ROS 2, navigation, drivers) | the robot's CPU % (Table I) |

Under the local Baseline no robot's work touches another's, so one run fits all three robots
at once. Success falls as the CLIP node's CPU work grows (its executor line nears saturation),
GPU % falls as the detector's CPU work grows (fewer SAM frames reach the GPU), and CPU % is the
background plus the phases. Energy and SoC drop are not fitted: they follow from the rated
power figures and the utilisation, and are printed as checks.

Prints every round, then a table: each target, the fitted value, what the fit reaches and the
residual. The values go into ``devices/*.yaml`` by hand, with this command beside them.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import yaml

import cohortsim as cs
from cohortsim.config.loading import data_dir, with_changes
from cohortsim.paper import SUCCESS_PCT, TABLE1

ROBOTS = ("husky", "jackal", "spot")
SCENARIO = "paper-3robots"


def profile_file(robot: str) -> Path:
    return data_dir("devices") / f"{robot}.yaml"


@dataclass
class Free:
    """One free scalar of one robot's profile and the Baseline number it is fitted to."""

    robot: str
    path: str
    metric: str  # "success", "gpu" or "cpu"
    value: float
    lo: float
    hi: float

    def target(self) -> float:
        if self.metric == "success":
            return SUCCESS_PCT["local"][self.robot]
        row = TABLE1[(self.robot, "local")]
        return row[0] if self.metric == "cpu" else row[1]


def _get(tree: dict, dotted: str) -> float:
    for part in dotted.split(".")[:-1]:
        tree = tree[part]
    return tree[dotted.split(".")[-1]]


def _set(tree: dict, dotted: str, value: float) -> None:
    for part in dotted.split(".")[:-1]:
        tree = tree[part]
    tree[dotted.split(".")[-1]] = value


def start() -> list[Free]:
    """The free scalars at the values the profiles hold now, with their search ranges."""
    out = []
    for robot in ROBOTS:
        prof = yaml.safe_load(profile_file(robot).read_text())
        for path, metric, lo, hi in (("stages.clip_vision.pre_s", "success", 0.0, 1.0),
                                     ("stages.sam_detector.pre_s", "gpu", 0.0, 20.0),
                                     ("compute.cpu_base_util", "cpu", 0.0, 1.0)):
            out.append(Free(robot, path, metric, float(_get(prof, path)), lo, hi))
    return out


def _measure(args: tuple[dict[str, str], int, float]) -> dict[str, dict[str, float]]:
    profiles, seed, duration = args
    sc = with_changes(cs.load_scenario(SCENARIO),
                      {f"fleet.{r}.profile": p for r, p in profiles.items()})
    s = cs.run(sc, "local", seed=seed, duration_s=duration)
    scale = 4200.0 / duration
    out = {}
    for r in ROBOTS:
        d, pipes = s.devices[r], s.hosts[r]["pipelines"]
        out[r] = {"success": 100 * s.success(r), "cpu": 100 * d["cpu_util"], "gpu": 100 * d["gpu_util"],
                  "wh": d["energy_wh"] * scale, "soc": d["soc_drop_pct"] * scale,
                  "clip": 100 * pipes["clip"]["success_rate"], "sam": 100 * pipes["sam"]["success_rate"],
                  "sam_fps": pipes["sam"]["fps"], "clip_fps": pipes["clip"]["fps"],
                  "sam_p95": pipes["sam"]["latency_p95_s"]}
    return out


def measure(free: list[Free], seeds: list[int], duration: float, folder: Path,
            pool: ProcessPoolExecutor) -> dict[str, dict[str, float]]:
    """The Baseline's per-robot numbers (mean over seeds) with the free scalars at their values."""
    profiles = {}
    for robot in ROBOTS:
        prof = yaml.safe_load(profile_file(robot).read_text())
        for f in free:
            if f.robot == robot:
                _set(prof, f.path, round(f.value, 6))
        path = folder / f"{robot}.yaml"
        path.write_text(yaml.safe_dump(prof))
        profiles[robot] = str(path)
    runs = list(pool.map(_measure, [(profiles, s, duration) for s in seeds]))
    return {r: {k: sum(run[r][k] for run in runs) / len(runs) for k in runs[0][r]} for r in ROBOTS}


def step(f: Free, got: float, brackets: dict[int, list[float]], i: int) -> None:
    """Move one free scalar towards its target. Success and GPU % fall as their scalar grows,
    CPU % rises with its: CPU % moves straight to the target; the other two step by 5 % until
    the target is crossed, then bisect the values found on either side of it."""
    goal = f.target()
    if f.metric == "cpu":  # CPU % is the background plus the phases
        f.value = min(f.hi, max(f.lo, f.value + (goal - got) / 100))
        return
    lo, hi = brackets.setdefault(i, [math.nan, math.nan])  # values seen below and above the goal's scalar
    if got > goal:  # too much success (or GPU): more CPU work per callback
        lo = f.value
    else:
        hi = f.value
    brackets[i] = [lo, hi]
    if math.isnan(hi):
        f.value = min(f.hi, f.value * 1.05)
    elif math.isnan(lo):
        f.value = max(f.lo, f.value / 1.05)
    else:
        f.value = (lo + hi) / 2


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--duration", type=float, default=4200.0)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    free = start()
    brackets: dict[int, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(args.jobs) as pool:
        for rnd in range(args.rounds + 1):
            got = measure(free, seeds, args.duration, Path(tmp), pool)
            line = "  ".join(f"{f.robot}.{f.path.split('.')[-2] if 'stages' in f.path else 'base'}"
                             f"={f.value:.4f}->{got[f.robot][f.metric]:.1f}({f.target():.1f})" for f in free)
            print(f"round {rnd}: {line}", flush=True)
            if rnd == args.rounds:
                break
            for i, f in enumerate(free):
                step(f, got[f.robot][f.metric], brackets, i)
    print(f"\nlocal Baseline, {SCENARIO}, {args.duration:g} s, seeds {args.seeds}")
    print(f"{'robot':8} {'free scalar':28} {'fitted':>8} {'target':>8} {'reached':>8} {'residual':>9}")
    for f in free:
        reached = got[f.robot][f.metric]
        print(f"{f.robot:8} {f.path:28} {f.value:8.4f} {f.target():8.1f} {reached:8.1f} {reached - f.target():+9.1f}")
    print(f"\n{'robot':8} {'energy Wh':>18} {'SoC drop %':>18} {'CLIP / SAM success %':>22} {'SAM FPS':>8} {'SAM p95 s':>10}")
    for r in ROBOTS:
        g, (_, _, wh, soc) = got[r], TABLE1[(r, "local")]
        print(f"{r:8} {g['wh']:8.1f} ({wh:7.1f}) {g['soc']:8.1f} ({soc:7.1f}) {g['clip']:10.1f} / {g['sam']:5.1f}"
              f" {g['sam_fps']:8.2f} {g['sam_p95']:10.1f}")
    print("(paper Table I in brackets; checks, not fitted)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
