"""The trainer behind ``cohortsim train``: Phases A, B and C, checkpoints, resume and logs.

- Phase A (behaviour cloning) and Phase B (AWR) learn from an offline dataset of auction
  decisions (``--dataset``, or one collected here on training seeds).
- Phase C (MAPPO-Lagrangian) trains in live episodes: episode ``e`` is a fresh world of
  ``episode_s`` simulated seconds on seed ``phase_c_seed(seed, e)``; its action sampling and
  minibatch order come from generators seeded by (seed, e). An update runs every
  ``decisions_per_update`` decisions of the fleet, inside the episode (a tail shorter than a
  batch at the episode's end is not used).
- Checkpoints go to the output folder whole or not at all: the policy (actor, critic, card)
  plus ``train_state.pt`` (plain state dicts: actor, critic, value and observation normalisers,
  optimiser, duals, RNG states, phase, update, episode) and the CSV logs. In Phase C the
  training state is the one at the start of the current episode: ``--resume`` replays that
  episode from its start, which is what makes a resumed run equal an uninterrupted one bit for
  bit (a SimPy world cannot be pickled mid-run; re-simulating at most one episode is cheap).

Training seeds never overlap the evaluation seeds: collection uses 10000 (seed + 1) + k and
Phase C 10000 (seed + 1) + 5000 + e; held-out evaluation uses ``eval_seeds`` (default 0, 1, 2).
"""

from __future__ import annotations

import copy
import json
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from cohortsim.config.fingerprint import fingerprint
from cohortsim.config.loading import with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError
from cohortsim.core.version import __version__
from cohortsim.kernel.world import World
from cohortsim.rl import dataset as ds
from cohortsim.rl.awr import AWRConfig, train_awr
from cohortsim.rl.bc import BCConfig, agreement, train_bc
from cohortsim.rl.checkpoint import save_policy
from cohortsim.rl.dataset import split_by_chain, valid_rows, winner_weights
from cohortsim.rl.evaluation import EvalTask, held_out
from cohortsim.rl.learner import KEEP_WINDOW, Learner
from cohortsim.rl.mappo import Duals, PPOConfig
from cohortsim.rl.networks import NumpyActor
from cohortsim.rl.reward import RewardWeights, TeamReward
from cohortsim.rl.rollout import RolloutScheduler
from cohortsim.rl.spec import actor_fields, with_clock
from cohortsim.rl.train_state import (
    STATE_FILE,
    STATE_VERSION,
    csv_bytes,
    read_log,
    read_state,
    state_bytes,
)
from cohortsim.rl.update_log import update_row

PHASES = ("A", "B", "C")
__all__ = ["KEEP_WINDOW", "PHASES", "STATE_FILE", "STATE_VERSION", "TrainSettings", "Trainer"]


def collect_seed(seed: int, k: int) -> int:
    return 10_000 * (seed + 1) + k


def phase_c_seed(seed: int, episode: int) -> int:
    return 10_000 * (seed + 1) + 5_000 + episode


@dataclass(frozen=True)
class TrainSettings:
    """Everything that determines a training run (``updates`` and evaluation may change on resume)."""

    scenario: Scenario
    seed: int = 0
    phases: tuple[str, ...] = PHASES
    dataset: str | None = None
    collect_seeds: int = 2
    collect_duration_s: float = 600.0
    updates: int = 300
    episode_s: float = 600.0
    energy_limit_w: dict[str, float] = field(default_factory=dict)
    miss_limit: float | None = None
    pipeline_miss_limit: dict[str, float] = field(default_factory=dict)
    host_miss_limit: dict[str, float] = field(default_factory=dict)
    eval_seeds: tuple[int, ...] = (0, 1, 2)
    eval_duration_s: float = 600.0
    eval_jobs: int | None = 1
    """Processes for the held-out runs (None: the core count); they do not change results."""
    backend: str = "local"
    """Where the held-out runs go: ``local`` (a process pool) or ``ray``."""
    ray_address: str | None = None
    hidden: int = 64
    clock_period_s: float | None = None
    """A what-if, not the paper's observation: the actor also sees the clock's phase in this
    period (``rl.spec.CLOCK_FIELDS``), so bids can take turns."""
    bc: BCConfig = BCConfig()
    awr: AWRConfig = AWRConfig()
    ppo: PPOConfig = PPOConfig()
    reward: RewardWeights = RewardWeights()
    command: str = ""

    def identity(self) -> dict[str, Any]:
        """What a resumed run must share with the run it continues."""
        d = {k: v for k, v in asdict(self).items()
             if k not in ("scenario", "updates", "eval_seeds", "eval_duration_s", "eval_jobs", "backend",
                          "ray_address", "command")}
        d["scenario"] = fingerprint(self.scenario)
        return json.loads(json.dumps(d, default=list))


