"""Drive a World decision by decision: the engine behind the Gym and PettingZoo interfaces.

The world runs under an :class:`ExternalScheduler`; ``next_decision()`` steps SimPy until a
call for bids is waiting (or the horizon is reached), ``resolve(i)`` hands the winner back.
Time never moves while a decision waits, so an agent sees exactly the state the bidders saw.

A simulation cannot be pickled (SimPy holds generators), but it is deterministic: the episode
seed and the winners resolved so far (``history``) rebuild it exactly (``FleetSimulation.replay``).
That is how both environments pickle and copy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cohortsim.config.scenario import Scenario
from cohortsim.config.workload import STAGES
from cohortsim.env.external import Decision, ExternalScheduler
from cohortsim.env.spaces import OBS_DIM
from cohortsim.kernel.world import World
from cohortsim.models.route import NO_ROUTE
from cohortsim.protocol.observation import BidderView
from cohortsim.rl.reward import RewardWeights, TeamReward
from cohortsim.rl.spec import ROBOT_TYPES, agent_vector, global_state, robot_type_index

STAGE_NAMES: tuple[str, ...] = tuple(STAGES)
"""The ``stage`` info's index -> the stage's name."""


class FleetSimulation:
    """One episode: a world, its pending decisions and its reward accumulator."""

    def __init__(self, scenario: Scenario, seed: int, weights: RewardWeights | None = None) -> None:
        self.seed = int(seed)
        self.scheduler = ExternalScheduler()
        self.world = World(scenario, self.scheduler, seed, base_dir=scenario.base_dir)
        self.reward = TeamReward(self.world, weights)
        self.end_s = scenario.duration_s
        self.devices = self.world.devices
        self.decision: Decision | None = None
        self.history: list[int] = []
        """The bidder index resolved at each decision so far: with the seed, the whole episode."""
        self.pipeline_names: tuple[str, ...] = tuple(sorted({s.pipeline for s in self.world.sources}))
        self.up = [False] * len(self.devices)
        self.lives = [0] * len(self.devices)
        """Per slot, how many times the device has come up so far this episode (0: not yet)."""
        self._failures = [d.failures for d in self.devices]
        self._type_onehots = [tuple(float(k == robot_type_index(d.profile.name)) for k in range(len(ROBOT_TYPES)))
                              for d in self.devices]

    @classmethod
    def replay(cls, scenario: Scenario, seed: int, weights: RewardWeights | None,
               history: Sequence[int]) -> FleetSimulation:
        """The simulation as it stood after resolving ``history`` and taking each step's reward."""
        sim = cls(scenario, seed, weights)
        sim.next_decision()
        for index in history:
            sim.resolve(index)
            sim.next_decision()
            sim.reward.take()
        return sim

    def next_decision(self) -> Decision | None:
        """Advance the simulation to the next call for bids; None once the horizon is reached."""
        env, pending = self.world.env, self.scheduler.pending
        while not pending:
            if env.peek() >= self.end_s:  # like World.run: nothing happens at the horizon itself
                if env.now < self.end_s:
                    env.run(until=self.end_s)
                for dev in self.devices:
                    dev.advance(env.now)
                self.world.check_conservation()
                self.decision = None
                self._count_lives()
                return None
            env.step()
        self.decision = pending[0]
        self._count_lives()
        return self.decision

    def _count_lives(self) -> None:
        """A life starts when a device comes up, or crashed and was repaired between decisions."""
        for i, dev in enumerate(self.devices):
            up = dev.present and dev.alive
            if up and (not self.up[i] or dev.failures != self._failures[i]):
                self.lives[i] += 1
            self.up[i], self._failures[i] = up, dev.failures

    def resolve(self, index: int) -> None:
        """Award the pending stage to ``decision.bidders[index]``."""
        d = self.scheduler.pending.popleft()
        d.event.succeed(int(index))
        self.history.append(int(index))
        self.decision = None

    def views(self, decision: Decision) -> list[tuple[BidderView | None, bool]]:
        """Per device slot: the bidder's view (a view built for a device that is up but not in
        the mask; None for one that is down or absent) and whether it is in the mask."""
        req = decision.request
        by_dev = {id(b.device): b for b in decision.bidders}
        net = self.world.network
        busy = net.channel_wait_s
        out: list[tuple[BidderView | None, bool]] = []
        for dev in self.devices:
            view = by_dev.get(id(dev))
            if view is not None:
                out.append((view, True))
            elif dev.present and dev.alive:
                out.append((BidderView(dev, req, None, NO_ROUTE, net.link_of(dev, req.host, req.now), busy), False))
            else:
                out.append((None, False))
        return out

    def observe(self, decision: Decision) -> tuple[list[np.ndarray | None], list[bool]]:
        """o_t^i with the robot type (``AGENT_DIM``) for every device slot, None for devices that
        are down or absent, and the availability mask."""
        views = self.views(decision)
        return ([None if v is None else agent_vector(v) for v, _ in views], [m for _, m in views])

    def agent_observations(self) -> np.ndarray:
        """Every slot's raw env observation (``spaces.OBS_FIELDS``), one row per device; zeros
        for a device that is down or absent, and for everyone once the episode has ended."""
        out = np.zeros((len(self.devices), OBS_DIM), dtype=np.float32)
        d = self.decision
        if d is None:
            return out
        host = d.request.host.index
        types = self._type_onehots
        for i, (view, m) in enumerate(self.views(d)):
            if view is not None:  # one list per row: far cheaper than element-wise array writes
                out[i] = [*view.values(), *types[i], float(m), float(i == host)]
        return out

    def state(self, obs: list[np.ndarray | None], mask: list[bool]) -> np.ndarray:
        return global_state(obs, mask)

    def bidder_slots(self, decision: Decision) -> list[int]:
        """Device slot of each bidder, in bidder order."""
        return [b.device.index for b in decision.bidders]

    def host_bidder(self, decision: Decision) -> int | None:
        """The host's index among the bidders, or None when the host is not in the mask."""
        host = decision.request.host
        for i, b in enumerate(decision.bidders):
            if b.device is host:
                return i
        return None

    def context_info(self) -> dict[str, int | float]:
        """The pending decision as numbers: stage, host slot and pipeline as indices (-1 once the
        episode has ended) and the clock time."""
        d = self.decision
        if d is None:
            return {"stage": -1, "host": -1, "pipeline": -1, "time_s": float(self.world.env.now)}
        req = d.request
        return {"stage": STAGE_NAMES.index(req.stage), "host": req.host.index,
                "pipeline": self.pipeline_names.index(req.pipeline), "time_s": float(req.now)}


class PicklesByReplay:
    """Pickling for an env that holds a ``FleetSimulation`` as ``sim`` (and ``scenario`` and
    ``weights``): the simulation is stored as its seed and history and replayed on load."""

    sim: FleetSimulation | None
    scenario: Scenario
    weights: RewardWeights | None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        sim = state.pop("sim")
        state["_episode"] = None if sim is None else (sim.seed, list(sim.history))
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        episode = state.pop("_episode")
        self.__dict__.update(state)
        self.sim = None
        if episode is not None:
            seed, history = episode
            self.sim = FleetSimulation.replay(self.scenario, seed, self.weights, history)
