"""Shared colours and labels so every figure reads the same way."""

from __future__ import annotations

SCHEDULER_COLORS = {"local": "#4d9221", "auction": "#2166ac", "ga": "#b2182b", "rl": "#e08214"}
FALLBACK = ["#762a83", "#1b7837", "#8c510a", "#01665e", "#c51b7d"]
SCHEDULER_LABELS = {"local": "Baseline (local)", "auction": "Auction", "ga": "GA", "rl": "RL (COHORT)"}

def color(name: str, i: int = 0) -> str:
    return SCHEDULER_COLORS.get(name, FALLBACK[i % len(FALLBACK)])


def label(name: str) -> str:
    return SCHEDULER_LABELS.get(name, name)
