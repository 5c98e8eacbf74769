"""The worker side of ``vector_env``: a block of worlds stepped together per message.

A :class:`WorldBlock` holds ``k`` :class:`FleetEnv` worlds and steps them as Gymnasium's
``SyncVectorEnv`` does (next-step autoreset: a world that finished is reset by the step after,
with reward 0 and both flags False). Its answer to a step is one structured array, a row per
world holding its observation, reward, flags and each info value (``pack_step``): pickling the
29 info keys' small arrays one by one cost as much as the step. ``unpack_step`` turns the
blocks' arrays back into Gymnasium's step tuple, infos in its vector form (``infos[key]`` and
its mask ``infos["_key"]``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np

STEP_FIELDS = ("_obs_", "_reward_", "_terminated_", "_truncated_")
"""The packed step's own fields, before one field per info key (no info key looks like these)."""


def _field(key: str, value: Any) -> tuple[Any, ...] | None:  # noqa: ANN401 - an info value
    """The structured-array field of one info value, as Gymnasium would batch it (a Python
    number as its type's array, an array as a sub-array); None for anything else."""
    if type(value) in (int, float, bool) or isinstance(value, np.number):
        return (key, np.dtype(type(value)))
    if isinstance(value, np.ndarray) and value.dtype != object:
        return (key, value.dtype, value.shape)
    return None


def pack_step(obs: np.ndarray, rewards: np.ndarray, terms: np.ndarray, truncs: np.ndarray,
              infos: Sequence[dict[str, Any]], cache: dict[tuple, np.dtype]) -> np.ndarray | None:
    """One step of a block of worlds as one structured array (a row per world: observation,
    reward, flags, then each info value), or None when the worlds' infos do not share their
    keys and value kinds (then the caller sends them as they are). ``cache`` keeps each
    layout's dtype between steps."""
    first = infos[0]
    layout = (obs.dtype, obs.shape[1:], tuple((k, type(v), getattr(v, "dtype", None), getattr(v, "shape", None))
                                             for k, v in first.items()))
    dtype = cache.get(layout)
    if dtype is None:
        fields = [_field(k, v) for k, v in first.items()]
        if any(f is None for f in fields) or set(first) & set(STEP_FIELDS):
            return None
        dtype = cache[layout] = np.dtype([("_obs_", obs.dtype, obs.shape[1:]), ("_reward_", np.float64),
                                          ("_terminated_", np.bool_), ("_truncated_", np.bool_), *fields])
    keys = tuple(first)
    rec = np.empty(len(infos), dtype)
    try:
        for j, info in enumerate(infos):
            if tuple(info) != keys:
                return None
            rec[j] = (obs[j], rewards[j], terms[j], truncs[j], *info.values())
    except (TypeError, ValueError):  # a world whose values differ in shape or kind
        return None
    return rec


def unpack_step(parts: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """Packed steps of blocks covering the worlds in order, as Gymnasium's step tuple: the
    infos in its vector form (``infos[key]``, and its mask ``infos["_key"]``, all True)."""
    rec = parts[0] if len(parts) == 1 else np.concatenate(parts)
    keys = rec.dtype.names[len(STEP_FIELDS):]
    masks = np.ones((len(keys), len(rec)), dtype=bool)
    infos: dict[str, Any] = {}
    for i, key in enumerate(keys):
        infos[key] = rec[key]
        infos[f"_{key}"] = masks[i]
    return (np.ascontiguousarray(rec["_obs_"]), rec["_reward_"].copy(), rec["_terminated_"].copy(),
            rec["_truncated_"].copy(), infos)


class WorldBlock:
    """``count`` worlds made by ``make``, stepped together."""

    def __init__(self, make: Callable[[], Any], count: int) -> None:
        self.envs = [make() for _ in range(count)]
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.metadata, self.render_mode = first.metadata, first.render_mode
        self.obs = gymnasium.vector.utils.create_empty_array(self.single_observation_space, count)
        self.autoreset = np.zeros(count, dtype=bool)
        self._layouts: dict[tuple, np.dtype] = {}

    def reset(self, seeds: Sequence[int | None], options: dict[str, Any] | None,
              mask: np.ndarray | None) -> tuple[np.ndarray, list[tuple[int, dict[str, Any]]]]:
        """Reset the worlds ``mask`` marks (all without one): the block's observations (the
        others keep their last) and each reset world's (index, info)."""
        infos = []
        for j, env in enumerate(self.envs):
            if mask is None or mask[j]:
                self.obs[j], info = env.reset(seed=seeds[j], options=options)
                self.autoreset[j] = False
                infos.append((j, info))
        return self.obs.copy(), infos

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        """One step of every world: observations, rewards, terminations, truncations, and the
        infos packed (or, when they cannot be, as a list of dicts)."""
        k = len(self.envs)
        rewards = np.zeros(k, dtype=np.float64)
        terms = np.zeros(k, dtype=bool)
        truncs = np.zeros(k, dtype=bool)
        infos = []
        for j, env in enumerate(self.envs):
            if self.autoreset[j]:
                self.obs[j], info = env.reset()
            else:
                self.obs[j], rewards[j], terms[j], truncs[j], info = env.step(actions[j])
            infos.append(info)
        self.autoreset = terms | truncs
        packed = pack_step(self.obs, rewards, terms, truncs, infos, self._layouts)
        return (self.obs.copy(), rewards, terms, truncs, infos) if packed is None else packed

    def call(self, name: str, args: tuple, kwargs: dict[str, Any]) -> list[Any]:
        """``name`` called on each world, or its value when it is not callable."""
        out = []
        for env in self.envs:
            attr = env.get_wrapper_attr(name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return out

    def close(self) -> None:
        for env in self.envs:
            env.close()
