"""``FleetParallelEnv``: the fleet as a PettingZoo ParallelEnv (one step = one stage auction).

Agents are devices. Each step every live agent bids in [0, 400] for the stage up for auction;
only the agents in the availability mask (``infos[agent]["available"]``) count, and the lowest
bid wins (ties to the host, as in the kernel). The simulation then runs to the next call for
bids. Rewards are the team reward (``cohortsim.rl.reward``). A device that fails or leaves is
terminated and leaves ``agents``; when it comes back it appears as a fresh agent
``<id>~<k>``. The scenario's horizon truncates everyone.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from cohortsim.config.loading import load_scenario
from cohortsim.config.scenario import Scenario
from cohortsim.env.core import FleetSimulation, zero_obs
from cohortsim.protocol.auction import BID_MAX, BID_MIN, winner_index
from cohortsim.rl.reward import RewardWeights
from cohortsim.rl.spec import AGENT_DIM, state_dim

MAX_LIVES = 16
"""Fresh agent ids reserved per device for rejoins (``possible_agents`` must be finite)."""


class FleetParallelEnv(ParallelEnv):
    """PettingZoo parallel interface to a cohortsim scenario."""

    metadata = {"name": "cohortsim_fleet_v0", "render_modes": []}

    def __init__(self, scenario: str | Scenario | None = None, *, duration_s: float | None = None,
                 reward_weights: RewardWeights | None = None, max_lives: int = MAX_LIVES) -> None:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if duration_s is not None:
            from cohortsim.config.loading import with_changes

            sc = with_changes(sc, {"duration_s": float(duration_s)})
        self.scenario = sc
        self.weights = reward_weights
        self.device_ids = [m.id for m in sc.fleet]
        self.possible_agents = [self._name(d, k) for d in self.device_ids for k in range(max_lives)]
        self.max_lives = max_lives
        self._obs_space = spaces.Box(-np.inf, np.inf, shape=(AGENT_DIM,), dtype=np.float32)
        self._act_spaces = {a: spaces.Box(BID_MIN, BID_MAX, shape=(1,), dtype=np.float32)
                            for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, shape=(state_dim(len(self.device_ids)),),
                                      dtype=np.float32)
        self._np_random: np.random.Generator | None = None
        self.sim: FleetSimulation | None = None
        self.agents: list[str] = []

    @staticmethod
    def _name(device_id: str, life: int) -> str:
        return device_id if life == 0 else f"{device_id}~{life}"

    # spaces: the same object on every call (PettingZoo seeds them per agent)
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[agent]

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        episode_seed = seed if seed is not None else int(self._np_random.integers(0, 2**31 - 1))
        self.sim = FleetSimulation(self.scenario, episode_seed, self.weights)
        self._lives = dict.fromkeys(self.device_ids, 0)
        self._agent_of: dict[int, str | None] = {}
        self._born: dict[int, int] = {}  # the device's failure count when its agent was born
        self.agents = []
        self._sync_agents()
        self._advance()
        obs, infos = self._outputs(list(self.agents))
        return obs, infos

    def step(self, actions: dict[str, Any]):
        sim = self.sim
        before = list(self.agents)
        if sim is None or sim.decision is None:
            raise RuntimeError("step() called on a finished episode; call reset()")
        d = sim.decision
        bids = []
        for b in d.bidders:
            agent = self._agent_of.get(b.device.index)
            a = actions.get(agent) if agent is not None else None
            bids.append(float(np.asarray(a).reshape(-1)[0]) if a is not None else BID_MAX)
        sim.resolve(winner_index(bids))
        self._advance()
        reward, terms = sim.reward.take()
        ended = sim.decision is None
        gone = self._sync_agents()
        keys = before + [a for a in self.agents if a not in before]  # a stable dict order
        obs, infos = self._outputs(keys)
        rewards = dict.fromkeys(keys, reward)
        terminations = {a: a in gone for a in keys}
        truncations = dict.fromkeys(keys, ended)
        for a in keys:
            infos[a]["reward_terms"] = terms
        if ended:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        if self.sim is None or self.sim.decision is None:
            return np.zeros(self.state_space.shape, dtype=np.float32)
        obs, mask = self.sim.observe(self.sim.decision)
        return self.sim.state(obs, mask)

    # ------------------------------------------------------------------ helpers
    def _advance(self) -> None:
        self.sim.next_decision()

    def _sync_agents(self) -> set[str]:
        """Make ``agents`` follow the devices that are up; returns agents that just ended."""
        gone: set[str] = set()
        live = []
        for dev in self.sim.devices:
            up = dev.present and dev.alive
            agent = self._agent_of.get(dev.index)
            # down, or crashed and already repaired between two decisions: this life is over
            if agent is not None and (not up or dev.failures != self._born[dev.index]):
                gone.add(agent)
                self._agent_of[dev.index] = None
                self._lives[dev.id] += 1
                agent = None
            if agent is None and up and self._lives[dev.id] < self.max_lives:
                agent = self._name(dev.id, self._lives[dev.id])
                self._agent_of[dev.index] = agent
                self._born[dev.index] = dev.failures
            if agent is not None:
                live.append(agent)
        self.agents = live
        return gone

    def _outputs(self, keys: list[str]) -> tuple[dict, dict]:
        sim = self.sim
        d = sim.decision
        obs_by_slot, mask = sim.observe(d) if d is not None else ([None] * len(sim.devices), [False] * len(sim.devices))
        slot_of = {a: i for i, a in self._agent_of.items() if a is not None}
        obs, infos = {}, {}
        for a in keys:
            i = slot_of.get(a)
            o = obs_by_slot[i] if i is not None else None
            obs[a] = o if o is not None else zero_obs()
            infos[a] = {"available": bool(mask[i]) if i is not None else False}
            if d is not None:
                infos[a].update(stage=d.request.stage, host=d.request.host.id, time_s=d.request.now)
        return obs, infos
