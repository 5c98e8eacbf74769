"""Print docs/paper.md's side-by-side tables (simulator vs paper) from `compare --out` folders.

    cohortsim compare paper-3robots --seeds 3 --out results/paper-3robots   (and the other three)
    python benchmarks/paper_tables.py results
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from cohortsim.paper import SUCCESS_PCT as PAPER_SUCCESS
from cohortsim.paper import TABLE1 as PAPER_TABLE1
from cohortsim.paper import TABLE2_RL_SUCCESS_PCT as PAPER_TABLE2

NAMES = {"local": "Baseline", "auction": "Auction", "ga": "GA", "rl": "RL"}


def load(root: Path, name: str) -> dict | None:
    p = root / name / "results.json"
    return json.loads(p.read_text()) if p.is_file() else None


def row(data: dict, host: str, sched: str) -> dict | None:
    return next((r for r in data["table"] if r["host"] == host and r["scheduler"] == sched), None)


def pipeline_success(data: dict, sched: str, pipe: str) -> float:
    """Success % of one pipeline's frames over every host and seed."""
    ok = resolved = 0
    for summary in data["results"][sched]:
        for h in summary["hosts"].values():
            p = h["pipelines"].get(pipe)
            if p:
                ok += p["successes"]
                resolved += p["completed"] + p["dropped"] + p["failed"]
    return 100.0 * ok / max(resolved, 1)


def main(root: Path) -> None:
    d3 = load(root, "paper-3robots")
    scheds = list(d3["results"])
    print(f"Success rate (%), paper-3robots, mean ± 95 % CI over seeds {d3['seeds']} (paper in brackets)\n")
    missing_rl = "rl" not in scheds  # compare skips rl when no policy is found
    print("| robot | " + " | ".join(NAMES.get(s, s) for s in scheds) + (" | RL |" if missing_rl else " |"))
    print("|---" * (len(scheds) + 1 + missing_rl) + "|")
    for host in ("husky", "jackal", "spot"):
        cells = []
        for s in scheds:
            r = row(d3, host, s)
            cells.append(f"{r['success_pct']:.1f} ± {r['success_ci95_pct']:.1f} ({PAPER_SUCCESS[s][host]:g})")
        if missing_rl:
            cells.append(f"no policy ({PAPER_SUCCESS['rl'][host]:g})")
        print(f"| {host.capitalize()} | " + " | ".join(cells) + " |")
    print("\nSuccess per pipeline (%), paper-3robots: CLIP / SAM frames over all three hosts "
          "(the paper reports no split)\n")
    print("| pipeline | " + " | ".join(NAMES.get(s, s) for s in scheds) + " |")
    print("|---" * (len(scheds) + 1) + "|")
    for pipe in ("clip", "sam"):
        print(f"| {pipe.upper()} | " + " | ".join(f"{pipeline_success(d3, s, pipe):.1f}" for s in scheds) + " |")
    print("\nTable I, paper-3robots, 70 minutes (paper in brackets)\n")
    print("| robot | method | CPU % | GPU % | energy Wh | SoC drop % |")
    print("|---|---|---|---|---|---|")
    for host in ("husky", "jackal", "spot"):
        for s in scheds:
            r = row(d3, host, s)
            p = PAPER_TABLE1[(host, s)]
            print(f"| {host.capitalize()} | {NAMES.get(s, s)} | {r['cpu_pct']:.1f} ({p[0]:g}) | "
                  f"{r['gpu_pct']:.1f} ({p[1]:g}) | {r['energy_wh']:.1f} ({p[2]:g}) | "
                  f"{r['soc_drop_pct']:.1f} ({p[3]:g}) |")
    print("\nTable II settings: success % per scheduler here; the paper reports RL only (last column)\n")
    print("| setting | robot | " + " | ".join(NAMES.get(s, s) for s in scheds) + " | paper RL |")
    print("|---|---|" + "---|" * len(scheds) + "---|")
    for name, ref in PAPER_TABLE2.items():
        d = load(root, name)
        if d is None:
            continue
        for host, val in ref.items():
            cells = [f"{row(d, host, s)['success_pct']:.1f}" for s in scheds]
            print(f"| {name} | {host.capitalize()} | " + " | ".join(cells) + f" | {val:g} |")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "results"))
