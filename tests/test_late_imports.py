"""Every import of a cohortsim module sits at the top of its file, where the layer check sees
it, unless importing it early would load a heavy optional dependency (matplotlib for figures,
torch for training or a policy file) that a command may not need; such a late import says why
on its own line."""

from __future__ import annotations

import ast

from tests.paths import ROOT

HEAVY = ("cohortsim.plots", "cohortsim.calibration.figures", "cohortsim.rl.awr", "cohortsim.rl.bc",
         "cohortsim.rl.mappo", "cohortsim.rl.trainer", "cohortsim.rl.checkpoint")
"""What may be imported late: each module loads matplotlib or torch."""
REGISTER = ("cohortsim/cli/__init__.py", "cohortsim.cli")
"""The CLI's commands register on import, after the app they register on exists."""


def late_imports() -> list[tuple[str, int, str, str]]:
    found = []
    for path in sorted((ROOT / "cohortsim").rglob("*.py")):
        source = path.read_text(encoding="utf-8")
        tree, lines = ast.parse(source), source.splitlines()
        typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                       and "TYPE_CHECKING" in ast.unparse(node.test) for n in ast.walk(node)}
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for n in ast.walk(fn):
                if isinstance(n, ast.Import | ast.ImportFrom) and id(n) not in typing_only:
                    module = n.module if isinstance(n, ast.ImportFrom) else n.names[0].name
                    if module and module.startswith("cohortsim"):
                        found.append((str(path.relative_to(ROOT)), n.lineno, module, lines[n.lineno - 1]))
    return found


def test_a_late_import_saves_a_heavy_dependency_and_says_so():
    found = late_imports()
    assert found, "the check found no late import at all: it is not looking"
    bad = [f"{path}:{line}: {module}" for path, line, module, text in found
           if not ((module.startswith(HEAVY) or (path, module) == REGISTER) and "#" in text)]
    assert not bad, "late imports with no heavy dependency to save, or no reason given:\n" + "\n".join(bad)
