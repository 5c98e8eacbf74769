"""The ``cohortsim`` command run in-process: the same entry point (``cohortsim.cli.main``,
which turns errors into one line and exit 2), without a Python start-up per call. Use a
subprocess only where the process itself is the point (Ctrl-C, packaging, a clean import)."""

from __future__ import annotations

import contextlib
import io
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from cohortsim.cli import main


@dataclass
class Result:
    """What a subprocess.CompletedProcess would hold."""

    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str | Path, cwd: Path | None = None) -> Result:
    out, err = io.StringIO(), io.StringIO()
    old_env = {k: os.environ.get(k) for k in ("NO_COLOR", "COLUMNS")}
    os.environ.update(NO_COLOR="1", COLUMNS="200")
    old_cwd, old_argv = Path.cwd(), sys.argv
    sys.argv = ["cohortsim", *map(str, args)]  # what a real invocation sees (train records it)
    code = 0
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main([str(a) for a in args])
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old_argv
        os.chdir(old_cwd)
        for k, v in old_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return Result(code, out.getvalue(), err.getvalue())
