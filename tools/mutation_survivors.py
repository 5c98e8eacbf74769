"""List the mutants the last ``make mutation`` run did not kill, grouped by function, and count
the run's results.

    python tools/mutation_survivors.py [--mutants mutants] [--out docs/mutation-survivors.md]
    python tools/mutation_survivors.py --mutants runs/gate --mutants runs/atomic --part extended

``--mutants`` may be given more than once: the runs are counted together (a package run on its
own, ``source_paths`` narrowed to it, leaves its own folder). With ``--part NAME`` the result is
written as one part of ``--out``, between ``<!-- part NAME -->`` and ``<!-- end part NAME -->``
(replaced if there, appended otherwise), and the rest of the file is kept: how the packages run
one at a time are added beside the survivors of a run of the whole scope.

Each survivor is shown with the reason it is equivalent (or why no test here can see it), from
the rules in ``tools/mutation_reasons.py``; a survivor no rule explains is marked so, and the
count of those is printed: a new one is a test to write or a rule to add.

It reads what mutmut 3.8.1 leaves in ``mutants/``: a ``.meta`` file per source file (each
mutant's exit code and duration) and the mutated source itself, where every mutant is a copy
of its function named ``x_<function>__mutmut_<n>`` beside ``x_<function>__mutmut_orig``. The
diff of a mutant is the difference of the two copies. This needs no ``mutmut show``, which
cannot show every mutant and can overwrite the mutated sources after a run is stopped.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import json
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from mutation_reasons import reason_for  # noqa: E402 - the rules sit beside this script

KILLED = "killed"
CODES = {0: "survived", 1: KILLED, 3: KILLED, -24: "timeout", 24: "timeout", 152: "timeout",
         33: "no tests", 34: "skipped", 37: "type check"}


def outcome(code: int | None) -> str:
    if code is None:
        return "not tested"
    return CODES.get(code, KILLED if code else "survived")


def functions(source: str) -> dict[str, str]:
    """Each function's source by name: its lines, from ``def`` to its end (ast.get_source_segment
    splits the whole file again for every function, which took minutes on a file of mutants)."""
    lines = source.splitlines()
    tree = ast.parse(source)
    return {n.name: "\n".join(lines[n.lineno - 1:n.end_lineno]).lstrip() for n in ast.walk(tree)
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}


def diff(funcs: dict[str, str], key: str) -> list[str]:
    """The removed and added lines of one mutant (its name is ``module.x_func__mutmut_N``)."""
    name = key.split(".")[-1]
    orig = re.sub(r"__mutmut_\d+$", "__mutmut_orig", name)
    a, b = funcs.get(orig), funcs.get(name)
    if a is None or b is None:
        return ["(source not found)"]
    a, b = a.replace(orig, "f"), b.replace(name, "f")
    return [line for line in difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="", n=0)
            if line[:1] in "+-" and line[:3] not in ("+++", "---")]


def _package(parts: tuple[str, ...]) -> str:
    """``models/`` for a file of a package; ``core/atomic.py`` or ``experiments/sweep/`` inside the
    folders that hold several packages' modules."""
    if len(parts) <= 2:
        return ""
    if parts[1] in ("core", "experiments", "env"):
        return f"{parts[1]}/{parts[2]}" + ("/" if len(parts) > 3 else "")
    return f"{parts[1]}/"


def read_all(roots: list[Path]) -> tuple[Counter, dict[str, Counter], dict[str, list[tuple[str, float, list[str]]]]]:
    """``read`` over several run folders, counted together."""
    total: Counter = Counter()
    per_package: dict[str, Counter] = defaultdict(Counter)
    left: dict[str, list[tuple[str, float, list[str]]]] = defaultdict(list)
    for root in roots:
        t, p, lft = read(root)
        total.update(t)
        for package, c in p.items():
            per_package[package].update(c)
        for func, mutants in lft.items():
            left[func].extend(mutants)
    return total, per_package, left


def write_part(out: Path, name: str, text: str) -> None:
    """Put ``text`` in ``out`` as the part ``name``: in place of that part, or at the end."""
    start, end = f"<!-- part {name} -->", f"<!-- end part {name} -->"
    old = out.read_text(encoding="utf-8") if out.is_file() else ""
    block = f"{start}\n{text}\n{end}\n"
    if start in old and end in old:
        before, rest = old.split(start, 1)
        after = rest.split(end, 1)[1].lstrip("\n")
        new = before + block + after
    else:
        new = old.rstrip("\n") + ("\n\n" if old else "") + block
    out.write_text(new, encoding="utf-8")


