"""Check the local Baseline against the paper's Baseline column (Fig. 8, Table I).

Calibration is done on the Baseline only (paper-results.md): device and workload parameters are
set so that these numbers land near the paper's; the other schedulers are then predictions.

    python benchmarks/calibrate_baseline.py [--duration 4200] [--seeds 0,1]
"""

from __future__ import annotations

import argparse

import cohortsim as cs

PAPER = {  # success %, CPU %, GPU %, energy Wh, SoC drop % (paper-results.md)
    "husky": (21.21, 15.94, 22.84, 144.30, 25.00),
    "jackal": (11.6, 23.54, 50.56, 34.89, 27.43),
    "spot": (10.3, 33.00, 45.00, 216.00, 67.00),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=4200.0)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--scheduler", default="local")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    runs = [cs.run("paper-3robots", args.scheduler, seed=s, duration_s=args.duration) for s in seeds]
    scale = 4200.0 / args.duration  # energy and SoC drop scaled to the paper's 70-minute window
    print(f"{'robot':8} {'success %':>16} {'CPU %':>14} {'GPU %':>14} {'energy Wh':>16} {'SoC drop %':>16}")
    for robot, ref in PAPER.items():
        succ = sum(r.success(robot) for r in runs) / len(runs) * 100
        dev = [r.devices[robot] for r in runs]
        cpu = sum(d["cpu_util"] for d in dev) / len(dev) * 100
        gpu = sum(d["gpu_util"] for d in dev) / len(dev) * 100
        wh = sum(d["energy_wh"] for d in dev) / len(dev) * scale
        soc = sum(d["soc_drop_pct"] for d in dev) / len(dev) * scale
        print(f"{robot:8} {succ:7.1f} ({ref[0]:6.1f}) {cpu:5.1f} ({ref[1]:5.1f}) {gpu:5.1f} ({ref[2]:5.1f}) "
              f"{wh:7.1f} ({ref[3]:6.1f}) {soc:7.1f} ({ref[4]:6.1f})")
    print("(paper Baseline in brackets; energy and SoC drop scaled to 70 min)")


if __name__ == "__main__":
    main()
