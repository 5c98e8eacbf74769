"""The worker side of vector_env: a packed step unpacks to exactly Gymnasium's step tuple and
info merge, and whatever cannot be packed is sent as it is and merged world by world."""

from __future__ import annotations

import gymnasium
import numpy as np

from cohortsim.env.vector import FleetVectorEnv, _unpacked
from cohortsim.env.vector_block import pack_step, unpack_step


def _info(i: int) -> dict:
    i = int(i)
    return {"available": np.array([True, i % 2 == 0, False]), "lives": np.array([1, i, 2], dtype=np.int64),
            "stage": i, "time_s": 0.5 * i, "flag": i > 1, "energy": np.float32(i) / 3}


def _step(lo: int, hi: int) -> tuple:
    k = np.arange(lo, hi)
    return (np.stack([np.full(3, i, np.float32) for i in k]), 0.25 * k.astype(np.float64), k % 2 == 1, k == 3,
            [_info(i) for i in k])


def _gymnasium(steps: list[tuple], n: int) -> tuple:
    """What SyncVectorEnv makes of the worlds' own answers."""
    env = gymnasium.vector.VectorEnv()
    env.num_envs, env.closed = n, True
    infos: dict = {}
    for i, info in enumerate(x for s in steps for x in s[4]):
        infos = env._add_info(infos, info, i)
    return (*(np.concatenate([s[j] for s in steps]) for j in range(4)), infos)


def _assert_same(got: tuple, want: tuple) -> None:
    for g, w in zip(got[:4], want[:4], strict=True):
        np.testing.assert_array_equal(g, w)
        assert g.dtype == w.dtype and g.shape == w.shape
    assert list(got[4]) == list(want[4])
    for k in want[4]:
        np.testing.assert_array_equal(got[4][k], want[4][k], err_msg=k)
        assert got[4][k].dtype == want[4][k].dtype and got[4][k].shape == want[4][k].shape, k


def test_packed_blocks_unpack_to_gymnasiums_step_of_every_world():
    blocks = [_step(0, 2), _step(2, 5)]
    cache: dict = {}
    parts = [pack_step(*b, cache) for b in blocks]
    assert len(cache) == 1 and parts[0].dtype.names[4:] == tuple(_info(0))  # one layout, built once
    _assert_same(unpack_step(parts), _gymnasium(blocks, 5))
    _assert_same(unpack_step(parts[1:]), _gymnasium(blocks[1:], 3))


def test_infos_that_cannot_be_packed_are_sent_as_they_are():
    obs, rew, term, trunc, _ = _step(0, 2)
    cache: dict = {}
    for infos in ([{"a": 1.0}, {"b": 1.0}],  # other keys
                  [{"a": "text"}, {"a": "text"}],  # not a number or an array
                  [{"a": np.zeros(2)}, {"a": np.zeros(3)}],  # other shapes
                  [{"a": np.array([None])}, {"a": np.array([None])}],  # an object array
                  [{"a": np.True_}, {"a": np.False_}],  # NumPy's bool: an object array to Gymnasium
                  [{"_obs_": 1.0}, {"_obs_": 1.0}]):  # a name the packed step uses itself
        assert pack_step(obs, rew, term, trunc, infos, cache) is None, infos


def test_a_mix_of_packed_and_plain_blocks_merges_world_by_world():
    """The vector's fallback: one block packed, the next sent plain, is merged as Gymnasium
    merges every world's own info, each value batched with its own type again."""
    blocks = [_step(0, 2), _step(2, 4)]
    vec = FleetVectorEnv.__new__(FleetVectorEnv)
    vec.num_envs, vec._blocks, vec.closed = 4, [(0, 2), (2, 4)], True
    got = vec._merge([_unpacked(pack_step(*blocks[0], {})), blocks[1]])
    _assert_same(got, _gymnasium(blocks, 4))
