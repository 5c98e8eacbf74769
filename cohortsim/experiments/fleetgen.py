"""Synthetic fleets for what-ifs and the scaling benchmark.

``generate_fleet(robots=N, ...)`` mixes the bundled robot profiles (husky, jackal, spot, in
turn) as hosts running the paper's CLIP and SAM pipelines, adds executor-only laptops, places
everyone uniformly in the area and gives robots random-waypoint mobility within their profile's
top speed. Radio is ad hoc with auctions limited to the nearest radio neighbours
(``max_bidders``) and one Wi-Fi channel per ten devices (frequency reuse).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

ROBOTS = ("husky", "jackal", "spot")
SPEEDS = {"husky": (0.5, 1.0), "jackal": (0.5, 2.0), "spot": (0.5, 1.6)}
PIPELINES = [
    {"name": "clip", "stages": ["clip_text", "clip_vision", "clip_classify"], "fps": 4.0, "latency_budget_s": 1.8},
    {"name": "sam", "stages": ["sam_detector", "sam_encoder", "sam_decoder"], "fps": 2.0, "latency_budget_s": 1.8},
]


def default_area(devices: int) -> tuple[float, float]:
    """A square keeping density near one device per 25 m x 25 m (about ten in radio range)."""
    side = 25.0 * math.sqrt(max(devices, 1))
    return side, side


def generate_fleet(robots: int, *, executors: int | None = None, area: tuple[float, float] | None = None,
                   seed: int = 0, duration_s: float = 1800.0, max_bidders: int = 6) -> dict[str, Any]:
    """A scenario mapping (validate it with ``validate_scenario``)."""
    if robots < 1:
        raise ValueError("robots must be >= 1")
    executors = robots // 10 if executors is None else executors
    if executors < 0:
        raise ValueError("executors must be >= 0")
    n = robots + executors
    w, h = area or default_area(n)
    if not (w > 0 and h > 0):
        raise ValueError("area must be positive")
    rng = np.random.default_rng(seed)
    fleet = []
    for i in range(robots):
        kind = ROBOTS[i % len(ROBOTS)]
        lo, hi = SPEEDS[kind]
        fleet.append({
            "id": f"{kind}-{i:03d}", "profile": kind, "role": "host",
            "position_m": [round(float(rng.uniform(0, w)), 2), round(float(rng.uniform(0, h)), 2)],
            "mobility": {"kind": "random_waypoint", "speed_min_mps": lo, "speed_max_mps": hi, "pause_s": 30.0},
            "pipelines": PIPELINES,
        })
    for j in range(executors):
        fleet.append({"id": f"laptop-{j:03d}", "profile": "linux-laptop", "role": "executor",
                      "position_m": [round(float(rng.uniform(0, w)), 2), round(float(rng.uniform(0, h)), 2)]})
    return {
        "name": f"fleet-{robots}",
        "description": f"Synthetic fleet: {robots} robots (husky/jackal/spot) + {executors} laptops, seed {seed}.",
        "duration_s": duration_s, "seed": seed, "telemetry_interval_s": 10.0, "timeline_bin_s": 60.0,
        "area": {"width_m": round(w, 2), "height_m": round(h, 2)},
        "network": {"topology": "ad_hoc", "max_bidders": max_bidders, "channels": max(1, math.ceil(n / 10))},
        "fleet": fleet,
    }
