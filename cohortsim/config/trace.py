"""Mobility traces: the (t, x, y) samples a ``trace`` mobility follows, read from a CSV file or
from the odometry of a recording, and checked against the scenario."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from cohortsim.core.errors import ConfigError
from cohortsim.formats.read import read_recording

MAX_START_GAP_M = 0.5
"""How far a member's position_m may lie from where its trace starts."""


def _from_csv(path: Path, device: str) -> list[tuple[float, float, float]]:
    # csv's own advice for its files; UTF-8 whatever the locale (equal to the default here)
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        cols = reader.fieldnames or []
        missing = [c for c in ("t", "x_m", "y_m") if c not in cols]
        if missing:
            raise ConfigError([f"{path}: no column {', '.join(missing)} (a trace has t, x_m, y_m)"])
        out = []
        for k, row in enumerate(reader):
            if "device" in cols and row["device"] != device:
                continue
            try:
                out.append((float(row["t"]), float(row["x_m"]), float(row["y_m"])))
            except ValueError:
                raise ConfigError([f"{path} row {k + 2}: t, x_m and y_m must be numbers"]) from None
        return out


def read_trace(path: Path, device: str) -> list[tuple[float, float, float]]:
    """(t, x, y) samples of ``device``, in file order, as written (not yet shifted or checked)."""
    if path.is_file() and path.suffix == ".csv":
        return _from_csv(path, device)
    odom = read_recording(path).of("odom", device)
    t, x, y = odom["t"], odom["x_m"], odom["y_m"]
    return list(zip(t, x, y, strict=True))


def trace_problems(samples: list[tuple[float, float, float]], where: str, start: list[float],
                   width_m: float, height_m: float, max_speed_mps: float | None) -> list[str]:
    """What is wrong with a trace for this member: too short, time not increasing, outside the
    area, faster than the profile allows, or not starting at position_m."""
    if len(samples) < 2:
        return [f"{where}: the trace has {len(samples)} samples; at least 2 are needed"]
    for k, (t, x, y) in enumerate(samples):
        if not all(math.isfinite(v) for v in (t, x, y)):
            return [f"{where}: sample {k} is not finite ({t}, {x}, {y})"]
        if not (0 <= x <= width_m and 0 <= y <= height_m):
            return [f"{where}: sample {k} at t = {t:g} s, ({x:g}, {y:g}), is outside the area {width_m:g} x {height_m:g} m"]
        if k and t <= samples[k - 1][0]:
            return [f"{where}: time must increase: sample {k} at t = {t:g} s follows t = {samples[k - 1][0]:g} s"]
        if k and max_speed_mps is not None:
            (t0, x0, y0) = samples[k - 1]
            v = math.hypot(x - x0, y - y0) / (t - t0)
            if v > max_speed_mps + 1e-6:
                return [f"{where}: {v:.3g} m/s between t = {t0:g} and {t:g} s exceeds the profile's "
                        f"max_speed_mps {max_speed_mps:g}"]
    x0, y0 = samples[0][1], samples[0][2]
    if math.hypot(x0 - start[0], y0 - start[1]) > MAX_START_GAP_M:
        return [f"{where}: the trace starts at ({x0:g}, {y0:g}), not at position_m {start} (set position_m to it)"]
    return []
