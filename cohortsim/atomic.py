"""Atomic writes: a reader sees the old file (or folder) or the new one, never half of one.

Everything cohortsim writes for keeps (results, baselines, datasets, policies, sweep rows) goes
through here: write next to the target, then rename over it. A crash or Ctrl-C mid-write
leaves at most a hidden temporary behind, never a torn target.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path


def write_text(path: Path, text: str) -> None:
    """Replace ``path`` with ``text`` (UTF-8) in one rename."""
    write_with(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_with(path: Path, write: Callable[[Path], object], suffix: str = "") -> None:
    """Replace ``path`` with what ``write(tmp)`` puts in a temporary file beside it.

    ``suffix`` ends the temporary's name, for writers that insist on one (``np.savez``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def new_folder_beside(folder: Path) -> Path:
    """An empty hidden folder next to ``folder``, to fill and then ``swap_in``."""
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))


MARK = ".cohortsim"
"""The file that says which cohortsim command wrote a folder (and so may replace it)."""


def mark(folder: Path, kind: str) -> None:
    """Say in ``folder`` (a finished temporary, before ``swap_in``) that ``kind`` wrote it."""
    (Path(folder) / MARK).write_text(kind + "\n", encoding="utf-8")


def replaceable(folder: Path, kind: str) -> bool:
    """Whether ``folder`` may be replaced whole by a writer of ``kind`` without --force: it is
    absent or empty, or that writer made it (its mark says so). Anything else holds a user's
    files, which are never deleted unasked."""
    folder = Path(folder)
    if not folder.exists():
        return True
    if not folder.is_dir():
        return False
    if not any(folder.iterdir()):
        return True
    try:
        return (folder / MARK).read_text(encoding="utf-8").strip() == kind
    except (OSError, UnicodeDecodeError):
        return False


def swap_in(tmp: Path, folder: Path) -> None:
    """Put the finished folder ``tmp`` in place of ``folder`` as a whole (the old one, if any,
    is renamed aside first and removed after)."""
    folder = Path(folder)
    if folder.exists():
        old = folder.with_name(folder.name + ".old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(folder, old)
        os.replace(tmp, folder)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, folder)


def move_files_into(tmp: Path, out: Path) -> None:
    """Move each finished file of ``tmp`` into ``out`` (each by one rename; other files in
    ``out`` stay), then drop ``tmp``."""
    out.mkdir(parents=True, exist_ok=True)
    for f in tmp.iterdir():
        os.replace(f, out / f.name)
    tmp.rmdir()
