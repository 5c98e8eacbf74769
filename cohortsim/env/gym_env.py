"""``FleetEnv``: centralised control of the fleet as a single-agent Gymnasium environment.

One step is one stage auction. The action carries a bid for each of a fixed number of slots (one
per device of the scenario, in fleet order; bids of unavailable slots are ignored). By default
(``actions="unit"``) the bids are in [-1, 1], mapped onto the protocol's [0, 400], followed by
one ``keep`` entry: above 0 the stage's host runs it itself. ``actions="bids"`` takes the raw
[0, 400] bids and no ``keep``. See ``cohortsim.env.spaces``.

The observation is the critic's masked global state s_CT followed by the availability mask; the
mask is also in ``info["available"]``. It has finite bounds and is clipped into them
(``state_bounds``); ``observations="normalised"`` maps it onto [-1, 1]. The reward is the team
reward. Episodes end by truncation at the scenario's horizon. Infos are numbers: ``available``,
``up`` and ``lives`` per slot, ``stage``, ``host`` and ``pipeline`` as indices (-1 at the end),
``time_s``, and ``reward_<term>``. The env pickles and copies at any time, as
``FleetParallelEnv`` does (by replaying its episode). Registered as ``cohortsim/Fleet-v0``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.env import render as rendering
from cohortsim.env.core import STAGE_NAMES, FleetSimulation, PicklesByReplay
from cohortsim.env.spaces import (
    ActionMap,
    ActionMode,
    ObservationBounds,
    ObservationMap,
    ObservationMode,
)
from cohortsim.protocol.auction import winner_index
from cohortsim.rl.reward import RewardWeights
from cohortsim.rl.spec import C_DIM, LOCAL_DIM, ROBOT_TYPES, state_dim


def state_bounds(bounds: ObservationBounds, slots: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of [s_CT, mask] over ``slots``, from an agent's bounds: each slot holds r and n,
    the robot type and the availability bit, then the stage context once, then the mask."""
    lo, hi = bounds.low, bounds.high
    per_slot_lo = np.concatenate([lo[:LOCAL_DIM], np.zeros(len(ROBOT_TYPES) + 1, np.float32)])
    per_slot_hi = np.concatenate([hi[:LOCAL_DIM], np.ones(len(ROBOT_TYPES) + 1, np.float32)])
    ctx = slice(LOCAL_DIM, LOCAL_DIM + C_DIM)
    low = np.concatenate([np.tile(per_slot_lo, slots), lo[ctx], np.zeros(slots, np.float32)])
    high = np.concatenate([np.tile(per_slot_hi, slots), hi[ctx], np.ones(slots, np.float32)])
    return low.astype(np.float32), high.astype(np.float32)


class FleetEnv(PicklesByReplay, gym.Env):
    """Gymnasium interface: centralised bids for every auction."""

    metadata = {"render_modes": list(rendering.RENDER_MODES), "render_fps": rendering.RENDER_FPS}

    def __init__(self, scenario: str | Scenario | None = None, duration_s: float | None = None,
                 reward_weights: RewardWeights | None = None, render_mode: str | None = None,
                 actions: ActionMode = "unit", observations: ObservationMode = "raw") -> None:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if duration_s is not None:
            sc = with_changes(sc, {"duration_s": float(duration_s)})
        self.scenario = sc
        self.weights = reward_weights
        self.render_mode = rendering.check_render_mode(render_mode)
        probe = FleetSimulation(sc, 0, reward_weights)
        self.device_ids = [d.id for d in probe.devices]
        self.stage_names, self.pipeline_names = STAGE_NAMES, probe.pipeline_names
        self.reward_term_names = probe.reward.term_names()
        self.slots = len(self.device_ids)
        self._sdim = state_dim(self.slots)
        low, high = state_bounds(ObservationBounds.of(probe.world), self.slots)
        self.obs_map = ObservationMap(ObservationBounds(low, high), observations)
        self.observation_space = self.obs_map.space
        self.act_map = ActionMap(actions, count=self.slots)
        self.action_space = self.act_map.space
        self.sim: FleetSimulation | None = None
        self._last: rendering.LastAuction | None = None

    def _observation(self, terms: dict[str, float]) -> tuple[np.ndarray, dict[str, Any]]:
        sim = self.sim
        out = np.zeros(self._sdim + self.slots, dtype=np.float32)
        d = sim.decision
        mask = np.zeros(self.slots, dtype=bool)
        if d is not None:
            obs, m = sim.observe(d)
            out[: self._sdim] = sim.state(obs, m)
            mask[:] = m
            out[self._sdim:] = mask
        out = self.obs_map(out)
        info = {"available": mask, "up": np.array(sim.up, dtype=bool),
                "lives": np.array(sim.lives, dtype=np.int64), **sim.context_info(),
                **{f"reward_{k}": float(v) for k, v in terms.items()}}
        return out, info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self.sim = FleetSimulation(self.scenario, episode_seed, self.weights)
        self.sim.next_decision()
        self._last = None
        return self._observation(dict.fromkeys(self.reward_term_names, 0.0))

    def step(self, action: np.ndarray):
        if self.sim is None or self.sim.decision is None:
            raise RuntimeError("step() called on a finished episode; call reset()")
        if np.shape(action) != self.action_space.shape:  # a longer vector would be read silently
            raise ValueError(f"action: shape {np.shape(action)}, but the action space's is {self.action_space.shape}")
        sim = self.sim
        d = sim.decision
        bids = self.act_map.bids(action)
        offered = [float(bids[i]) for i in sim.bidder_slots(d)]
        host = sim.host_bidder(d)
        kept = host is not None and self.act_map.keep(action)
        winner = host if kept else winner_index(offered)
        if self.render_mode is not None:
            self._last = rendering.LastAuction.of(d, self.device_ids, offered, winner, kept)
        sim.resolve(winner)
        sim.next_decision()
        reward, terms = sim.reward.take()
        obs, info = self._observation(terms)
        return obs, float(reward), False, sim.decision is None, info

    def render(self) -> str | np.ndarray | None:
        """The last auction as text (``"ansi"``) or the fleet map as an image (``"rgb_array"``)."""
        return rendering.render(self.render_mode, self._last, self.sim)
