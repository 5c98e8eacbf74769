"""Shared colours and labels so every figure reads the same way."""

from __future__ import annotations

SCHEDULER_COLORS = {"local": "#4d9221", "auction": "#2166ac", "ga": "#b2182b", "rl": "#e08214"}
FALLBACK = ["#762a83", "#1b7837", "#8c510a", "#01665e", "#c51b7d"]
SCHEDULER_LABELS = {"local": "Baseline (local)", "auction": "Auction", "ga": "GA", "rl": "RL (COHORT)"}

PAPER_SUCCESS = {  # the COHORT paper, Fig. 8 (%, 3 hosts)
    "local": {"husky": 21.21, "jackal": 11.6, "spot": 10.3},
    "auction": {"husky": 30.1, "jackal": 17.9, "spot": 22.0},
    "ga": {"husky": 22.1, "jackal": 19.9, "spot": 16.2},
    "rl": {"husky": 54.0, "jackal": 41.5, "spot": 33.2},
}


def color(name: str, i: int = 0) -> str:
    return SCHEDULER_COLORS.get(name, FALLBACK[i % len(FALLBACK)])


def label(name: str) -> str:
    return SCHEDULER_LABELS.get(name, name)
