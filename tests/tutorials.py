"""Run a tutorial page (docs/tutorials/*.md) as a student would, block by block.

- a block with ``file=NAME`` (```python file=my.py```, ```yaml file=s.yaml```) writes itself
  to NAME in the work folder (``append`` adds to it);
- ```python``` runs the block in that folder, in one namespace per page, and must not raise;
- ```sh``` runs each line with bash; it must exit 0, or the code in a trailing ``# exit N``;
- any other block (```text```, ```yaml```) is shown, not run.
"""

from __future__ import annotations

import contextlib
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```\s*$", re.S | re.M)
EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")


@dataclass
class Block:
    lang: str
    args: list[str]
    code: str
    line: int


def blocks(page: Path) -> list[Block]:
    text = page.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        info = m.group(1).split()
        out.append(Block(info[0] if info else "", info[1:], m.group(2), text.count("\n", 0, m.start()) + 1))
    return out


def run_page(page: Path, work: Path) -> None:
    """Run every block of ``page`` in ``work``; an AssertionError names the page and line."""
    bin_dir = str(Path(sys.executable).parent)
    env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ.get("PATH", ""), NO_COLOR="1",
               COLUMNS="200", MPLBACKEND="Agg")
    namespace: dict = {"__name__": "__tutorial__"}
    written: set[str] = set()  # modules the page wrote: imported afresh by each python block
    for b in blocks(page):
        where = f"{page.name}:{b.line}"
        if any(a.startswith("file=") for a in b.args):
            name = next(a for a in b.args if a.startswith("file="))[5:]
            target = work / name
            target.parent.mkdir(parents=True, exist_ok=True)
            mode = "a" if "append" in b.args else "w"
            with target.open(mode, encoding="utf-8") as fh:
                fh.write(("\n\n" if mode == "a" else "") + b.code)
            if target.suffix == ".py":
                written.add(target.stem)
        elif b.lang == "python":
            old = Path.cwd()
            for name in written:
                sys.modules.pop(name, None)
            sys.path.insert(0, str(work))
            try:
                os.chdir(work)
                exec(compile(b.code, where, "exec"), namespace)  # noqa: S102 - the tutorial's own code
            except Exception as exc:
                raise AssertionError(f"{where}: the python block raised {type(exc).__name__}: {exc}") from exc
            finally:
                os.chdir(old)
                with contextlib.suppress(ValueError):
                    sys.path.remove(str(work))
        elif b.lang == "sh":
            for cmd in (c for c in b.code.splitlines() if c.strip() and not c.lstrip().startswith("#")):
                want = int(EXIT.search(cmd).group(1)) if EXIT.search(cmd) else 0
                done = subprocess.run(["bash", "-c", cmd], cwd=work, env=env, capture_output=True, text=True)
                if done.returncode != want:
                    raise AssertionError(f"{where}: `{cmd}` exited {done.returncode}, not {want}:\n"
                                         f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
