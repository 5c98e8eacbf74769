"""Per-stage trace and telemetry sinks, streamed to CSV (nothing accumulates in memory)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import IO

TRACE_COLUMNS = ("frame_id", "host", "pipeline", "stage", "executor", "t_request", "t_start",
                 "t_end", "queue_wait_s", "service_s", "transfer_s", "deadline_met", "outcome",
                 "processor", "deserialize_s", "pre_s", "kernel_s", "post_s", "serialize_s")
"""One row per stage execution (outcome ``done``) or lost stage (outcome ``lost``, with an empty
``processor``). ``processor`` (gpu / cpu) and the phases came last, so older readers by
position still work.

The phases split ``service_s`` (from the executor taking the callback to its end): under the
callback model, deserialize the input and pre-process (CPU), the kernels (on ``processor``),
post-process and serialize the output (CPU); each is the time it took, slowed by whatever it
shared its processor with. The measured CPU phase before the kernels is split between
deserialize and pre-process in the proportion of their nominal costs (likewise after). Under
the stage model the whole service is ``kernel_s``. ``queue_wait_s`` is the executor wait."""


class CsvSink:
    """Append rows to a CSV file as they come; call ``close`` at the end."""

    def __init__(self, path: Path, columns: tuple[str, ...]) -> None:
        self._fh: IO[str] = path.open("w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._fh)
        self._writer.writerow(columns)

    def __call__(self, row: tuple) -> None:
        self._writer.writerow(row)

    def close(self) -> None:
        self._fh.close()


class ListSink:
    """Keep rows in memory (tests and the Python API's ``trace=True``)."""

    def __init__(self, columns: tuple[str, ...]) -> None:
        self.columns = columns
        self.rows: list[tuple] = []

    def __call__(self, row: tuple) -> None:
        self.rows.append(row)

    def records(self) -> list[dict]:
        return [dict(zip(self.columns, r, strict=True)) for r in self.rows]

    def close(self) -> None:
        pass
