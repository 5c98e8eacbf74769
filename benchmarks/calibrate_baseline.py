"""Compare a scheduler on paper-3robots (or another scenario of the same fleet) with the paper's
column for it (Fig. 8, Table I).

Calibration is done on the local Baseline only: device and workload
parameters are set so that ``--scheduler local`` lands near the paper's Baseline. Every other
scheduler's numbers are predictions to compare, not targets.

    python benchmarks/calibrate_baseline.py [--scheduler local] [--duration 4200] [--seeds 0,1,2]
    python benchmarks/calibrate_baseline.py --scheduler auction
    python benchmarks/calibrate_baseline.py --scheduler auction --set protocol.offer=processor
    python benchmarks/calibrate_baseline.py --scenario paper-3robots-stage --scheduler auction
"""

from __future__ import annotations

import argparse

import cohortsim as cs
from cohortsim.cli import apply_sets
from cohortsim.cli.run import parse_options
from cohortsim.paper import SUCCESS_PCT, TABLE1

# success %, CPU %, GPU %, energy Wh, SoC drop % (the COHORT paper, Fig. 8 and Table I)
PAPER = {sched: {host: (SUCCESS_PCT[sched][host], *TABLE1[(host, sched)]) for host in SUCCESS_PCT[sched]}
         for sched in ("local", "auction", "ga")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="paper-3robots")
    ap.add_argument("--scheduler", default="local")
    ap.add_argument("--option", action="append", default=[], help="scheduler option key=value")
    ap.add_argument("--set", action="append", default=[], dest="sets",
                    help="scenario change PATH=VALUE (as cohortsim --set), e.g. protocol.offer=processor")
    ap.add_argument("--duration", type=float, default=4200.0)
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    options = parse_options(args.option)
    sched = cs.make_scheduler(args.scheduler, **options)
    sc = apply_sets(cs.load_scenario(args.scenario), args.sets)
    runs = [cs.run(sc, sched, seed=s, duration_s=args.duration) for s in seeds]
    paper = PAPER.get(args.scheduler, PAPER["local"])
    scale = 4200.0 / args.duration  # energy and SoC drop scaled to the paper's 70-minute window
    print(f"{args.scenario}, {args.scheduler} {options or ''} {' '.join(args.sets)}, {args.duration:g} s, seeds {args.seeds}")
    print(f"{'robot':8} {'success %':>16} {'CPU %':>14} {'GPU %':>14} {'energy Wh':>16} {'SoC drop %':>16}")
    for robot, ref in paper.items():
        succ = sum(r.success(robot) for r in runs) / len(runs) * 100
        dev = [r.devices[robot] for r in runs]
        cpu = sum(d["cpu_util"] for d in dev) / len(dev) * 100
        gpu = sum(d["gpu_util"] for d in dev) / len(dev) * 100
        wh = sum(d["energy_wh"] for d in dev) / len(dev) * scale
        soc = sum(d["soc_drop_pct"] for d in dev) / len(dev) * scale
        print(f"{robot:8} {succ:7.1f} ({ref[0]:6.1f}) {cpu:5.1f} ({ref[1]:5.1f}) {gpu:5.1f} ({ref[2]:5.1f}) "
              f"{wh:7.1f} ({ref[3]:6.1f}) {soc:7.1f} ({ref[4]:6.1f})")
    which = "Baseline" if args.scheduler not in PAPER or args.scheduler == "local" else args.scheduler
    print(f"(paper {which} in brackets; energy and SoC drop scaled to 70 min)")


if __name__ == "__main__":
    main()
