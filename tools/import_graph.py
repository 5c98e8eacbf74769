"""Draw the package's import graph as a matrix in the import-linter contract's layer order: a
filled cell for every package that imports another (type-only imports included).

    python tools/import_graph.py --out docs/import-graph.png

The layers are read from ``pyproject.toml``; the imports from the code, by grimp (which
import-linter uses), so the picture is what the layer check checks. An arrow that points up a
layer would be a broken contract; the script says so and exits 1.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def layers() -> list[list[str]]:
    """The contract's layers, top first; each a list of its sibling packages."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contract = data["tool"]["importlinter"]["contracts"][0]
    return [[p.strip() for p in layer.split("|")] for layer in contract["layers"]]


def package_edges(packages: list[str]) -> set[tuple[str, str]]:
    """(importer, imported) between the contract's packages, from every module's imports."""
    graph = grimp.build_graph("cohortsim", include_external_packages=False)
    def owner(module: str) -> str | None:
        return max((p for p in packages if module == p or module.startswith(p + ".")), key=len, default=None)
    edges = set()
    for module in graph.modules:
        src = owner(module)
        for imported in graph.find_modules_directly_imported_by(module):
            dst = owner(imported)
            if src and dst and src != dst:
                edges.add((src, dst))
    return edges


def draw(rows: list[list[str]], edges: set[tuple[str, str]]) -> Figure:
    """The graph as a matrix: a row per importing package and a column per imported one, both
    in layer order (top layer first), so every import of a sound contract lies right of the
    diagonal; one against the layers would lie left of it (in red)."""
    order = [p for row in rows for p in row]
    level = {p: r for r, row in enumerate(rows) for p in row}
    n = len(order)
    fig = Figure(figsize=(8.5, 7.5), layout="constrained")
    ax = fig.subplots()
    for i, src in enumerate(order):
        for j, dst in enumerate(order):
            if (src, dst) in edges:
                bad = level[dst] <= level[src]
                ax.add_patch(Rectangle((j, i), 1, 1, color="#d62728" if bad else "#3182bd"))
    for r in range(1, len(rows)):  # layer boundaries
        k = sum(len(row) for row in rows[:r])
        ax.axhline(k, color="#bdbdbd", lw=0.6)
        ax.axvline(k, color="#bdbdbd", lw=0.6)
    labels = [p.removeprefix("cohortsim.") for p in order]
    ax.set_xticks([k + 0.5 for k in range(n)], labels, rotation=60, ha="right", fontsize=8)
    ax.set_yticks([k + 0.5 for k in range(n)], labels, fontsize=8)
    ax.set_xlim(0, n)
    ax.set_ylim(n, 0)
    ax.set_xlabel("imports ... (layers from the top one on the left)")
    ax.set_ylabel("this package ...")
    ax.set_title(f"cohortsim's imports between packages ({len(edges)}), in layer order: "
                 "all right of the diagonal\n(a cell left of it, in red, would break the contract; "
                 "grey lines separate the layers)", fontsize=9)
    ax.set_aspect("equal")
    return fig


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "import-graph.png")
    args = parser.parse_args()
    rows = layers()
    packages = [p for row in rows for p in row]
    edges = package_edges(packages)
    level = {p: r for r, row in enumerate(rows) for p in row}
    upward = sorted((a, b) for a, b in edges if level[b] <= level[a])
    draw(rows, edges).savefig(args.out, dpi=130)
    print(f"wrote {args.out}: {len(packages)} packages in {len(rows)} layers, {len(edges)} package imports")
    for a, b in upward:
        print(f"against the layers: {a} -> {b}", file=sys.stderr)
    return 1 if upward else 0


if __name__ == "__main__":
    sys.exit(main())
