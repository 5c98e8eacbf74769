"""Many worlds at once: the Gymnasium env behind Gymnasium's vector API, and the PettingZoo env
as a SuperSuit vector env (the form Stable-Baselines3 trains on).

Each world is its own simulation in its own worker process (``asynchronous=True``) or in this
one (``False``, for debugging). ``reset(seed=s)`` seeds world i with ``s + i`` (Gymnasium's
rule), so world i is the same episode as ``FleetEnv(...).reset(seed=s + i)``; later episodes
draw their seeds from each world's own generator, as a single env does.

Ctrl-C: the workers ignore SIGINT, so the interrupt reaches only the training loop, which
stops at its next step; ``close()`` then ends the workers cleanly, with no traceback from any
of them (``contextlib.closing(vector_env(...))`` closes it on the way out of a ``with``).
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable
from typing import Any

import gymnasium

from cohortsim.config.scenario import Scenario
from cohortsim.core.workers import ctrl_c_held
from cohortsim.env.gym_env import FleetEnv
from cohortsim.env.parallel import FleetParallelEnv


def _quiet_worker() -> None:
    """In a worker process, leave Ctrl-C to the parent: it stops the loop and closes us."""
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _maker(make: Callable[..., Any], scenario: str | Scenario | None, kwargs: dict[str, Any],
           in_worker: bool = True) -> Callable[[], Any]:
    def build() -> Any:  # noqa: ANN401 - a FleetEnv or a FleetParallelEnv
        if in_worker:  # built in this process (synchronous), the caller's Ctrl-C stays as it is
            _quiet_worker()
        return make(scenario, **kwargs)
    return build


class FleetAsyncVectorEnv(gymnasium.vector.AsyncVectorEnv):
    """Gymnasium's ``AsyncVectorEnv``, with each exchange with the workers held whole: a Ctrl-C
    in the middle of reading the worlds' answers would leave some unread, and ``close()`` would
    then wait for them forever. The interrupt is raised as soon as the exchange ends."""

    def step_wait(self, timeout: float | None = None):  # noqa: ANN201 - Gymnasium's step tuple
        with ctrl_c_held():
            return super().step_wait(timeout)

    def reset_wait(self, timeout: float | None = None):  # noqa: ANN201
        with ctrl_c_held():
            return super().reset_wait(timeout)

    def call_wait(self, timeout: float | None = None):  # noqa: ANN201
        with ctrl_c_held():
            return super().call_wait(timeout)


def _check_count(n: int) -> None:
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"n must be a whole number >= 1, got {n!r}")


def vector_env(n: int, scenario: str | Scenario | None = None, *, asynchronous: bool = True,
               context: str | None = None, **env_kwargs: Any) -> gymnasium.vector.VectorEnv:
    """``n`` :class:`FleetEnv` worlds behind Gymnasium's vector API.

    ``env_kwargs`` go to each ``FleetEnv`` (``duration_s``, ``actions``, ``observations``,
    ``reward_weights``). Observations come batched, shape ``(n, *single_observation_space.shape)``;
    a finished world resets itself at its next step (Gymnasium's next-step autoreset).
    ``context``: the multiprocessing start method of the workers (the platform's default, fork
    on Linux; "spawn" needs the calling script's ``if __name__ == "__main__":`` guard)."""
    _check_count(n)
    fns = [_maker(FleetEnv, scenario, env_kwargs, in_worker=asynchronous) for _ in range(n)]
    if asynchronous:
        return FleetAsyncVectorEnv(fns, shared_memory=True, context=context)
    return gymnasium.vector.SyncVectorEnv(fns)


def parallel_vector_env(n: int, scenario: str | Scenario | None = None, *, seed: int = 0,
                        num_cpus: int | None = None, base_class: str = "stable_baselines3",
                        **env_kwargs: Any) -> Any:  # noqa: ANN401 - SuperSuit's or SB3's vector env
    """``n`` :class:`FleetParallelEnv` worlds as one SuperSuit vector env whose slots are every
    world's agents (``n`` x devices), for parameter-shared training (e.g. Stable-Baselines3's
    PPO; ``base_class="gymnasium"`` for SuperSuit's own form). Needs the ``supersuit`` extra.

    World i is seeded with ``seed + i`` when it is built, and each later episode draws its seed
    from that world's generator. (SuperSuit's ``concat_vec_envs_v1`` copies one env n times, so
    every copy would play the same episodes, and SB3's ``seed()`` does not reach through its
    wrapper.) ``num_cpus``: worker processes (default: one per world, at most the core count;
    0 or 1 runs every world here)."""
    _check_count(n)
    try:  # optional: only this function needs them
        from supersuit import pettingzoo_env_to_vec_env_v1
        from supersuit.vector import MakeCPUAsyncConstructor
    except ImportError:
        raise ImportError("parallel_vector_env needs SuperSuit: pip install 'cohortsim[supersuit]'") from None
    if base_class not in ("gymnasium", "stable_baselines3"):
        raise ValueError(f"base_class must be 'gymnasium' or 'stable_baselines3', got {base_class!r}")
    if num_cpus is None:
        num_cpus = min(n, multiprocessing.cpu_count())

    in_workers = min(num_cpus, n) > 1  # SuperSuit runs the worlds here with 0 or 1

    def world(i: int, in_worker: bool = in_workers) -> Callable[[], Any]:
        def build() -> Any:  # noqa: ANN401 - SuperSuit's MarkovVectorEnv
            if in_worker:
                _quiet_worker()
            env = FleetParallelEnv(scenario, **env_kwargs)
            env.reset(seed=seed + i)  # seeds the world's generator; its episodes follow from it
            return pettingzoo_env_to_vec_env_v1(env)
        return build

    probe = world(0, in_worker=False)()  # the spaces, read here
    vec = MakeCPUAsyncConstructor(min(num_cpus, n))([world(i) for i in range(n)], probe.observation_space,
                                                     probe.action_space)
    if base_class == "gymnasium":
        return vec
    from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

    return SB3VecEnvWrapper(vec)
