"""``FleetParallelEnv``: the fleet as a PettingZoo ParallelEnv (one step = one stage auction).

**Agents** are the scenario's devices, fixed for the whole episode: ``possible_agents`` and
``agents`` are the device ids, in fleet order, from ``reset()`` until the horizon truncates
everyone at once. No agent is ever terminated. A device that is down (crashed, left, battery
cut off) or not yet present sees a zero observation with ``available`` false, and its action is
ignored; ``infos[agent]["up"]`` says whether it is up and ``infos[agent]["lives"]`` how many
times it has come up this episode, so a learner can tell a rejoin from a long life.

**Step.** Every agent acts; only the agents in the availability mask count. See
``cohortsim.env.spaces`` for the observation's fields and bounds and the two action modes: by
default a bid in [-1, 1] mapped onto the protocol's [0, 400] plus a ``keep`` switch with which
the host's agent runs the stage itself. The lowest bid wins, ties to the host, as in the kernel.
The simulation then runs to the next call for bids.

**Reward.** The team reward of ``cohortsim.rl.reward``: +1 per frame in budget, -1 per frame
missed (late, below the goal FPS, dropped or failed), -1e-4 per joule of compute energy. Every
agent gets the same value, so a library that sums rewards over agents (RLlib's episode return)
counts the team reward once per agent: divide by ``len(possible_agents)`` to compare with the Gym
env or with the schedulers' results.

**Infos** are numbers only, the same keys at every step: ``available``, ``up``, ``lives``,
``stage``, ``host`` and ``pipeline`` as indices into ``stage_names``, ``possible_agents`` and
``pipeline_names`` (-1 once the episode is over), ``time_s``, and the reward's terms as
``reward_<term>`` floats.

**Pickling.** The env can be pickled or deep-copied at any time. A restored env resumes at the
same decision, with the same pending reward and random state: it rebuilds the episode from its
seed and replays the winners resolved so far, which costs about as long as those steps did.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.env import render as rendering
from cohortsim.env.core import STAGE_NAMES, FleetSimulation, PicklesByReplay
from cohortsim.env.spaces import (
    OBS_FIELDS,
    ActionMap,
    ActionMode,
    ObservationBounds,
    ObservationMap,
    ObservationMode,
)
from cohortsim.protocol.auction import BID_MAX, winner_index
from cohortsim.rl.reward import RewardWeights
from cohortsim.rl.spec import state_dim


class FleetParallelEnv(PicklesByReplay, ParallelEnv):
    """PettingZoo parallel interface to a cohortsim scenario."""

    metadata = {"name": "cohortsim_fleet_v1", "render_modes": list(rendering.RENDER_MODES),
                "render_fps": rendering.RENDER_FPS,
                "is_parallelizable": True}

    def __init__(self, scenario: str | Scenario | None = None, *, duration_s: float | None = None,
                 reward_weights: RewardWeights | None = None, render_mode: str | None = None,
                 actions: ActionMode = "unit", observations: ObservationMode = "raw") -> None:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if duration_s is not None:
            sc = with_changes(sc, {"duration_s": float(duration_s)})
        self.scenario = sc
        self.weights = reward_weights
        self.render_mode = rendering.check_render_mode(render_mode)
        self._options = {"actions": actions, "observations": observations}
        probe = FleetSimulation(sc, 0, reward_weights)
        self.possible_agents = [d.id for d in probe.devices]
        self.stage_names, self.pipeline_names = STAGE_NAMES, probe.pipeline_names
        self.observation_fields = OBS_FIELDS
        self.obs_map = ObservationMap(ObservationBounds.of(probe.world), observations)
        self.act_map = ActionMap(actions)
        self.reward_term_names = probe.reward.term_names()
        self._info_key = {k: f"reward_{k}" for k in self.reward_term_names}
        # one space object per agent, the same on every call (PettingZoo seeds them per agent)
        self._obs_spaces = {a: self.obs_map.space for a in self.possible_agents}
        self._act_spaces = {a: self.act_map.space for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, shape=(state_dim(len(self.possible_agents)),),
                                      dtype=np.float32)
        self._np_random: np.random.Generator | None = None
        self.sim: FleetSimulation | None = None
        self.agents: list[str] = []
        self._last: rendering.LastAuction | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[agent]

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        episode_seed = seed if seed is not None else int(self._np_random.integers(0, 2**31 - 1))
        self.sim = FleetSimulation(self.scenario, episode_seed, self.weights)
        self.sim.next_decision()
        self.agents = list(self.possible_agents)
        self._last = None
        return self._observations(), self._infos(dict.fromkeys(self.reward_term_names, 0.0))

    def step(self, actions: dict[str, Any]):
        sim = self.sim
        if sim is None or sim.decision is None:
            raise RuntimeError("step() called on a finished episode; call reset()")
        d = sim.decision
        agents = self.possible_agents
        bids = []
        for b in d.bidders:
            a = actions.get(agents[b.device.index])
            bids.append(self.act_map.bid(a) if a is not None else BID_MAX)
        host = sim.host_bidder(d)
        host_action = actions.get(agents[d.request.host.index])
        kept = host is not None and host_action is not None and self.act_map.keep(host_action)
        winner = host if kept else winner_index(bids)
        if self.render_mode is not None:
            self._last = rendering.LastAuction.of(d, agents, bids, winner, kept)
        sim.resolve(winner)
        sim.next_decision()
        reward, terms = sim.reward.take()
        ended = sim.decision is None
        obs, infos = self._observations(), self._infos(terms)
        rewards = dict.fromkeys(agents, reward)
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, ended)
        if ended:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        if self.sim is None or self.sim.decision is None:
            return np.zeros(self.state_space.shape, dtype=np.float32)
        obs, mask = self.sim.observe(self.sim.decision)
        return self.sim.state(obs, mask)

    def render(self) -> str | np.ndarray | None:
        """The last auction as text (``"ansi"``) or the fleet map as an image (``"rgb_array"``)."""
        return rendering.render(self.render_mode, self._last, self.sim)

    def close(self) -> None:
        self.sim = None

    # ------------------------------------------------------------------ helpers
    def _observations(self) -> dict[str, np.ndarray]:
        rows = self.obs_map(self.sim.agent_observations())  # one clip for the whole fleet
        return dict(zip(self.possible_agents, rows, strict=True))

    def _infos(self, terms: dict[str, float]) -> dict[str, dict[str, Any]]:
        sim = self.sim
        ctx = sim.context_info()
        for k, v in terms.items():
            ctx[self._info_key[k]] = float(v)
        mask = set(sim.bidder_slots(sim.decision)) if sim.decision is not None else set()
        up, lives = sim.up, sim.lives
        return {a: {"available": i in mask, "up": up[i], "lives": lives[i], **ctx}
                for i, a in enumerate(self.possible_agents)}
