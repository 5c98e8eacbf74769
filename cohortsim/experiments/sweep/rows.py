"""The sweep's row file: CSV appended one complete line at a time, resumable after a kill.

Each row is written with a single ``write`` of a whole line, then flushed and fsynced, so a kill
can at worst leave one partial last line. ``RowFile.open`` drops such a line, checks that the
header is this sweep's, and reports which (point, scheduler, seed) keys are already done, each
with the ``run_key`` (a hash of everything that determined the run) it was computed from.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict

from cohortsim.config import bounded
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.metrics.catalogue import sweep_metrics

KEY_COLUMNS = ("point", "scheduler", "seed")


class SweepRow(BaseModel):
    """One row of a sweep's rows file: the run's key, the parameter values of its point (by
    dotted path) and the summary's metrics flattened (``host.metric``, ``host.pipeline.metric``,
    ``device.metric``, ``network.metric``; see ``cohortsim metrics``)."""

    model_config = ConfigDict(extra="allow")

    point: int
    scheduler: str
    seed: int
    run_key: str
    cohortsim_version: str
    sim_time_s: float
    stages_executed: int
    __pydantic_extra__: dict[str, float | int | bool | str]


def flatten(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary's metrics as flat ``host.metric`` / ``host.pipeline.metric`` / ``device.metric``."""
    row: dict[str, Any] = {"sim_time_s": summary["sim_time_s"], "stages_executed": summary["stages_executed"]}
    for host, h in summary["hosts"].items():
        for k in sweep_metrics("host"):
            row[f"{host}.{k}"] = h[k]
        for name, p in h["pipelines"].items():
            for k in sweep_metrics("pipeline"):
                row[f"{host}.{name}.{k}"] = p[k]
    for dev, d in summary["devices"].items():
        for k in sweep_metrics("device"):
            row[f"{dev}.{k}"] = d[k]
    for k in sweep_metrics("network"):
        row[f"network.{k}"] = summary["network"][k]
    return row


RUN_COLUMNS = ("sim_time_s", "stages_executed")
"""The first metric columns of every rows file: the parameters sit between the version and these."""


def parameter_columns(header: list[str]) -> list[str]:
    """The swept parameters of a rows file, from its header (in the order of the sweep file)."""
    start = header.index("cohortsim_version") + 1 if "cohortsim_version" in header else len(KEY_COLUMNS)
    end = header.index(RUN_COLUMNS[0]) if RUN_COLUMNS[0] in header else len(header)
    return header[start:end]


def metric_columns(scenario: Any) -> list[str]:
    """Metric column names for a scenario's hosts, pipelines and devices (the fixed header)."""
    cols = list(RUN_COLUMNS)
    for m in scenario.fleet:
        if m.pipelines:
            cols += [f"{m.id}.{k}" for k in sweep_metrics("host")]
            for p in m.pipelines:
                cols += [f"{m.id}.{p.name}.{k}" for k in sweep_metrics("pipeline")]
    for m in scenario.fleet:
        cols += [f"{m.id}.{k}" for k in sweep_metrics("device")]
    cols += [f"network.{k}" for k in sweep_metrics("network")]
    return cols


Key = tuple[int, str, int]
"""(point, scheduler, seed): where a row sits in the sweep's plan."""


class RowFile:
    """Append-only CSV of sweep rows with a fixed header."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.path = path
        self.columns = columns
        self.done: dict[Key, str] = {}
        """Each finished row's key and the run_key it was computed from."""

    def open(self) -> RowFile:
        """Create the file, or resume it: drop a torn last line and collect finished keys. A file
        that is not this sweep's rows file (another header, or empty) is refused, not replaced."""
        header = ",".join(self.columns) + "\n"
        if not self.path.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
            atomic.write_text(self.path, header)
            return self
        text = bounded.read_text(self.path, limit=1 << 40)  # a regular file; rows grow large
        lines = text.splitlines(keepends=True)
        if not lines or lines[0] != header:
            raise ConfigError([f"{self.path}: not this sweep's rows file (its header differs"
                               f"{'; it is empty' if not lines else ''}); use another --out, or "
                               "move it away to start afresh"])
        good = [lines[0]]
        key_at = self.columns.index("run_key")
        for n, line in enumerate(lines[1:], start=2):
            if not line.endswith("\n"):
                break  # torn by a kill mid-write
            fields = next(csv.reader([line]))
            if len(fields) != len(self.columns):
                break
            try:
                key = (int(fields[0]), fields[1], int(fields[2]))
            except ValueError:
                raise ConfigError([f"{self.path}: line {n}: point and seed must be whole numbers (got "
                                   f"{fields[0][:20]!r}, {fields[2][:20]!r}); the file was edited"]) from None
            good.append(line)
            self.done[key] = fields[key_at]
        if len(good) != len(lines):
            atomic.write_text(self.path, "".join(good))
        return self

    def drop(self, keys: set[Key]) -> None:
        """Remove the rows of ``keys`` (stale: their inputs changed), in one atomic rewrite."""
        lines = self.path.read_text(encoding="utf-8").splitlines(keepends=True)
        kept = [lines[0]] + [ln for ln in lines[1:] if _key(ln) not in keys]
        atomic.write_text(self.path, "".join(kept))
        for k in keys:
            self.done.pop(k, None)

    def append(self, row: dict[str, Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_cell(row.get(c, "")) for c in self.columns])
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(buf.getvalue())
            fh.flush()
            os.fsync(fh.fileno())
        self.done[(int(row["point"]), str(row["scheduler"]), int(row["seed"]))] = str(row["run_key"])


def _key(line: str) -> Key:
    fields = next(csv.reader([line]))
    return int(fields[0]), fields[1], int(fields[2])


def _cell(v: Any) -> Any:
    if isinstance(v, float):
        return repr(v)  # shortest exact round-trip text: rows compare equal across backends
    return v


def read_rows(path: Path) -> list[dict[str, str]]:
    """All complete rows of a rows file."""
    with path.open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))
