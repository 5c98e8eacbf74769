"""The observation spec: the paper's o_t^i plus a robot-type signal, and the critic's s_CT.

o_t^i = [r, n, c] (``OBS_FIELDS``) followed by a one-hot of the bidder's profile family
(``ROBOT_TYPES``; anything else is "other"). A policy trained with a clock (a what-if, not the
paper's observation: ``TrainSettings.clock_period_s``) also sees the phase of the run's clock
in that period, as ``CLOCK_FIELDS`` = [sin, cos] of 2 pi t / period, after the one-hot. The centralized state s_CT (paper section IV-B)
holds, for a fixed number of slots, each device's [r, n, robot type] times its availability bit,
the bit itself, and once the shared stage context c_t. Absent devices are zero-filled.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cohortsim.protocol.observation import (
    C_FIELDS,
    N_FIELDS,
    OBS_DIM,
    OBS_FIELDS,
    R_FIELDS,
    BidderView,
)

ROBOT_TYPES = ("husky", "jackal", "spot", "linux-laptop", "other")
AGENT_FIELDS: tuple[str, ...] = OBS_FIELDS + tuple(f"type_{t}" for t in ROBOT_TYPES)
AGENT_DIM = len(AGENT_FIELDS)
CLOCK_FIELDS = ("clock_sin", "clock_cos")
LOCAL_DIM = len(R_FIELDS) + len(N_FIELDS)  # the per-device part of o (r and n)
C_DIM = len(C_FIELDS)
SLOT_DIM = LOCAL_DIM + len(ROBOT_TYPES) + 1  # + availability bit


def actor_fields(clock_period_s: float | None = None) -> tuple[str, ...]:
    """The actor's observation fields: the paper's, and the clock's with a clock period."""
    return AGENT_FIELDS + (CLOCK_FIELDS if clock_period_s is not None else ())


def clock_phase(t: float | np.ndarray, period_s: float) -> tuple[Any, Any]:
    """[sin, cos] of the clock's phase in the period (the clock fields' values)."""
    angle = 2.0 * np.pi * (np.asarray(t, dtype=np.float64) % period_s) / period_s
    return np.sin(angle), np.cos(angle)


def with_clock(obs: np.ndarray, time_s: np.ndarray, period_s: float | None) -> np.ndarray:
    """Decision rows of observations (rows, slots, AGENT_DIM) with the clock fields of each
    row's decision time appended to every slot; the rows as they are with no period."""
    if period_s is None:
        return obs
    sin, cos = clock_phase(time_s, period_s)
    clock = np.broadcast_to(np.stack([sin, cos], axis=-1)[:, None, :], (*obs.shape[:2], 2))
    return np.concatenate([obs, clock.astype(obs.dtype)], axis=-1)


def robot_type_index(profile_name: str) -> int:
    return ROBOT_TYPES.index(profile_name) if profile_name in ROBOT_TYPES else len(ROBOT_TYPES) - 1


def agent_vector(view: BidderView, out: np.ndarray | None = None) -> np.ndarray:
    """o_t^i with the robot-type one-hot appended (float32, raw units)."""
    v = np.zeros(AGENT_DIM, dtype=np.float32) if out is None else out
    view.vector(v[:OBS_DIM])
    v[OBS_DIM:] = 0.0
    v[OBS_DIM + robot_type_index(view.device.profile.name)] = 1.0
    return v


def state_dim(slots: int) -> int:
    return slots * SLOT_DIM + C_DIM


def global_state(agent_obs: Sequence[np.ndarray | None], mask: Sequence[bool],
                 out: np.ndarray | None = None) -> np.ndarray:
    """s_CT over len(agent_obs) slots: [o~_i * m_i, m_i] per slot, then c_t once."""
    n = len(agent_obs)
    s = np.zeros(state_dim(n), dtype=np.float32) if out is None else out
    s[:] = 0.0
    c = None
    for i, (o, m) in enumerate(zip(agent_obs, mask, strict=True)):
        if o is None:
            continue
        c = o[LOCAL_DIM:OBS_DIM]
        if m:
            base = i * SLOT_DIM
            s[base:base + LOCAL_DIM] = o[:LOCAL_DIM]
            s[base + LOCAL_DIM:base + SLOT_DIM - 1] = o[OBS_DIM:AGENT_DIM]  # not the clock
            s[base + SLOT_DIM - 1] = 1.0
    if c is not None:
        s[n * SLOT_DIM:] = c
    return s
