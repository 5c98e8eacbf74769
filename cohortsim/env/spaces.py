"""What the environments observe and accept: the agent's fields, their bounds, the action maps.

**Observation.** An agent sees ``OBS_FIELDS``: the paper's o_t^i and the robot-type one-hot
(``cohortsim.rl.spec.AGENT_FIELDS``), then two bits the protocol leaves implicit: ``available``
(the device is in this auction's mask; its action is ignored otherwise) and ``is_host`` (the
stage is this device's own). A device that is down or absent sees zeros.

**Bounds.** Every field has a finite bound, derived from the scenario when the env is built
(``ObservationBounds.of``) and listed in ``describe()``: SoC and utilisations in [0, 1]; power in
[0, the fleet's largest peak]; temperature from 0 °C to the hottest steady state at peak
power; queue up to every pipeline's frames in flight at once; RSSI in [-200, 30]
dBm (-200 is a down link); RTT in [0, 1e4] ms (1e4 is unreachable); the stage's slack within
plus or minus the longest budget; the tensor up to the largest input of the workload; the battery
horizon up to a week. Observations are clipped into their bounds, so the Box spaces hold. With
``observations="normalised"`` each field is mapped linearly onto [-1, 1]. A device that is
down or absent sees the zero observation (in normalised mode, its image: ``available`` is -1).

**Action.** ``actions="unit"`` (the default) takes two numbers in [-1, 1] per agent: the bid
``u``, mapped to the protocol's bid ``200 (u + 1)`` in [0, 400] (the same map as the shipped
actor's), and ``keep``: when the host's agent sets ``keep > 0`` the host runs the stage itself,
whatever the others bid. That is the explicit way to defer a stage to its host; without it, the
host wins only by bidding the bottom of the range, or when everyone else bids the top.
``actions="bids"`` takes the raw protocol bid in [0, 400], one number, as the paper does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from gymnasium import spaces

from cohortsim.kernel.world import World
from cohortsim.protocol.auction import BID_MAX, BID_MIN, BID_SCALE
from cohortsim.protocol.observation import STAGES
from cohortsim.rl.spec import AGENT_FIELDS, ROBOT_TYPES

ActionMode = Literal["unit", "bids"]
ObservationMode = Literal["raw", "normalised"]
ACTION_MODES: tuple[str, ...] = ("unit", "bids")
OBSERVATION_MODES: tuple[str, ...] = ("raw", "normalised")

OBS_FIELDS: tuple[str, ...] = AGENT_FIELDS + ("available", "is_host")
"""Names of an agent's observation entries, in order."""
OBS_DIM = len(OBS_FIELDS)

HORIZON_CAP_S = 604_800.0  # the observation's battery horizon is capped at a week
RSSI_RANGE_DBM = (-200.0, 30.0)  # -200 dBm is the kernel's down link
RTT_MAX_MS = 1e4  # the observation's RTT when the input is unreachable


