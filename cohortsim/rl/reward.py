"""The team reward r_t = FPS_t - lambda_D 1[miss] - lambda_E Energy_J,t (paper section IV-B).

Between two decision points the reward counts frames that succeeded (+1 each: the FPS term),
frames that missed (late, dropped or failed: -lambda_D each) and the fleet's compute energy
spent (J, times lambda_E). It is the same for every agent (a cooperative team reward).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cohortsim.kernel.world import World


@dataclass(frozen=True)
class RewardWeights:
    """lambda_D per missed frame and lambda_E per joule of compute energy."""

    deadline: float = 1.0
    energy_per_j: float = 1e-4


class TeamReward:
    """Accumulates reward terms from a world's frame hook; ``take()`` returns and resets them."""

    def __init__(self, world: World, weights: RewardWeights | None = None) -> None:
        self.world = world
        self.w = weights or RewardWeights()
        self.successes = 0
        self.misses = 0
        self._energy_mark = self._energy()
        world.frame_hook = self._on_frame

    def _energy(self) -> float:
        for d in self.world.devices:
            d.advance(self.world.env.now)
        return sum(d.compute_j for d in self.world.devices)

    def _on_frame(self, src, frame, outcome, latency, success) -> None:  # noqa: ANN001
        if success:
            self.successes += 1
        else:
            self.misses += 1

    def take(self) -> tuple[float, dict[str, float]]:
        """The reward since the last call, and its terms."""
        e = self._energy()
        energy_j = e - self._energy_mark
        self._energy_mark = e
        terms = {"successes": float(self.successes), "misses": float(self.misses), "energy_j": energy_j}
        r = self.successes - self.w.deadline * self.misses - self.w.energy_per_j * energy_j
        self.successes = self.misses = 0
        return r, terms
