"""Named, order-independent random streams from one root seed.

A stream is keyed by names, e.g. ``streams.py("arrivals", "husky", "clip")``. Its seed depends
only on the root seed and the names, so adding a robot, a draw or a scheduler does not change
anyone else's numbers: changing the scheduler leaves arrivals, failures and shadowing identical
(common random numbers).
"""

from __future__ import annotations

import random
import zlib

import numpy as np


def _key(names: tuple[str, ...]) -> tuple[int, ...]:
    # crc32 is stable across processes and Python versions, unlike hash().
    return tuple(zlib.crc32(n.encode("utf-8")) for n in names)


class Streams:
    """Factory of independent random generators derived from ``root_seed``."""

    def __init__(self, root_seed: int) -> None:
        if root_seed < 0:
            raise ValueError("root seed must be >= 0")
        self.root_seed = int(root_seed)

    def seed_sequence(self, *names: str) -> np.random.SeedSequence:
        """The SeedSequence behind the stream ``names``."""
        return np.random.SeedSequence(entropy=self.root_seed, spawn_key=_key(names))

    def numpy(self, *names: str) -> np.random.Generator:
        """A NumPy generator (vectorised draws, e.g. the GA's populations)."""
        return np.random.Generator(np.random.PCG64(self.seed_sequence(*names)))

    def py(self, *names: str) -> random.Random:
        """A stdlib generator: scalar draws on the hot path are several times cheaper than NumPy's."""
        state = self.seed_sequence(*names).generate_state(4, dtype=np.uint64)
        return random.Random(int.from_bytes(state.tobytes(), "little"))
