"""The optional compiled accelerator: the hot modules built with mypyc, the source their truth.

``make`` (through ``tools/build_accel.py``) compiles the modules in :data:`ACCELERATED` with
mypyc when a C compiler is there, and writes a stamp: the SHA-256 of each module's source and
the Python and mypy versions it was built with. Python imports a compiled module in place of
its ``.py`` when both sit side by side; :func:`install`, run first thing by ``import
cohortsim``, decides whether to let it:

- the compiled build is used only when the stamp matches every module's source now, so an
  edited module never runs as its stale compiled copy. It is all or nothing: a compiled
  module reads the native classes of the others directly, so one module in source with the
  rest compiled would not run;
- ``COHORTSIM_PURE=1`` (any value but empty or ``0``) asks for the source: the test suite runs
  so, since it monkeypatches module functions that compiled callers would never see.

Both give the same results bit for bit (mypyc computes with C doubles, which round as
Python's floats do); ``tests/kernel/test_accel.py`` runs the kernel golden compiled when the
build is there. ``state()`` says which one this process runs and why.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

PACKAGE = Path(__file__).resolve().parent.parent
"""The ``cohortsim`` package folder."""
STAMP = PACKAGE / "_accel.json"
"""What the build compiled, from which sources (``tools/build_accel.py`` writes it)."""
GROUP = "cohortsim._accel"
"""mypyc's group name: its shared library is ``cohortsim/_accel__mypyc*.so``."""
ENV_PURE = "COHORTSIM_PURE"

ACCELERATED: tuple[str, ...] = (
    "cohortsim.models.battery", "cohortsim.models.compute", "cohortsim.models.device",
    "cohortsim.models.mobility", "cohortsim.models.radio", "cohortsim.models.route",
    "cohortsim.models.sharing", "cohortsim.models.slots", "cohortsim.models.thermal",
    "cohortsim.protocol.auction", "cohortsim.protocol.observation", "cohortsim.protocol.request",
    "cohortsim.kernel.bid_window", "cohortsim.kernel.counters", "cohortsim.kernel.faults",
    "cohortsim.kernel.frames", "cohortsim.kernel.holdings", "cohortsim.kernel.neighbours",
    "cohortsim.kernel.network", "cohortsim.kernel.sketch", "cohortsim.kernel.telemetry",
    "cohortsim.kernel.trace", "cohortsim.schedulers.cost",
)
"""The modules compiled: the per-stage path, the models it integrates and the auction's cost
bid. Left in source: a
class that user code subclasses (``protocol.contract.Scheduler``: an interpreted class cannot
inherit from a compiled one), the registry's dynamic imports, ``World``'s construction (once a
run) and an exception class (mypyc cannot compile ``RuntimeError`` subclasses)."""

_state = "pure: not decided yet"


def source_path(module: str) -> Path:
    """The ``.py`` file of one of :data:`ACCELERATED`."""
    return PACKAGE.joinpath(*module.split(".")[1:]).with_suffix(".py")


def digest(modules: Sequence[str] = ACCELERATED) -> dict[str, str]:
    """SHA-256 of each module's source, as the stamp records it."""
    return {m: hashlib.sha256(source_path(m).read_bytes()).hexdigest() for m in modules}


def python_tag() -> str:
    """The interpreter a build belongs to (its extension suffix names the ABI)."""
    return f"{sys.implementation.cache_tag} {importlib.machinery.EXTENSION_SUFFIXES[0]}"


def _compiled(module: str) -> bool:
    stem = source_path(module).with_suffix("")
    return any(stem.with_name(stem.name + s).exists() for s in importlib.machinery.EXTENSION_SUFFIXES)


def decide(environ: dict[str, str] | None = None) -> tuple[bool, str]:
    """(use the compiled build, why) for this checkout and environment."""
    env = os.environ if environ is None else environ
    if env.get(ENV_PURE, "") not in ("", "0"):
        return False, f"pure: {ENV_PURE} is set"
    if not STAMP.exists():
        return False, "pure: no compiled build (make accel builds one when a C compiler is there)"
    try:
        stamp = json.loads(STAMP.read_text())
        sources = stamp["sources"]
        built_for = stamp["python"]
    except (OSError, ValueError, KeyError, TypeError):
        return False, f"pure: {STAMP.name} is unreadable; make accel rebuilds it"
    if built_for != python_tag():
        return False, f"pure: the build is for {built_for}, not {python_tag()}; make accel rebuilds it"
    if set(sources) != set(ACCELERATED):
        return False, "pure: the build compiled other modules than this version lists; make accel rebuilds it"
    changed = [m for m, h in digest().items() if sources[m] != h]
    if changed:
        return False, (f"pure: {source_path(changed[0]).relative_to(PACKAGE.parent)} changed since the "
                       f"build ({len(changed)} module(s)); make accel rebuilds it")
    missing = [m for m in ACCELERATED if not _compiled(m)]
    if missing:
        return False, f"pure: {missing[0]} has no compiled module; make accel rebuilds it"
    return True, f"compiled: {len(ACCELERATED)} modules (mypyc {stamp.get('mypy', '?')})"


class _SourceFinder(importlib.abc.MetaPathFinder):
    """Imports the accelerated modules from their ``.py`` files, past a compiled copy."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname in ACCELERATED:
            return importlib.util.spec_from_file_location(fullname, source_path(fullname))
        return None


def install() -> None:
    """Decide once per process; in source mode, put the source finder first on the path."""
    global _state
    use, _state = decide()
    if not use and not any(isinstance(f, _SourceFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceFinder())


def state() -> str:
    """Which code this process runs: ``compiled: ...`` or ``pure: <why>``."""
    return _state
