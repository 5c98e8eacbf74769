"""Fleet-size scaling: wall time and peak memory of 30 simulated minutes, auction scheduler.

    python benchmarks/bench_scaling.py [--sizes 3,10,25,50,100] [--duration 1800] [--plot docs/scaling.png]

Each size runs in a fresh subprocess (so peak RSS is that run's own) on a fleet from
``cohortsim fleet`` (seed 0). Prints a table and the growth exponent between the last two sizes
(log wall time ratio / log size ratio: 1 = linear, 2 = quadratic).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from cohortsim.experiments.fleetgen import generate_fleet
n, dur = int(sys.argv[1]), float(sys.argv[2])
sc = validate_scenario(generate_fleet(n, seed=0, duration_s=dur))
t0 = time.perf_counter()
s = cs.run(sc, "auction", seed=0)
wall = time.perf_counter() - t0
rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
ok = sum(h["success_rate"] for h in s.hosts.values()) / len(s.hosts)
print(json.dumps({"robots": n, "devices": len(sc.fleet), "wall_s": wall, "peak_rss_mb": rss_mb,
                  "stages": s.stages_executed, "auctions": s.network["auctions"],
                  "mean_success": ok}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="3,10,25,50,100")
    ap.add_argument("--duration", type=float, default=1800.0)
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "child.py"
        script.write_text(CHILD)
        for n in [int(x) for x in args.sizes.split(",")]:
            out = subprocess.run([sys.executable, str(script), str(n), str(args.duration)],
                                 capture_output=True, text=True, check=True)
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
            r = rows[-1]
            print(f"N={n:4d} devices={r['devices']:4d} wall {r['wall_s']:8.1f} s  peak RSS "
                  f"{r['peak_rss_mb']:7.1f} MB  stages {r['stages']:9,d}  "
                  f"({r['stages'] / r['wall_s']:,.0f}/s)  mean success {r['mean_success']:.2f}", flush=True)
    if len(rows) >= 2:
        a, b = rows[-2], rows[-1]
        k = math.log(b["wall_s"] / a["wall_s"]) / math.log(b["robots"] / a["robots"])
        print(f"growth exponent of wall time from N={a['robots']} to N={b['robots']}: {k:.2f} "
              "(1 = linear, 2 = quadratic)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    if args.plot:
        plot(rows, args.plot, args.duration)


def plot(rows: list[dict], path: Path, duration: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    n = [r["robots"] for r in rows]
    fig = Figure(figsize=(10, 4))
    ax_t, ax_m = fig.subplots(1, 2)
    wall = [r["wall_s"] for r in rows]
    ax_t.loglog(n, wall, "o-", label="measured")
    ax_t.loglog(n, [wall[0] * x / n[0] for x in n], ":", color="grey", label=f"linear from N={n[0]}")
    ax_t.loglog(n, [wall[0] * (x / n[0]) ** 2 for x in n], "--", color="grey", label=f"quadratic from N={n[0]}")
    ax_t.set_xlabel("robots")
    ax_t.set_ylabel("wall time (s)")
    ax_t.set_title(f"{duration / 60:g} simulated minutes, auction")
    ax_t.legend(fontsize=8)
    ax_m.plot(n, [r["peak_rss_mb"] for r in rows], "o-")
    ax_m.set_xlabel("robots")
    ax_m.set_ylabel("peak RSS (MB)")
    ax_m.set_title("peak memory of the run's process")
    for ax in (ax_t, ax_m):
        ax.grid(alpha=0.3, which="both")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