class Trainer:
    """One training run writing to ``out``; ``progress(kind, info)`` reports as it goes."""

    def __init__(self, settings: TrainSettings, out: Path,
                 progress: Callable[[str, dict[str, Any]], None] | None = None) -> None:
        _check(settings)
        # Reproducible on one machine and lock: one thread (tiny networks: also the fastest) and
        # torch's deterministic kernels (on the CPU they cost nothing measurable here). Across
        # CPUs the float results still differ in the last digits (vector paths), see docs/install.md.
        torch.set_num_threads(1)
        torch.use_deterministic_algorithms(True)
        self.s = settings
        self.out = Path(out)
        self.progress = progress or (lambda kind, info: None)
        self.slot_ids = [m.id for m in settings.scenario.fleet]
        self.host_ids = [m.id for m in settings.scenario.fleet if m.role == "host"]
        self.pipeline_names = sorted({p.name for m in settings.scenario.fleet for p in m.pipelines})

        probe = World(with_changes(settings.scenario, {"duration_s": 1.0}), "local", 0,
                      base_dir=settings.scenario.base_dir)
        self.profiles = sorted({d.profile.name for d in probe.devices})
        torch.manual_seed(settings.seed)
        self.learner = Learner(len(self.slot_ids), settings.hidden,
                               Duals(dict(settings.energy_limit_w), settings.miss_limit,
                                     dict(settings.pipeline_miss_limit), dict(settings.host_miss_limit)),
                               settings.ppo, len(actor_fields(settings.clock_period_s)))
        self.actor, self.duals = self.learner.actor, self.learner.duals
        self.done: list[str] = []
        self.update = 0
        self.episode = 0
        self.log: list[dict[str, Any]] = []
        self.offline_log: list[dict[str, Any]] = []
        self.metrics: dict[str, Any] = {}
        self._data: tuple[dict, dict[str, np.ndarray]] | None = None
        self._target = settings.updates

    # ---------------------------------------------------------------- driving
    def run(self, resume: bool = False) -> Path:
        """Train the phases not done yet; returns the policy folder. A fresh run that stops on
        bad input removes the folder it began, so nothing half-written is left."""
        fresh = not resume and not self.out.exists()
        try:
            return self._run(resume)
        except ConfigError:
            if fresh:
                shutil.rmtree(self.out, ignore_errors=True)
            raise

    def _run(self, resume: bool) -> Path:
        if resume:
            self._resume()
        for phase in ("A", "B"):
            if phase in self.s.phases and phase not in self.done:
                (self.phase_a if phase == "A" else self.phase_b)()
                self.done.append(phase)
                self.metrics[phase]["eval"] = self.evaluate()
                self._save(self._snapshot())
        if "C" in self.s.phases:
            self.phase_c()
            kept = self.learner.kept
            if kept is not None:  # the policy is the best-feasible window's actor
                self.actor.load_state_dict(kept["actor"])
            self.metrics["C"] = {"updates": self.update, "eval": self.evaluate(),
                                 "kept": None if kept is None else
                                 {k: kept[k] for k in ("update", "violation", "mean_reward")},
                                 "final_mean_reward": self._tail_mean("mean_reward")}
        if self.s.eval_seeds and "auction" not in self.metrics:
            self.metrics["auction"] = {"eval": self.evaluate(auction=True)}
        self._save(self._snapshot() if "C" not in self.s.phases else self._c_start, final=True)
        return self.out

    def _tail_mean(self, key: str, n: int = 20) -> float:
        vals = [r[key] for r in self.log[-n:]]
        return float(np.mean(vals)) if vals else float("nan")

    # ---------------------------------------------------------------- offline phases
    def dataset(self) -> tuple[dict, dict[str, np.ndarray]]:
        """The offline dataset: ``--dataset`` or auction decisions collected on training seeds."""
        if self._data is None:
            s = self.s
            self._data = ds.for_training(
                s.dataset, self.slot_ids, with_changes(s.scenario, {"duration_s": s.collect_duration_s}),
                [collect_seed(s.seed, k) for k in range(s.collect_seeds)],
                self.out.with_name(f".{self.out.name}-collect.npz"), self.progress)
            head, a = self._data
            # the dataset holds the paper's observation; a policy with a clock sees each
            # decision's clock phase as well
            self._data = head, {**a, "obs": with_clock(a["obs"], a["time_s"], s.clock_period_s)}
        return self._data

    def _split(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        _, a = self.dataset()
        v = valid_rows(a)
        train, val = split_by_chain(a, validation=0.2, seed=self.s.seed)
        return a, train & v, val & v

    def _agreement(self, a: dict[str, np.ndarray], rows: np.ndarray) -> float:
        return agreement(self.actor, torch.as_tensor(a["obs"][rows]), torch.as_tensor(a["mask"][rows]),
                         torch.as_tensor(a["winner"][rows].astype(np.int64)))

    def phase_a(self) -> None:
        a, train, val = self._split()
        self.progress("phase", {"phase": "A", "rows": int(train.sum())})
        gen = torch.Generator().manual_seed(self.s.seed)
        log = train_bc(self.actor, a, train, winner_weights(a["winner"], len(self.slot_ids)), self.s.bc, gen)
        for e in log:
            self.offline_log.append({"phase": "A", **e})
        head = self.dataset()[0]
        self.metrics["A"] = {"teacher": head["scheduler"], "teacher_options": head.get("scheduler_options", {}),
                             "held_out_agreement": self._agreement(a, val),
                             "train_agreement": log[-1]["train_agreement"] if log else float("nan"),
                             "train_rows": int(train.sum()), "held_out_rows": int(val.sum())}
        self.progress("done", {"phase": "A", **self.metrics["A"]})

    def phase_b(self) -> None:
        a, train, val = self._split()
        self.progress("phase", {"phase": "B", "rows": int(train.sum())})
        if "A" not in self.done:  # AWR alone still needs observation statistics
            self.actor.norm.update(torch.as_tensor(a["obs"][train][a["mask"][train]]))
        gen = torch.Generator().manual_seed(self.s.seed + 1)
        log = train_awr(self.actor, self.learner.critic, self.learner.vnorm, a, train, self.s.awr, self.s.reward, gen)
        for i, (c, p) in enumerate(zip(log["critic_loss"], log["actor_loss"], strict=False)):
            self.offline_log.append({"phase": "B", "epoch": i, "critic_loss": c, "loss": p})
        self.metrics["B"] = {"held_out_agreement": self._agreement(a, val),
                             "critic_r2": log["critic_r2"][0], "weight_min": log["weight_min"][0],
                             "weight_max": log["weight_max"][0]}
        self.progress("done", {"phase": "B", **self.metrics["B"]})

    # ---------------------------------------------------------------- Phase C
    def phase_c(self) -> None:
        while True:
            self._c_start = self._snapshot()  # the state a resume replays this episode from
            if self.update >= self._target:
                return
            self._save(self._c_start)
            if not self._episode():
                return  # the target update was reached inside the episode

    def _episode(self) -> bool:
        """Run episode ``self.episode``; True when it reached its horizon."""
        e = self.episode
        act_rng = np.random.default_rng(phase_c_seed(self.s.seed, e))
        self._shuffle = torch.Generator().manual_seed(phase_c_seed(self.s.seed, e) + 1)
        sc = with_changes(self.s.scenario, {"duration_s": self.s.episode_s})
        holder: dict[str, Any] = {}

        def on_batch(rows: dict[str, np.ndarray], nxt_obs: np.ndarray, nxt_mask: np.ndarray) -> None:
            if self.update < self._target:
                self._ppo(rows, nxt_obs, nxt_mask)
                holder["sched"].refresh()
                if self.update >= self._target and not holder["stop"].triggered:
                    holder["stop"].succeed(False)

        sched = RolloutScheduler(self.actor, act_rng, self.s.ppo.decisions_per_update, on_batch,
                                 self.s.clock_period_s)
        world = World(sc, sched, phase_c_seed(self.s.seed, e), base_dir=sc.base_dir)
        sched.attach(TeamReward(world, self.s.reward))
        env = world.env
        stop = env.event()
        holder.update(sched=sched, stop=stop)

        def horizon():  # noqa: ANN202 - a SimPy process
            yield env.timeout(self.s.episode_s)
            if not stop.triggered:
                stop.succeed(True)

        env.process(horizon())
        self.progress("episode", {"episode": e, "seed": phase_c_seed(self.s.seed, e)})
        before = self.update
        env.run(until=stop)
        if stop.value and self.update == before:
            # the decision buffer starts empty in every episode: this would loop for ever
            raise ConfigError([f"--episode-s: an episode of {self.s.episode_s:g} s held "
                               f"{sched.stream.n} decisions, fewer than one update's "
                               f"{self.s.ppo.decisions_per_update} (--decisions-per-update)"])
        if stop.value:
            self.episode += 1
        return bool(stop.value)

    def _ppo(self, rows: dict[str, np.ndarray], nxt_obs: np.ndarray, nxt_mask: np.ndarray) -> None:
        """One PPO update on a batch of the fleet's decisions, then one dual step."""
        team = self.s.reward.value(rows["successes"], rows["misses"], rows["energy_j"].sum(-1))
        priced, losses = self.learner.update(rows, team, nxt_obs, nxt_mask, self._shuffle,
                                             (self.slot_ids, self.pipeline_names, self.host_ids))
        # for the log: the team reward less the constraints' prices (the prices before this step)
        row, measured = update_row(rows, team, priced, losses, update=self.update + 1, episode=self.episode,
                                   slot_ids=self.slot_ids, host_ids=self.host_ids,
                                   pipeline_names=self.pipeline_names, weights=self.s.reward, duals=self.duals)
        self.duals.step(self.s.ppo, *measured)
        self.update += 1
        self.log.append(row)
        self.learner.keep(self.log, self.update)
        self.progress("update", row)

    # ---------------------------------------------------------------- evaluation
    def evaluate(self, auction: bool = False) -> dict[str, dict[str, float]]:
        """Held-out evaluation with deterministic bids: per host the mean success rate (%), per
        pipeline name the success rate of its frames over every host (%), and per device the
        mean compute power (W, the energy constraints' measure), over the seeds. The seeds run
        as independent runs on ``eval_jobs`` processes or on Ray (``backend``)."""
        if not self.s.eval_seeds:
            return {}
        sc = with_changes(self.s.scenario, {"duration_s": self.s.eval_duration_s})
        fast = None if auction else NumpyActor(self.actor)
        tasks = [EvalTask(sc, seed, fast, tuple(self.profiles), self.s.clock_period_s) for seed in self.s.eval_seeds]
        out = held_out(tasks, jobs=self.s.eval_jobs, backend=self.s.backend, ray_address=self.s.ray_address)
        self.progress("eval", {"who": "auction" if auction else "policy", **out})
        return out

    # ---------------------------------------------------------------- checkpoints
    def _snapshot(self) -> dict[str, Any]:
        learner = self.learner.state()
        return copy.deepcopy({
            "state_version": STATE_VERSION, "identity": self.s.identity(), "done": list(self.done),
            "update": self.update, "episode": self.episode, "log_len": len(self.log),
            # the log itself, exact: log.csv rounds to 9 digits, and a resume that read it back
            # would carry the rounding into what it computes from the log
            "log": self.log,
            "offline_log": self.offline_log, "metrics": self.metrics,
            **{k: learner[k] for k in ("actor", "critic", "value_norm", "optimizers", "cost_critic",
                                       "cost_value_norm", "kept", "duals")},
            "torch_rng": torch.get_rng_state()})

    def _resume(self) -> None:
        st = read_state(self.out, self.s.identity())
        self.done = list(st["done"])
        self.update, self.episode = int(st["update"]), int(st["episode"])
        self.offline_log = list(st["offline_log"])
        self.metrics = dict(st["metrics"])
        self.learner.load(st)
        torch.set_rng_state(st["torch_rng"])
        self.log = read_log(st, self.out)
        self.progress("resume", {"update": self.update, "episode": self.episode, "done": self.done})

    def card(self) -> dict[str, Any]:
        s = self.s
        return {"cohortsim_version": __version__, "scenario": s.scenario.name,
                "protocol_offer": s.scenario.protocol.offer,
                "scenario_fingerprint": fingerprint(s.scenario), "profiles": self.profiles,
                **({"clock_period_s": s.clock_period_s} if s.clock_period_s is not None else {}),
                "slots": self.slot_ids, "phases": [p for p in PHASES if p in self.done or
                                                    (p == "C" and self.update > 0)],
                "updates": self.update, "episodes": self.episode, "seed": s.seed,
                "settings": {k: v for k, v in s.identity().items() if k != "scenario"},
                "eval_seeds": list(s.eval_seeds), "eval_duration_s": s.eval_duration_s,
                "held_out": self.metrics, "command": s.command,
                "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}

    def _teacher(self) -> str | None:
        """The scheduler whose decisions Phase A cloned (the card's ``held_out.A.teacher``, kept
        across a resume), for the figures; None without Phase A."""
        name = self.metrics.get("A", {}).get("teacher")
        return "the auction" if name == "auction" else name

    def _save(self, state: dict[str, Any], final: bool = False) -> None:
        extra = {STATE_FILE: state_bytes(state), "log.csv": csv_bytes(self.log),
                 "offline.csv": csv_bytes(self.offline_log)}
        if final:
            from cohortsim.plots.training import training_figures  # matplotlib: figures only

            d = self.duals
            extra.update(training_figures(self.log, self.offline_log, self.slot_ids, {
                "miss_limit": d.miss_limit, "pipeline_miss_limit": d.pipeline_miss_limit,
                "energy_limit_w": d.energy_limit_w, "host_miss_limit": d.host_miss_limit},
                teacher=self._teacher()))
        card = self.card()
        if not final:  # the card of an interrupted run says so
            card["in_progress"] = True
        save_policy(self.out, self.actor, card, self.learner.critic, extra)
        self.progress("checkpoint", {"update": self.update, "final": final})



def _check(settings: TrainSettings) -> None:
    """The settings' own errors, before anything is built or written."""
    bad = [p for p in settings.phases if p not in PHASES]
    if bad or not settings.phases:
        raise ConfigError([f"--phases: {','.join(bad) or 'nothing'} is not a subset of A,B,C"])
    overlap = set(settings.eval_seeds) & (
        {collect_seed(settings.seed, k) for k in range(settings.collect_seeds)}
        | {phase_c_seed(settings.seed, e) for e in range(5_000)})
    if overlap:
        raise ConfigError([f"--eval-seeds: {sorted(overlap)} are training seeds"])
    if settings.clock_period_s is not None and not settings.clock_period_s > 0:
        raise ConfigError([f"--clock-period: must be > 0 s, got {settings.clock_period_s:g}"])
