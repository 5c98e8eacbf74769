"""Team returns to compare a learner against: the kernel's schedulers, random bids, any policy.

Every number is the episode's team reward (``cohortsim.rl.reward``) summed over its steps, once
(not once per agent): what ``FleetEnv`` returns, and what each ``FleetParallelEnv`` agent gets.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.env.parallel import FleetParallelEnv
from cohortsim.kernel.world import World
from cohortsim.rl.reward import RewardWeights, TeamReward

Policy = Callable[[str, np.ndarray], np.ndarray]
"""(agent, observation) -> action, as a FleetParallelEnv agent takes it."""


def scheduler_return(scenario: str | Scenario, scheduler: str, seed: int, *,
                     duration_s: float | None = None, weights: RewardWeights | None = None) -> float:
    """The team return of a whole run of ``scheduler`` (``local``, ``auction``, ...) in the kernel."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if duration_s is not None:
        sc = with_changes(sc, {"duration_s": float(duration_s)})
    world = World(sc, scheduler, seed, base_dir=sc.base_dir)
    reward = TeamReward(world, weights)
    world.run()
    return reward.take()[0]


def policy_return(env: FleetParallelEnv, policy: Policy, seed: int) -> float:
    """The team return of one episode of ``env`` from ``reset(seed=seed)``, every agent acting
    through ``policy``."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while env.agents:
        obs, rewards, _, _, _ = env.step({a: policy(a, obs[a]) for a in env.agents})
        total += rewards[env.possible_agents[0]]
    return total


def random_policy(env: FleetParallelEnv, seed: int) -> Policy:
    """Uniform random actions from each agent's action space (random bids, and in the default
    action mode a random ``keep``), reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    space = env.action_space(env.possible_agents[0])

    def act(agent: str, obs: np.ndarray) -> np.ndarray:
        return rng.uniform(space.low, space.high).astype(np.float32)

    return act
