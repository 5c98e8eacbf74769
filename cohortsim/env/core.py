"""Drive a World decision by decision: the engine behind the Gym and PettingZoo interfaces.

The world runs under an :class:`ExternalScheduler`; ``next_decision()`` steps SimPy until a
call for bids is waiting (or the horizon is reached), ``resolve(i)`` hands the winner back.
Time never moves while a decision waits, so an agent sees exactly the state the bidders saw.
"""

from __future__ import annotations

import numpy as np

from cohortsim.config.scenario import Scenario
from cohortsim.env.external import Decision, ExternalScheduler
from cohortsim.kernel.world import World
from cohortsim.models.route import NO_ROUTE
from cohortsim.protocol.observation import BidderView
from cohortsim.rl.reward import RewardWeights, TeamReward
from cohortsim.rl.spec import AGENT_DIM, agent_vector, global_state


class FleetSimulation:
    """One episode: a world, its pending decisions and its reward accumulator."""

    def __init__(self, scenario: Scenario, seed: int, weights: RewardWeights | None = None) -> None:
        self.scheduler = ExternalScheduler()
        self.world = World(scenario, self.scheduler, seed, base_dir=scenario.base_dir)
        self.scheduler.bind(self.world.env)
        self.reward = TeamReward(self.world, weights)
        self.end_s = scenario.duration_s
        self.devices = self.world.devices
        self.decision: Decision | None = None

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
                return None
            env.step()
        self.decision = pending[0]
        return self.decision

    def resolve(self, index: int) -> None:
        """Award the pending stage to ``decision.bidders[index]``."""
        d = self.scheduler.pending.popleft()
        d.event.succeed(int(index))
        self.decision = None

    def observe(self, decision: Decision) -> tuple[list[np.ndarray | None], list[bool]]:
        """o_t^i for every device slot (None for absent devices) and the availability mask."""
        req = decision.request
        by_dev = {id(b.device): b for b in decision.bidders}
        net = self.world.network
        busy = net.channel_wait_s
        obs: list[np.ndarray | None] = []
        mask: list[bool] = []
        for dev in self.devices:
            view = by_dev.get(id(dev))
            mask.append(view is not None)
            if view is None:
                if not (dev.present and dev.alive):
                    obs.append(None)
                    continue
                view = BidderView(dev, req, None, NO_ROUTE, net.link_of(dev, req.host, req.now), busy)
            obs.append(agent_vector(view))
        return obs, mask

    def state(self, obs: list[np.ndarray | None], mask: list[bool]) -> np.ndarray:
        return global_state(obs, mask)

    def bidder_slots(self, decision: Decision) -> list[int]:
        """Device slot of each bidder, in bidder order."""
        return [b.device.index for b in decision.bidders]


def zero_obs() -> np.ndarray:
    return np.zeros(AGENT_DIM, dtype=np.float32)

