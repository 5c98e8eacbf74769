"""The team reward r_t = FPS_t - lambda_D 1[miss] - lambda_E Energy_J,t (paper section IV-B).

This is the one reward of cohortsim: the trainer (offline data, Phases B and C) and the Gym and
PettingZoo environments all price decisions with it. Between two consecutive decision points
of the fleet (two calls for bids, whoever hosts them) the reward counts

- frames that succeeded: +1 each (the FPS term: a success is a frame in budget while its
  pipeline meets its goal FPS);
- frames that missed: -lambda_D each, whether late, completed below the goal FPS, dropped at
  arrival because the pipeline was full, or failed. Drops matter most: in the paper's regime a
  third of CLIP frames are dropped, and a reward built from finished chains alone never sees
  them;
- the fleet's compute energy spent: -lambda_E per joule.

It is the same for every agent (a cooperative team reward), and the congestion a decision
causes for later frames, on any host, shows up in the rewards that follow it.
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

    def value(self, successes: float, misses: float, energy_j: float) -> float:
        """r for the given reward terms."""
        return successes - self.deadline * misses - self.energy_per_j * energy_j


class TeamReward:
    """Accumulates reward terms from a world's frame hook; ``take()`` returns and resets them."""

    def __init__(self, world: World, weights: RewardWeights | None = None) -> None:
        self.world = world
        self.w = weights or RewardWeights()
        self.successes = 0
        self.misses = 0
        self.device_ids = [d.id for d in world.devices]
        self.host_ids = [d.id for d in world.devices if d.role == "host"]
        self.pipeline_names = sorted({s.pipeline for s in world.sources})
        self.by_host = {h: [0, 0] for h in self.host_ids}  # successes, misses of its frames
        self.by_pipeline = {p: [0, 0] for p in self.pipeline_names}
        self._marks = self._energy()
        world.frame_hook = self._on_frame

    def _energy(self) -> list[float]:
        now = self.world.env.now
        for d in self.world.devices:
            d.advance(now)
        return [d.compute_j for d in self.world.devices]

    def _on_frame(self, src, frame, outcome, latency, success) -> None:  # noqa: ANN001
        if success:
            self.successes += 1
        else:
            self.misses += 1
        k = 0 if success else 1
        self.by_host[src.host.id][k] += 1
        self.by_pipeline[src.pipeline][k] += 1

    def drain(self) -> tuple[int, int, list[float], dict[str, list[int]], dict[str, list[int]]]:
        """Successes, misses, compute energy per device (J), and [successes, misses] per host
        and per pipeline name, since the last call; resets them. ``take`` prices these terms."""
        marks = self._energy()
        per_dev = [m - m0 for m, m0 in zip(marks, self._marks, strict=True)]
        self._marks = marks
        out = (self.successes, self.misses, per_dev, self.by_host, self.by_pipeline)
        self.successes = self.misses = 0
        self.by_host = {h: [0, 0] for h in self.host_ids}
        self.by_pipeline = {p: [0, 0] for p in self.pipeline_names}
        return out

    def term_names(self) -> list[str]:
        """The keys of ``take()``'s terms, in order (fixed for a world)."""
        names = ["successes", "misses", "energy_j"] + [f"energy_j_{d}" for d in self.device_ids]
        for group in (self.host_ids, self.pipeline_names):
            for name in group:
                names += [f"successes_{name}", f"misses_{name}"]
        return names

    def take(self) -> tuple[float, dict[str, float]]:
        """The reward since the last call, and its terms (flat floats: successes, misses,
        energy_j for the fleet; energy_j_<device> per device; successes_<name> and misses_<name>
        per host and per pipeline name)."""
        ok, miss, per_dev, by_host, by_pipe = self.drain()
        energy_j = sum(per_dev)
        terms = {"successes": float(ok), "misses": float(miss), "energy_j": energy_j}
        for dev_id, e in zip(self.device_ids, per_dev, strict=True):
            terms[f"energy_j_{dev_id}"] = e
        for group in (by_host, by_pipe):
            for name, (g_ok, g_miss) in group.items():
                terms[f"successes_{name}"] = float(g_ok)
                terms[f"misses_{name}"] = float(g_miss)
        return self.w.value(ok, miss, energy_j), terms
