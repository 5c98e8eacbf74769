"""Print the README's side-by-side tables (simulator vs paper) from `compare --out` folders.

    cohortsim compare paper-3robots --seeds 3 --out results/paper-3robots   (and the other three)
    python benchmarks/paper_tables.py results
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

PAPER_SUCCESS = {
    "local": {"husky": 21.21, "jackal": 11.6, "spot": 10.3},
    "auction": {"husky": 30.1, "jackal": 17.9, "spot": 22.0},
    "ga": {"husky": 22.1, "jackal": 19.9, "spot": 16.2},
    "rl": {"husky": 54.0, "jackal": 41.5, "spot": 33.2},
}
PAPER_TABLE1 = {  # CPU %, GPU %, energy Wh, SoC drop %
    ("husky", "local"): (15.94, 22.84, 144.30, 25.00), ("husky", "ga"): (10.94, 33.73, 147.80, 27.00),
    ("husky", "auction"): (18.36, 28.60, 166.22, 26.30), ("husky", "rl"): (23.80, 46.20, 175.70, 20.50),
    ("jackal", "local"): (23.54, 50.56, 34.89, 27.43), ("jackal", "ga"): (27.67, 55.20, 27.28, 25.60),
    ("jackal", "auction"): (28.65, 48.20, 30.55, 25.10), ("jackal", "rl"): (25.38, 62.62, 31.85, 21.74),
    ("spot", "local"): (33.00, 45.00, 216.00, 67.00), ("spot", "ga"): (46.80, 47.67, 232.10, 64.80),
    ("spot", "auction"): (34.60, 43.82, 210.60, 68.70), ("spot", "rl"): (35.00, 58.00, 198.00, 62.00),
}
PAPER_TABLE2 = {  # RL success % (Table II)
    "paper-3robots": {"husky": 54.0, "jackal": 41.5, "spot": 33.2},
    "paper-4devices": {"husky": 58.32, "jackal": 45.46, "spot": 39.40},
    "paper-spot-offline": {"husky": 50.30, "jackal": 41.08},
    "paper-yolo-stress": {"husky": 49.1, "jackal": 39.8, "spot": 31.08},
}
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
