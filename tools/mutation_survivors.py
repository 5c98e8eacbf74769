"""List the mutants that survived the last ``make mutation`` run, grouped by function.

    python tools/mutation_survivors.py [--out mutants/survivors.md]

Reads mutmut's results in ``mutants/`` (run from the repository root, after ``mutmut run``) and
writes one Markdown section per function: each surviving mutant's changed line, before and
after. docs/testing.md says why the ones that remain survive.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

NAME = re.compile(r"^\s*(\S+__mutmut_\d+): (\w[\w ]*)$")


def mutmut(*args: str) -> str:
    return subprocess.run([sys.executable, "-m", "mutmut", *args], capture_output=True, text=True,
                          check=True).stdout


def survivors() -> list[str]:
    names = []
    for line in mutmut("results").splitlines():
        m = NAME.match(line)
        if m and m.group(2).strip() in ("survived", "no tests"):
            names.append(m.group(1))
    return names


def change(name: str) -> list[str]:
    """The removed and added lines of one mutant's diff (mutmut 3.8.1 cannot show every one)."""
    try:
        shown = mutmut("show", name)
    except subprocess.CalledProcessError as exc:
        last = (exc.stderr or "").strip().splitlines()[-1:] or ["mutmut show failed"]
        return [f"# (no diff: {last[0]})"]
    return [line for line in shown.splitlines()
            if line.startswith(("-", "+")) and not line.startswith(("---", "+++"))]


def function_of(name: str) -> str:
    module, _, rest = name.rpartition(".x")
    func = rest.rsplit("__mutmut_", 1)[0]
    # mutmut names a method xǁClassǁmethod and a function x_function
    func = func[1:].replace("ǁ", ".") if func.startswith("ǁ") else func[1:]
    return f"{module}.{func}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("mutants/survivors.md"))
    args = ap.parse_args()
    groups: dict[str, list[tuple[str, list[str]]]] = defaultdict(list)
    names = survivors()
    for k, name in enumerate(names, 1):
        groups[function_of(name)].append((name.rsplit("__mutmut_", 1)[1], change(name)))
        if k % 25 == 0:
            print(f"{k}/{len(names)} read", file=sys.stderr)
    lines = [f"# Surviving mutants ({len(names)})", ""]
    for func in sorted(groups):
        lines += [f"## `{func}` ({len(groups[func])})", "", "```diff"]
        for number, diff in groups[func]:
            lines += [f"# mutant {number}", *diff]
        lines += ["```", ""]
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}: {len(names)} survivors in {len(groups)} functions")


if __name__ == "__main__":
    main()
