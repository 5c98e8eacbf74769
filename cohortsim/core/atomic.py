"""Atomic writes: a reader sees the old file (or folder) or the new one, never half of one.

Everything cohortsim writes for keeps (results, baselines, datasets, policies, sweep rows) goes
through here: write next to the target, then rename over it. A crash or Ctrl-C mid-write
leaves at most a hidden temporary behind, never a torn target.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from cohortsim.core.errors import ConfigError


def write_text(path: Path, text: str) -> None:
    """Replace ``path`` with ``text`` (UTF-8) in one rename."""
    write_with(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_with(path: Path, write: Callable[[Path], object], suffix: str = "") -> None:
    """Replace ``path`` with what ``write(tmp)`` puts in a temporary file beside it.

    ``suffix`` ends the temporary's name, for writers that insist on one (``np.savez``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # a name of its own per write (not a fixed ".name.tmp"): two writers of one file must not
    # write into, or rename away, each other's temporary
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; a plain open() would not
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _read_umask() -> int:
    mask = os.umask(0)  # the only way to read it is to set it; done once, at import
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def new_folder_beside(folder: Path) -> Path:
    """An empty hidden folder next to ``folder``, to fill and then ``swap_in``."""
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))
    os.chmod(tmp, 0o777 & ~_UMASK)  # mkdtemp makes it private; the swapped-in folder must not be
    return tmp


MARK = ".cohortsim"
"""The file that says which cohortsim command wrote a folder (and so may replace it)."""


def command_line() -> str:
    """This process's command line as a shell would show it: ``cohortsim run ...`` from the CLI,
    ``myscript.py ...`` from a script that called the Python API."""
    name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"
    if name == "__main__.py":  # python -m cohortsim
        name = "cohortsim"
    return shlex.join([name, *sys.argv[1:]])


def record_command(folder: Path, command: str | None = None) -> None:
    """``folder/command.txt``: the command that made the folder (the report page shows it)."""
    write_text(Path(folder) / "command.txt", (command or command_line()) + "\n")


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
    if not any(p.name != ".cohortsim.lock" for p in folder.iterdir()):
        return True
    try:
        return (folder / MARK).read_text(encoding="utf-8").strip() == kind
    except (OSError, UnicodeDecodeError):
        pass
    # a folder of a release before the mark: the command line it recorded says who wrote it
    legacy = _LEGACY_COMMAND.get(kind)
    try:
        return legacy is not None and (folder / "command.txt").read_text(encoding="utf-8").startswith(legacy)
    except (OSError, UnicodeDecodeError):
        return False


_LEGACY_COMMAND = {"comparison": "cohortsim compare ", "run": "cohortsim run "}
"""How ``command.txt`` begins in a folder that ``compare`` or ``run`` wrote before folders were marked."""


def claim(folder: Path, kind: str, force: bool, option: str = "--out") -> None:
    """Make ``folder`` the output folder of a ``kind`` writer: refuse (ConfigError) a non-empty
    folder that another writer or the user made, unless ``force``; then create it and mark it."""

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ConfigError([f"{option} {folder}: exists and is not a folder"])
    if not force and not replaceable(folder, kind):
        raise ConfigError([f"{option} {folder} is not empty and was not written by cohortsim as a {kind} "
                           "folder; choose a new folder, or pass --force to write into it (files of the "
                           "same names are replaced)"])
    folder.mkdir(parents=True, exist_ok=True)
    mark(folder, kind)


def check_file_target(path: Path, force: bool, is_ours: Callable[[Path], bool], command: str,
                      option: str = "--out") -> None:
    """Refuse (ConfigError) to replace an existing file that ``command`` did not write (as
    ``is_ours`` tells from its content), unless ``force``."""

    path = Path(path)
    if force or not path.exists():
        return
    try:
        ours = path.is_file() and is_ours(path)
    except Exception:  # noqa: BLE001 - a file its reader cannot parse is not ours
        ours = False
    if not ours:
        raise ConfigError([f"{option} {path} exists and was not written by `cohortsim {command}`; "
                           "choose another file or pass --force to replace it"])


def in_marked_folder(path: Path) -> bool:
    """``is_ours`` for a derived file (a GIF, a page) whose content cannot say who wrote it:
    ours when it sits in a folder cohortsim wrote (run, compare, calibrate)."""
    return (Path(path).parent / MARK).is_file()


def starts_with(text: str | bytes) -> Callable[[Path], bool]:
    """``is_ours`` for a text file whose writer begins it with ``text``."""
    def check(path: Path) -> bool:
        if isinstance(text, bytes):
            with open(path, "rb") as fh:
                return fh.read(len(text)) == text
        with open(path, encoding="utf-8", errors="replace") as fh:
            return fh.read(len(text)) == text
    return check


@contextmanager
def locked(folder: Path, option: str = "--out") -> Iterator[None]:
    """Hold ``folder``'s lock for the block: a second cohortsim writing the same folder is
    refused at once (ConfigError) instead of doing all the work twice. The lock is the
    kernel's (``flock``), so a killed process never leaves a stale one."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with _flock(folder / ".cohortsim.lock", f"{option} {folder}: another cohortsim command is writing "
                "there; wait for it to finish, or choose another folder"):
        yield


@contextmanager
def locked_file(path: Path, option: str = "--out") -> Iterator[None]:
    """``locked`` for one output file (a sweep's rows): the lock sits beside it, hidden."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _flock(path.with_name(f".{path.name}.lock"), f"{option} {path}: another cohortsim command is "
                "writing it; wait for it to finish, or choose another file"):
        yield


@contextmanager
def _flock(lock: Path, busy: str) -> Iterator[None]:
    import fcntl

    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError([busy]) from None
        yield
    finally:
        os.close(fd)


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
