"""The kernel golden: counts and energies of every bundled scenario under local, auction and ga.

Recorded before a change to the kernel's hot path, checked after it (``test_kernel_golden.py``):
counts and floats (energies, latencies) must match bit for bit. Re-record only in a commit
that moves results on purpose, and say why in that commit:

    python -m tests.golden --record
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import cohortsim as cs

PATH = Path(__file__).parent / "data" / "kernel-golden.json"
SHORT_PATH = Path(__file__).parent / "data" / "kernel-golden-short.json"
SCHEDULERS = ("local", "auction", "ga")
SEEDS = (0, 1)
DURATION_S = {  # long enough for each scenario's events (faults, joins, the battery cutoff)
    "paper-3robots": 240.0, "paper-4devices": 240.0, "paper-spot-offline": 240.0,
    "paper-yolo-stress": 240.0, "fault-storm": 600.0, "congested-channel": 300.0,
    "jackal-battery-dies": 2000.0, "spot-out-of-range": 900.0, "paper-3robots-stage": 240.0,
}
COUNTS = ("generated", "completed", "dropped", "failed", "in_flight", "deadline_misses",
          "successes", "reauctions")
FLOATS = ("latency_mean_s", "queue_wait_mean_s", "service_mean_s", "transfer_mean_s")
DEVICE_COUNTS = ("stages_run", "failures")
DEVICE_FLOATS = ("energy_wh", "total_energy_wh", "final_soc", "cpu_util", "gpu_util")


def fingerprint(s: cs.Summary) -> dict[str, Any]:
    """What the golden pins of one run: counts and floats, each compared exactly."""
    d = s.to_dict()
    counts: dict[str, Any] = {"stages_executed": d["stages_executed"], **d["network"],
                              "events": d["events"]}
    floats: dict[str, float] = {}
    for host, entry in d["hosts"].items():
        for name, p in entry["pipelines"].items():
            for k in COUNTS:
                counts[f"{host}/{name}/{k}"] = p[k]
            for k in FLOATS:
                floats[f"{host}/{name}/{k}"] = p[k]
    for dev, entry in d["devices"].items():
        for k in DEVICE_COUNTS:
            counts[f"{dev}/{k}"] = entry[k]
        for k in DEVICE_FLOATS:
            floats[f"{dev}/{k}"] = entry[k]
    return {"counts": counts, "floats": floats}


def run_case(scenario: str, scheduler: str, seed: int, duration_s: float | None = None) -> dict[str, Any]:
    sc = cs.load_scenario(scenario)
    return fingerprint(cs.run(sc, scheduler, seed=seed, duration_s=duration_s or DURATION_S[scenario]))


SHORT = (("paper-3robots", "auction", 0, 30.0), ("paper-4devices", "ga", 1, 20.0),
         ("fault-sprint", "auction", 1, 60.0), ("fault-sprint", "local", 0, 60.0),
         ("congested-channel", "auction", 0, 30.0), ("fault-storm", "auction", 0, 130.0),
         ("paper-3robots-stage", "auction", 0, 30.0))
"""A few seconds of the golden: short runs that still cross a crash, a join, a leave, a random
failure and a congested channel. The default suite and the mutation runs check these; the full
golden is too long for a mutation run, where every call costs several times more."""


EXTRA = (("paper-3robots", "rl", 0), ("fault-storm", "rl", 0))
"""The shipped policy reads every observation field: these pin the BidderView path too."""


def cases() -> list[tuple[str, str, int]]:
    grid = [(sc, sched, seed) for sc in DURATION_S for sched in SCHEDULERS for seed in SEEDS]
    return grid + list(EXTRA)


def key(scenario: str, scheduler: str, seed: int) -> str:
    return f"{scenario} {scheduler} {seed}"


def record() -> None:
    out = {key(*c): run_case(*c) for c in cases()}
    PATH.write_text(json.dumps(out, indent=0, sort_keys=True) + "\n")
    print(f"wrote {PATH} ({len(out)} runs)")
    short = {short_key(c): run_case(*c) for c in SHORT}
    SHORT_PATH.write_text(json.dumps(short, indent=0, sort_keys=True) + "\n")
    print(f"wrote {SHORT_PATH} ({len(short)} runs)")


def short_key(case: tuple[str, str, int, float]) -> str:
    return f"{key(*case[:3])} {case[3]:g}s"


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit("usage: python -m tests.golden --record")
    record()
