"""Standard RL interfaces to the simulator (needs the ``env`` extra: gymnasium, pettingzoo).

- :class:`FleetParallelEnv` (PettingZoo ``ParallelEnv``): one agent per device, bids as actions.
- :class:`FleetEnv` (Gymnasium): centralised bids over a fixed number of slots, registered as
  ``cohortsim/Fleet-v0``: ``gymnasium.make("cohortsim/Fleet-v0", scenario="paper-3robots")``
  after ``import cohortsim.env``.
- :func:`vector_env` / :func:`parallel_vector_env`: n worlds in worker processes, behind
  Gymnasium's vector API / as a SuperSuit (Stable-Baselines3) vector env.
"""

from __future__ import annotations

import gymnasium

from cohortsim.env.gym_env import FleetEnv
from cohortsim.env.parallel import FleetParallelEnv
from cohortsim.env.vector import parallel_vector_env, vector_env

ENV_ID = "cohortsim/Fleet-v0"

if ENV_ID not in gymnasium.envs.registry:
    gymnasium.register(id=ENV_ID, entry_point="cohortsim.env.gym_env:FleetEnv")

__all__ = ["ENV_ID", "FleetEnv", "FleetParallelEnv", "parallel_vector_env", "vector_env"]