def check_mode(name: str, value: str, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``; a ValueError naming the argument otherwise."""
    if value not in allowed:
        raise ValueError(f"{name}={value!r}: expected one of {', '.join(map(repr, allowed))}")
    return value


@dataclass(frozen=True)
class ObservationBounds:
    """Finite per-field bounds of an agent observation, for one scenario."""

    low: np.ndarray
    high: np.ndarray

    @classmethod
    def of(cls, world: World) -> ObservationBounds:
        """Bounds that every observation of ``world``'s scenario falls in (see the module doc)."""
        devs = world.devices
        peak_w = max(d.max_power_w for d in devs)
        thermal = [d.profile.thermal for d in devs]
        ambient = [t.ambient_c for t in thermal]
        hottest = max(t.ambient_c + t.r_th_k_per_w * d.max_power_w for t, d in zip(thermal, devs, strict=True))
        in_flight = sum(s.max_in_flight for s in world.sources)
        budget_ms = 1000.0 * max(s.budget_s for s in world.sources)
        tensor = float(max(max(s.input_bytes) for s in world.sources))
        per_field = {
            "battery_horizon_s": (0.0, HORIZON_CAP_S), "soc": (0.0, 1.0), "power_w": (0.0, peak_w),
            "temp_c": (min(ambient), hottest), "cpu": (0.0, 1.0), "gpu": (0.0, 1.0),
            "ram": (0.0, 1.0), "queue": (0.0, float(in_flight)), "rssi_dbm": RSSI_RANGE_DBM,
            "rtt_ms": (0.0, RTT_MAX_MS), "deadline_ms": (-budget_ms, budget_ms),
            "tensor_bytes": (0.0, tensor),
        }
        onehots = {f"stage_{s}" for s in STAGES} | {f"type_{t}" for t in ROBOT_TYPES} | {"available", "is_host"}
        low = np.array([0.0 if f in onehots else per_field[f][0] for f in OBS_FIELDS], np.float32)
        high = np.array([1.0 if f in onehots else per_field[f][1] for f in OBS_FIELDS], np.float32)
        low = np.minimum(low, 0.0)  # a device that is down sees zeros: they must be in the space
        high = np.maximum(high, low + 1.0)  # a degenerate range (one pipeline, one tensor) still spans
        return cls(low, high)

    def describe(self) -> dict[str, tuple[float, float]]:
        """``{field: (low, high)}`` in raw units."""
        return {f: (float(lo), float(hi)) for f, lo, hi in zip(OBS_FIELDS, self.low, self.high, strict=True)}


class ObservationMap:
    """Clips raw observations into their bounds and, in normalised mode, maps them onto [-1, 1]
    (an agent's observation, or any vector with bounds of its own: the Gym env's state)."""

    def __init__(self, bounds: ObservationBounds, mode: ObservationMode) -> None:
        self.bounds, self.mode = bounds, check_mode("observations", mode, OBSERVATION_MODES)
        self._mid = (bounds.high + bounds.low) / 2
        self._half = (bounds.high - bounds.low) / 2
        if mode == "normalised":
            self.space = spaces.Box(-1.0, 1.0, shape=bounds.low.shape, dtype=np.float32)
        else:
            self.space = spaces.Box(bounds.low, bounds.high, dtype=np.float32)

    def __call__(self, raw: np.ndarray) -> np.ndarray:
        """Observations as the space holds them: one, or one per row (``raw`` is modified in
        place and returned)."""
        # the ufuncs, not np.clip: this runs every step, and np.clip's wrapper costs more than both
        np.minimum(raw, self.bounds.high, out=raw)
        np.maximum(raw, self.bounds.low, out=raw)
        if self.mode == "normalised":
            raw -= self._mid
            raw /= self._half
            np.minimum(raw, 1.0, out=raw)  # float32 rounding at the ends
            np.maximum(raw, -1.0, out=raw)
        return raw


class ActionMap:
    """Turns an agent's action into (protocol bid, keep the stage on its host)."""

    def __init__(self, mode: ActionMode, count: int = 1) -> None:
        """``count`` is the number of bidders one action vector carries (the Gym env's slots)."""
        self.mode = check_mode("actions", mode, ACTION_MODES)
        if mode == "unit":
            self.space = spaces.Box(-1.0, 1.0, shape=(count + 1,), dtype=np.float32)
        else:
            self.space = spaces.Box(BID_MIN, BID_MAX, shape=(count,), dtype=np.float32)

    def bids(self, action: np.ndarray) -> np.ndarray:
        """The protocol bids of an action vector, clipped to [0, 400] (float64)."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if self.mode == "unit":
            return np.clip(BID_SCALE * (a[:-1] + 1.0), BID_MIN, BID_MAX)
        return np.clip(a, BID_MIN, BID_MAX)

    def bid(self, action: np.ndarray) -> float:
        """The protocol bid of a one-bidder action; ``bids(action)[0]`` without the array work
        (this runs for every bidder of every step)."""
        x = float(action[0])
        if self.mode == "unit":
            x = BID_SCALE * (x + 1.0)
        return BID_MIN if x < BID_MIN else BID_MAX if x > BID_MAX else x

    def keep(self, action: np.ndarray) -> bool:
        """Whether the action asks the host to keep the stage (unit mode: its last entry > 0)."""
        return self.mode == "unit" and float(np.asarray(action).reshape(-1)[-1]) > 0.0
