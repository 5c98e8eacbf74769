"""A TorchRL rollout with one policy shared by every device (needs the ``torchrl`` extra).

    pip install -e '.[env,torchrl]'
    python examples/torchrl_rollout.py [--scenario fault-sprint] [--steps 2000]

``PettingZooWrapper`` with ``MarlGroupMapType.ALL_IN_ONE_GROUP`` stacks every device into the one
group "agents", so a single network acts for all of them (a shared-policy group map). Every
info is a number, so TorchRL stacks them into the rollout's tensordict beside the observations.
"""

from __future__ import annotations

import argparse

import torch
from tensordict.nn import TensorDictModule
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType

from cohortsim.env import FleetParallelEnv


def make_env(scenario: str, seed: int) -> PettingZooWrapper:
    return PettingZooWrapper(env=FleetParallelEnv(scenario, observations="normalised"),
                             group_map=MarlGroupMapType.ALL_IN_ONE_GROUP, use_mask=False,
                             categorical_actions=False, seed=seed)


def shared_policy(env: PettingZooWrapper, seed: int) -> TensorDictModule:
    """An (untrained) MLP from each agent's observation to its action, shared by the group."""
    torch.manual_seed(seed)
    group = next(iter(env.group_map))
    obs_dim = env.observation_spec[group, "observation"].shape[-1]
    act_dim = env.full_action_spec[group, "action"].shape[-1]
    net = torch.nn.Sequential(torch.nn.Linear(obs_dim, 64), torch.nn.Tanh(),
                              torch.nn.Linear(64, act_dim), torch.nn.Tanh())
    return TensorDictModule(net, in_keys=[(group, "observation")], out_keys=[(group, "action")])


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="fault-sprint")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env = make_env(args.scenario, args.seed)
    td = env.rollout(args.steps, shared_policy(env, args.seed))
    group = next(iter(env.group_map))
    rewards = td["next", group, "reward"]  # (steps, agents, 1): the team reward, once per agent
    up = td["next", group, "info", "up"]
    out = {"steps": td.batch_size[0], "agents": rewards.shape[1],
           "team_return": float(rewards[:, 0].sum()), "up_share": float(up.float().mean())}
    print(f"{out['steps']} steps of {out['agents']} agents: team return {out['team_return']:.1f}, "
          f"devices up {100 * out['up_share']:.0f} % of the time")
    return out


if __name__ == "__main__":
    main()
