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

Beside the reward the same hook books each frame's **graded cost** g in [0, 1] (``frame_cost``),
the per-frame signal of the trainer's cost critics: 0 for a success, 1 for a frame lost
(dropped or failed), and for a completed frame that missed, how far it missed: the larger of
its lateness against the budget and its pipeline's FPS deficit against the goal. A 0/1 miss
cannot tell a near miss from a frame that was never close; the graded cost can. (A frame two
budgets late or more costs 1 all the same: on paper-3robots SAM's frames are, so the graded
cost gives SAM no more signal than a 0/1 miss.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cohortsim.kernel.frames import FrameSource
    from cohortsim.kernel.world import World


def frame_cost(src: FrameSource, outcome: object, latency_s: float, success: bool) -> float:
    """The graded cost of one finished frame: 0 if it succeeded; 1 if it was dropped or failed;
    otherwise max(lateness, FPS deficit), lateness = min(1, latency / budget - 1) when late and
    FPS deficit = 1 - trailing FPS / goal when under the goal (both 0 when met)."""
    if success:
        return 0.0
    if latency_s != latency_s:  # NaN: no latency, the frame never completed
        return 1.0
    late = min(1.0, max(0.0, latency_s / src.budget_s - 1.0))
    stats = src.stats
    goal = stats.fps_goal
    deficit = max(0.0, 1.0 - stats.trailing_fps(src.stage_path.env.now) / goal) if goal > 0 else 0.0
    return max(late, deficit)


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
        self.cost = 0.0
        self.device_ids = [d.id for d in world.devices]
        self.host_ids = [d.id for d in world.devices if d.role == "host"]
        self.pipeline_names = sorted({s.pipeline for s in world.sources})
        self.by_host = {h: [0, 0, 0.0] for h in self.host_ids}  # successes, misses, cost of its frames
        self.by_pipeline = {p: [0, 0, 0.0] for p in self.pipeline_names}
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
        g = frame_cost(src, outcome, latency, success)
        self.cost += g
        for row in (self.by_host[src.host.id], self.by_pipeline[src.pipeline]):
            row[k] += 1
            row[2] += g

    def drain(self) -> tuple[int, int, list[float], dict[str, list], dict[str, list]]:
        """Successes, misses, compute energy per device (J), and [successes, misses, graded
        cost] per host and per pipeline name, since the last call; resets them. ``take`` prices
        these terms; ``self.cost`` (the fleet's graded cost) is reset with them, read it first."""
        marks = self._energy()
        per_dev = [m - m0 for m, m0 in zip(marks, self._marks, strict=True)]
        self._marks = marks
        out = (self.successes, self.misses, per_dev, self.by_host, self.by_pipeline)
        self.successes = self.misses = 0
        self.cost = 0.0
        self.by_host = {h: [0, 0, 0.0] for h in self.host_ids}
        self.by_pipeline = {p: [0, 0, 0.0] for p in self.pipeline_names}
        return out

    def term_names(self) -> list[str]:
        """The keys of ``take()``'s terms, in order (fixed for a world)."""
        names = ["successes", "misses", "cost", "energy_j"] + [f"energy_j_{d}" for d in self.device_ids]
        for group in (self.host_ids, self.pipeline_names):
            for name in group:
                names += [f"successes_{name}", f"misses_{name}", f"cost_{name}"]
        return names

    def take(self) -> tuple[float, dict[str, float]]:
        """The reward since the last call, and its terms (flat floats: successes, misses, the
        graded cost and energy_j for the fleet; energy_j_<device> per device; successes_<name>,
        misses_<name> and cost_<name> per host and per pipeline name). The costs are the signal
        a constrained (safe-RL) learner prices; the reward does not include them."""
        cost = self.cost
        ok, miss, per_dev, by_host, by_pipe = self.drain()
        energy_j = sum(per_dev)
        terms = {"successes": float(ok), "misses": float(miss), "cost": cost, "energy_j": energy_j}
        for dev_id, e in zip(self.device_ids, per_dev, strict=True):
            terms[f"energy_j_{dev_id}"] = e
        for group in (by_host, by_pipe):
            for name, (g_ok, g_miss, g_cost) in group.items():
                terms[f"successes_{name}"] = float(g_ok)
                terms[f"misses_{name}"] = float(g_miss)
                terms[f"cost_{name}"] = float(g_cost)
        return self.w.value(ok, miss, energy_j), terms
