"""Progress of a long command: a bar with an ETA on a terminal, a plain line every few seconds
elsewhere (CI logs), and nothing at all with ``--json`` or ``--quiet``."""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO


def _clock(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    m, s = divmod(seconds, 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m{s:02d}s" if h else f"{m}m{s:02d}s" if m else f"{s}s"


class RunProgress:
    """``with RunProgress("compare", total) as p: ... p.update(done)``.

    On a terminal this is a rich bar (done/total, elapsed, ETA). Otherwise one line such as
    ``compare: 3/12 runs (25 %), 40s elapsed, ETA 2m00s`` at most every ``every_s`` seconds,
    and a last line when the count reaches the total.
    """

    def __init__(self, label: str, total: int, *, unit: str = "runs", enabled: bool = True,
                 stream: TextIO | None = None, every_s: float = 5.0) -> None:
        self.label, self.total, self.unit = label, total, unit
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.every_s = every_s
        self._bar = None
        self._task = None
        self._t0 = time.monotonic()
        self._last = -float("inf")
        self._start_done: int | None = None

    def __enter__(self) -> RunProgress:
        if self.enabled and self.stream.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(TextColumn(f"[bold]{self.label}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn(self.unit), TimeElapsedColumn(), TextColumn("ETA"),
                                 TimeRemainingColumn(), console=Console(file=self.stream), transient=True)
            self._bar.start()
            self._task = self._bar.add_task(self.label, total=self.total)
        return self

    def note(self, text: str) -> None:
        """A line of its own (``notice: ...``), above the bar on a terminal; shown even when the
        bar is not (``--json`` keeps stdout clean, and this goes to stderr)."""
        if self._bar is not None:
            self._bar.console.print(f"notice: {text}", markup=False, highlight=False)
        else:
            print(f"notice: {text}", file=self.stream, flush=True)

    def update(self, done: int, note: str = "") -> None:
        """``done`` of ``total`` finished (``note``: more to say on a plain line). The first call
        gives the runs finished before this command started (a resume), which do not count
        towards the rate behind the ETA."""
        if self._start_done is None:
            self._start_done = done
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(self._task, completed=done, total=self.total)
            return
        now = time.monotonic()
        if now - self._last < self.every_s and done < self.total:
            return
        self._last = now
        elapsed = now - self._t0
        pct = 100.0 * done / self.total if self.total else 100.0
        line = f"{self.label}: {done}/{self.total} {self.unit} ({pct:.0f} %)"
        line += f", {note}" if note else ""
        line += f", {_clock(elapsed)} elapsed"
        rate_done = done - self._start_done
        if 0 < rate_done and done < self.total:
            line += f", ETA {_clock(elapsed / rate_done * (self.total - done))}"
        print(line, file=self.stream, flush=True)

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.stop()
