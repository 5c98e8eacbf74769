"""``FleetEnv``: centralised control of the fleet as a single-agent Gymnasium environment.

One step is one stage auction. The action is a bid vector over a fixed number of slots (one
per device of the scenario, in fleet order; bids of unavailable slots are ignored). The
observation is the critic's masked global state s_CT followed by the availability mask; the
mask is also in ``info["available"]``. The reward is the team reward. Episodes end by
truncation at the scenario's horizon. Registered as ``cohortsim/Fleet-v0``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.env.core import FleetSimulation
from cohortsim.protocol.auction import BID_MAX, BID_MIN, winner_index
from cohortsim.rl.reward import RewardWeights
from cohortsim.rl.spec import state_dim


class FleetEnv(gym.Env):
    """Gymnasium interface: centralised bids for every auction."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Scenario | None = None, duration_s: float | None = None,
                 reward_weights: RewardWeights | None = None) -> None:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if duration_s is not None:
            sc = with_changes(sc, {"duration_s": float(duration_s)})
        self.scenario = sc
        self.weights = reward_weights
        self.slots = len(sc.fleet)
        self._sdim = state_dim(self.slots)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self._sdim + self.slots,),
                                            dtype=np.float32)
        self.action_space = spaces.Box(BID_MIN, BID_MAX, shape=(self.slots,), dtype=np.float32)
        self.sim: FleetSimulation | None = None

    def _observation(self) -> tuple[np.ndarray, dict[str, Any]]:
        out = np.zeros(self._sdim + self.slots, dtype=np.float32)
        d = self.sim.decision
        if d is None:
            return out, {"available": np.zeros(self.slots, dtype=bool)}
        obs, mask = self.sim.observe(d)
        out[: self._sdim] = self.sim.state(obs, mask)
        out[self._sdim:] = mask
        return out, {"available": np.array(mask, dtype=bool), "stage": d.request.stage,
                     "host": d.request.host.id, "time_s": d.request.now}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self.sim = FleetSimulation(self.scenario, episode_seed, self.weights)
        self.sim.next_decision()
        return self._observation()

    def step(self, action: np.ndarray):
        if self.sim is None or self.sim.decision is None:
            raise RuntimeError("step() called on a finished episode; call reset()")
        d = self.sim.decision
        bids = np.asarray(action, dtype=np.float64).reshape(-1)
        slots = self.sim.bidder_slots(d)
        self.sim.resolve(winner_index([bids[i] for i in slots]))
        self.sim.next_decision()
        reward, terms = self.sim.reward.take()
        obs, info = self._observation()
        info["reward_terms"] = terms
        return obs, float(reward), False, self.sim.decision is None, info