def read(root: Path) -> tuple[Counter, dict[str, Counter], dict[str, list[tuple[str, float, list[str]]]]]:
    """Counts overall and per package, and the not-killed mutants per function."""
    total: Counter = Counter()
    per_package: dict[str, Counter] = defaultdict(Counter)
    left: dict[str, list[tuple[str, float, list[str]]]] = defaultdict(list)
    for meta in sorted(root.rglob("*.py.meta")):
        try:
            data = json.loads(meta.read_text(encoding="utf-8"))
        except ValueError:  # a run stopped while mutmut was writing it
            print(f"warning: {meta} is not complete JSON; its mutants are not counted", file=sys.stderr)
            continue
        source = meta.with_suffix("")
        funcs = functions(source.read_text(encoding="utf-8")) if source.is_file() else {}
        package = _package(source.relative_to(root).parts)
        for key, code in sorted(data.get("exit_code_by_key", {}).items()):
            what = outcome(code)
            total[what] += 1
            per_package[package][what] += 1
            if what in ("survived", "no tests"):
                func = re.sub(r"__mutmut_\d+$", "", key.split(".")[-1]).removeprefix("x_").replace("ǁ", ".")
                module = ".".join(key.split(".")[:-1])
                left[f"{module}.{func.strip('.')}"].append(
                    (key, data.get("durations_by_key", {}).get(key, 0.0), diff(funcs, key)))
    return total, per_package, left


def score(c: Counter) -> tuple[int, int]:
    """(killed or timed out, tested) where tested excludes the untested and skipped."""
    tested = sum(n for k, n in c.items() if k not in ("not tested", "skipped"))
    return c[KILLED] + c["timeout"], tested


def markdown(total: Counter, per_package: dict[str, Counter], left: dict, part: str | None = None) -> str:
    k, n = score(total)
    unexplained = sum(1 for func, mutants in left.items() for _, _, lines in mutants
                      if reason_for(func, lines) is None)
    h = "#" if part is None else "##"  # a part sits one level down in the file
    title = "Mutants not killed" if part is None else f"Mutants not killed: {part}"
    out = [f"{h} {title}", "",
           "Written by `python tools/mutation_survivors.py` after a `make mutation` run; "
           "[testing.md](testing.md) says why they survive.", "",
           f"Killed (or timed out) {k:,} of {n:,} tested: {100 * k / max(n, 1):.1f} %. "
           f"Not tested: {total['not tested']:,}. Survivors without a recorded reason: {unexplained}.", "",
           "| package | killed / tested | score |", "|---|---|---|"]
    for package, c in sorted(per_package.items()):
        pk, pn = score(c)
        if pn:
            out.append(f"| `{package}` | {pk:,} / {pn:,} | {100 * pk / pn:.1f} % |")
    out.append("")
    for func, mutants in sorted(left.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        out += [f"{h}# `{func}` ({len(mutants)})", ""]
        for key, seconds, lines in mutants:
            why = reason_for(func, lines) or "**not yet explained**"
            out.append(f"- `{key.split('__mutmut_')[-1]}` ({seconds:.0f} s): {why}")
            out += ["  ```diff", *[f"  {line}" for line in lines], "  ```"]
        out.append("")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mutants", type=Path, action="append",
                    help="a run's mutants/ folder (default mutants); more than one are counted together")
    ap.add_argument("--out", type=Path, default=Path("docs/mutation-survivors.md"))
    ap.add_argument("--part", help="write the result as this part of --out, keeping the rest of the file")
    args = ap.parse_args(argv)
    roots = args.mutants or [Path("mutants")]
    for root in roots:
        if not root.is_dir():
            print(f"error: {root} not found (run `make mutation` first)", file=sys.stderr)
            return 2
    total, per_package, left = read_all(roots)
    if args.part:
        write_part(args.out, args.part, markdown(total, per_package, left, part=args.part))
    else:
        args.out.write_text(markdown(total, per_package, left) + "\n", encoding="utf-8")
    k, n = score(total)
    unexplained = sum(1 for func, mutants in left.items() for _, _, lines in mutants
                      if reason_for(func, lines) is None)
    print(f"killed {k} of {n} tested ({100 * k / max(n, 1):.1f} %), {total['not tested']} not tested; "
          f"{sum(len(v) for v in left.values())} not killed ({unexplained} not yet explained), in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
