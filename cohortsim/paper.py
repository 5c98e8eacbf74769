"""The COHORT paper's published numbers: the one place the code, the benchmarks, the figures
and the tests read them from. Nothing here is calibrated or fitted; these are the paper's own
figures, used for side-by-side tables and for diamonds on the paper scenario's plots."""

from __future__ import annotations

from typing import NamedTuple

SUCCESS_PCT: dict[str, dict[str, float]] = {
    "local": {"husky": 21.21, "jackal": 11.6, "spot": 10.3},
    "auction": {"husky": 30.1, "jackal": 17.9, "spot": 22.0},
    "ga": {"husky": 22.1, "jackal": 19.9, "spot": 16.2},
    "rl": {"husky": 54.0, "jackal": 41.5, "spot": 33.2},
}
"""Success rate per scheduler and host on the 3-robot mission, % (Fig. 8)."""


OFFLOAD_PCT: dict[str, dict[str, float]] = {
    "rl": {"husky": 14.2, "jackal": 55.7, "spot": 67.6},
}
"""Share of each host's stages run on another device on the 3-robot mission, % (Fig. 7; the
paper gives it for its RL scheduler only)."""


class ResourceRow(NamedTuple):
    """One row of Table I: a host's resource use over the 70-minute mission."""

    cpu_pct: float
    gpu_pct: float
    energy_wh: float
    soc_drop_pct: float


TABLE1: dict[tuple[str, str], ResourceRow] = {
    ("husky", "local"): ResourceRow(15.94, 22.84, 144.30, 25.00),
    ("husky", "ga"): ResourceRow(10.94, 33.73, 147.80, 27.00),
    ("husky", "auction"): ResourceRow(18.36, 28.60, 166.22, 26.30),
    ("husky", "rl"): ResourceRow(23.80, 46.20, 175.70, 20.50),
    ("jackal", "local"): ResourceRow(23.54, 50.56, 34.89, 27.43),
    ("jackal", "ga"): ResourceRow(27.67, 55.20, 27.28, 25.60),
    ("jackal", "auction"): ResourceRow(28.65, 48.20, 30.55, 25.10),
    ("jackal", "rl"): ResourceRow(25.38, 62.62, 31.85, 21.74),
    ("spot", "local"): ResourceRow(33.00, 45.00, 216.00, 67.00),
    ("spot", "ga"): ResourceRow(46.80, 47.67, 232.10, 64.80),
    ("spot", "auction"): ResourceRow(34.60, 43.82, 210.60, 68.70),
    ("spot", "rl"): ResourceRow(35.00, 58.00, 198.00, 62.00),
}
"""Table I: per (host, scheduler), CPU %, GPU %, compute energy Wh and SoC drop %."""

TABLE2_RL_SUCCESS_PCT: dict[str, dict[str, float]] = {
    "paper-3robots": {"husky": 54.0, "jackal": 41.5, "spot": 33.2},
    "paper-4devices": {"husky": 58.32, "jackal": 45.46, "spot": 39.40},
    "paper-spot-offline": {"husky": 50.30, "jackal": 41.08},
    "paper-yolo-stress": {"husky": 49.1, "jackal": 39.8, "spot": 31.08},
}
"""Table II: the RL scheduler's success per scenario and host, %."""
