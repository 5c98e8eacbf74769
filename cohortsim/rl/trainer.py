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
import csv
import io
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
from cohortsim.rl.awr import AWRConfig, states, train_awr
from cohortsim.rl.bc import BCConfig, agreement, train_bc
from cohortsim.rl.checkpoint import save_policy
from cohortsim.rl.dataset import split_by_chain, valid_rows, winner_weights
from cohortsim.rl.evaluation import EvalTask, held_out
from cohortsim.rl.mappo import (
    Duals,
    PPOConfig,
    combined_advantage,
    ppo_update,
    violation,
    window_score,
)
from cohortsim.rl.networks import Critic, NumpyActor, RunningNorm, SharedActor
from cohortsim.rl.returns import gae_stream, time_discounts
from cohortsim.rl.reward import RewardWeights, TeamReward
from cohortsim.rl.rollout import RolloutScheduler
from cohortsim.rl.spec import AGENT_DIM, AGENT_FIELDS, global_state, state_dim

STATE_VERSION = 3  # 3: cost critics, PID duals, the kept (best-feasible) actor
PHASES = ("A", "B", "C")
KEEP_WINDOW = 10  # updates whose mean the best-feasible checkpoint is judged on
STATE_FILE = "train_state.pt"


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


def _csv(rows: list[dict[str, Any]]) -> bytes:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue().encode()


class Trainer:
    """One training run writing to ``out``; ``progress(kind, info)`` reports as it goes."""

    def __init__(self, settings: TrainSettings, out: Path,
                 progress: Callable[[str, dict[str, Any]], None] | None = None) -> None:
        bad = [p for p in settings.phases if p not in PHASES]
        if bad or not settings.phases:
            raise ConfigError([f"--phases: {','.join(bad) or 'nothing'} is not a subset of A,B,C"])
        overlap = set(settings.eval_seeds) & (
            {collect_seed(settings.seed, k) for k in range(settings.collect_seeds)}
            | {phase_c_seed(settings.seed, e) for e in range(5_000)})
        if overlap:
            raise ConfigError([f"--eval-seeds: {sorted(overlap)} are training seeds"])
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
        self.actor = SharedActor(AGENT_DIM, settings.hidden)
        self.critic = Critic(state_dim(len(self.slot_ids)), settings.hidden)
        self.vnorm = RunningNorm(1)
        self.duals = Duals(dict(settings.energy_limit_w), settings.miss_limit,
                           dict(settings.pipeline_miss_limit), dict(settings.host_miss_limit))
        # one value head per constraint (PPO-Lagrangian's cost critics); none when unconstrained
        k = len(self.duals.keys())
        self.cost_critic = Critic(state_dim(len(self.slot_ids)), settings.hidden, heads=k) if k else None
        self.cost_vnorm = RunningNorm(max(k, 1))
        self.opts = (torch.optim.Adam(self.actor.parameters(), lr=settings.ppo.actor_lr),
                     torch.optim.Adam(self.critic.parameters(), lr=settings.ppo.critic_lr),
                     *([torch.optim.Adam(self.cost_critic.parameters(), lr=settings.ppo.critic_lr)]
                       if self.cost_critic is not None else []))
        self.kept: dict[str, Any] | None = None  # the best-feasible actor so far (``_keep``)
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
            if self.kept is not None:  # the policy is the best-feasible window's actor
                self.actor.load_state_dict(self.kept["actor"])
            self.metrics["C"] = {"updates": self.update, "eval": self.evaluate(),
                                 "kept": None if self.kept is None else
                                 {k: self.kept[k] for k in ("update", "violation", "mean_reward")},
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
            if self.s.dataset:
                try:
                    head, a = ds.load(Path(self.s.dataset))
                except (OSError, ValueError, KeyError) as exc:
                    raise ConfigError([f"--dataset: cannot read {self.s.dataset} ({exc})"]) from None
                if head.get("observation_fields") != list(AGENT_FIELDS):
                    raise ConfigError(["--dataset: observation_fields do not match this cohortsim's spec"])
                if [x["id"] for x in head["slots"]] != self.slot_ids:
                    raise ConfigError([f"--dataset: its device slots {[x['id'] for x in head['slots']]} "
                                       f"are not the scenario's {self.slot_ids}"])
            else:
                sc = with_changes(self.s.scenario, {"duration_s": self.s.collect_duration_s})
                parts = []
                for k in range(self.s.collect_seeds):
                    seed = collect_seed(self.s.seed, k)
                    self.progress("collect", {"seed": seed, "k": k, "of": self.s.collect_seeds})
                    parts.append(ds.collect_run(sc, "auction", seed))
                buf = self.out.with_name(f".{self.out.name}-collect.npz")
                head = ds.save(buf, parts)
                head, a = ds.load(buf)
                buf.unlink()
            self._data = (head, a)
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
        self.metrics["A"] = {"held_out_agreement": self._agreement(a, val),
                             "train_agreement": log[-1]["train_agreement"] if log else float("nan"),
                             "train_rows": int(train.sum()), "held_out_rows": int(val.sum())}
        self.progress("done", {"phase": "A", **self.metrics["A"]})

    def phase_b(self) -> None:
        a, train, val = self._split()
        self.progress("phase", {"phase": "B", "rows": int(train.sum())})
        if "A" not in self.done:  # AWR alone still needs observation statistics
            self.actor.norm.update(torch.as_tensor(a["obs"][train][a["mask"][train]]))
        gen = torch.Generator().manual_seed(self.s.seed + 1)
        log = train_awr(self.actor, self.critic, self.vnorm, a, train, self.s.awr, self.s.reward, gen)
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

        sched = RolloutScheduler(self.actor, act_rng, self.s.ppo.decisions_per_update, on_batch)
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
        cfg = self.s.ppo
        team = self.s.reward.value(rows["successes"], rows["misses"], rows["energy_j"].sum(-1))
        s = torch.as_tensor(states(rows))
        s_next = torch.as_tensor(global_state(list(nxt_obs), list(nxt_mask))).unsqueeze(0)
        self.critic.norm.update(s)
        adv, ret, costs, ret_c, cost_part = self._advantages(rows, team, s, torch.cat([s, s_next]))
        batch = {"obs": torch.as_tensor(rows["obs"]), "mask": torch.as_tensor(rows["mask"]),
                 "winner": torch.as_tensor(rows["winner"]), "logp": torch.as_tensor(rows["logp"], dtype=torch.float32),
                 "host": torch.as_tensor(rows["host"]),
                 "adv": torch.as_tensor(adv, dtype=torch.float32),
                 "ret": torch.as_tensor(ret, dtype=torch.float64),
                 "ret_c": torch.as_tensor(ret_c, dtype=torch.float64), "state": s}
        logs = ppo_update(self.actor, self.critic, self.vnorm, self.opts, batch, cfg, self._shuffle,
                          self.slot_ids, cost_part)
        # for the log: the team reward less the constraints' prices (the prices before this step)
        row, measured = self._log_row(rows, team, team - costs @ self.duals.lambdas(), logs)
        self.duals.step(cfg, *measured)
        self.update += 1
        self.log.append(row)
        self._keep()
        self.progress("update", row)

    def _advantages(self, rows: dict[str, np.ndarray], team: np.ndarray, s: torch.Tensor,
                    s_all: torch.Tensor) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
        """GAE of the reward and of each constraint's cost, combined at the current prices:
        (advantage, reward returns, costs, cost returns, the cost critic and its normaliser)."""
        cfg = self.s.ppo
        discount = None if cfg.horizon_s is None else time_discounts(rows["time_s"], cfg.horizon_s)
        with torch.no_grad():
            v = self._values(self.critic, self.vnorm, s_all)
        adv_r, ret = gae_stream(team, v[:-1], float(v[-1]), cfg.gamma, cfg.lam, discount)
        self.vnorm.update(torch.as_tensor(ret).unsqueeze(-1))
        costs = self.duals.costs(rows, self.slot_ids, self.pipeline_names, self.host_ids)
        adv_c = np.zeros_like(costs)
        ret_c = np.zeros_like(costs)
        cost_part = None
        if self.cost_critic is not None:
            self.cost_critic.norm.update(s)
            with torch.no_grad():
                vc = self._values(self.cost_critic, self.cost_vnorm, s_all)
            for i in range(costs.shape[1]):
                adv_c[:, i], ret_c[:, i] = gae_stream(costs[:, i], vc[:-1, i], float(vc[-1, i]), cfg.gamma,
                                                      cfg.lam, discount)
            self.cost_vnorm.update(torch.as_tensor(ret_c))
            cost_part = (self.cost_critic, self.cost_vnorm)
        return combined_advantage(adv_r, adv_c, self.duals.lambdas()), ret, costs, ret_c, cost_part

    def _log_row(self, rows: dict[str, np.ndarray], team: np.ndarray, r: np.ndarray,
                 logs: dict[str, float]) -> tuple[dict[str, Any], tuple[Any, ...]]:
        """The update's log row, and the constraints measured over the batch's window (the
        duals' step arguments: power per device, the miss share, per pipeline, per host)."""
        w = self.s.reward
        t = rows["time_s"]
        span = max(float(t[-1] - t[0]), 1e-9)
        energy_w = {k: float(rows["energy_j"][:, i].sum()) / span for i, k in enumerate(self.slot_ids)}
        ok, miss = float(rows["successes"].sum()), float(rows["misses"].sum())
        resolved = ok + miss
        success = ok / resolved if resolved else float("nan")
        row: dict[str, Any] = {"update": self.update + 1, "episode": self.episode, "sim_time_s": float(t[-1]),
                               "decisions": len(r), "frames": int(resolved),
                               "mean_reward": float(team.sum()) / span,
                               "mean_penalty": float((team - r).sum()) / span,
                               "success_rate": success, "miss_rate": 1.0 - success}
        host_miss = {}
        for j, k in enumerate(self.host_ids):  # the paper's per-robot reward: the frames it hosts
            h_ok, h_miss = rows["host_ok"][:, j].sum(), rows["host_miss"][:, j].sum()
            row[f"mean_reward_{k}"] = float(h_ok - w.deadline * h_miss) / span
            row[f"success_rate_{k}"] = float(h_ok / max(h_ok + h_miss, 1.0))
            host_miss[k] = float(h_miss / (h_ok + h_miss)) if h_ok + h_miss else float("nan")
        pipe_miss = {}
        for j, k in enumerate(self.pipeline_names):
            p_ok, p_miss = rows["pipe_ok"][:, j].sum(), rows["pipe_miss"][:, j].sum()
            pipe_miss[k] = float(p_miss / (p_ok + p_miss)) if p_ok + p_miss else float("nan")
            row[f"success_rate_{k}"] = 1.0 - pipe_miss[k]
        row.update(logs)
        for k in self.slot_ids:
            row[f"energy_w_{k}"] = energy_w[k]
        for k, lam in self.duals.energy.items():
            row[f"lambda_energy_{k}"] = lam
        row["lambda_deadline"] = self.duals.deadline
        for k, lam in self.duals.pipeline.items():
            row[f"lambda_miss_{k}"] = lam
        for k, lam in self.duals.host.items():
            row[f"lambda_host_{k}"] = lam
        return row, (energy_w, 1.0 - success if resolved else float("nan"), pipe_miss, host_miss)

    @staticmethod
    def _values(critic: Critic, vnorm: RunningNorm, s: torch.Tensor) -> np.ndarray:
        """The critic's values of ``s`` in return units (de-normalised); (n,) or (n, heads)."""
        return (critic(s).to(torch.float64) * torch.sqrt(vnorm.var + 1e-8) + vnorm.mean).numpy()

    def _keep(self) -> None:
        """Keep the actor of the best window of ``KEEP_WINDOW`` updates so far: feasible
        before infeasible, then the higher team reward, or the smaller violation. The policy
        folder gets this actor, not necessarily the last one."""
        if len(self.log) < KEEP_WINDOW:
            return
        window = self.log[-KEEP_WINDOW:]
        score = window_score(self.duals, window)
        if self.kept is None or score > tuple(self.kept["score"]):
            self.kept = {"score": list(score), "update": self.update, "violation": violation(self.duals, window),
                         "mean_reward": float(np.mean([r["mean_reward"] for r in window])),
                         "actor": copy.deepcopy(self.actor.state_dict())}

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
        tasks = [EvalTask(sc, seed, fast, tuple(self.profiles)) for seed in self.s.eval_seeds]
        out = held_out(tasks, jobs=self.s.eval_jobs, backend=self.s.backend, ray_address=self.s.ray_address)
        self.progress("eval", {"who": "auction" if auction else "policy", **out})
        return out

    # ---------------------------------------------------------------- checkpoints
    def _snapshot(self) -> dict[str, Any]:
        return copy.deepcopy({
            "state_version": STATE_VERSION, "identity": self.s.identity(), "done": list(self.done),
            "update": self.update, "episode": self.episode, "log_len": len(self.log),
            # the log itself, exact: log.csv rounds to 9 digits, and a resume that read it back
            # would carry the rounding into what it computes from the log
            "log": self.log,
            "offline_log": self.offline_log, "metrics": self.metrics,
            "actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
            "value_norm": self.vnorm.state_dict(),
            "optimizers": [o.state_dict() for o in self.opts],
            "cost_critic": self.cost_critic.state_dict() if self.cost_critic is not None else {},
            "cost_value_norm": self.cost_vnorm.state_dict(), "kept": self.kept,
            "duals": self.duals.state(), "torch_rng": torch.get_rng_state()})

    def _restore(self, st: dict[str, Any]) -> None:
        self.done = list(st["done"])
        self.update, self.episode = int(st["update"]), int(st["episode"])
        self.offline_log = list(st["offline_log"])
        self.metrics = dict(st["metrics"])
        self.actor.load_state_dict(st["actor"])
        self.critic.load_state_dict(st["critic"])
        self.vnorm.load_state_dict(st["value_norm"])
        if self.cost_critic is not None:
            self.cost_critic.load_state_dict(st["cost_critic"])
        self.cost_vnorm.load_state_dict(st["cost_value_norm"])
        self.kept = st["kept"]
        for o, o_state in zip(self.opts, st["optimizers"], strict=True):
            o.load_state_dict(o_state)
        self.duals.load(st["duals"])
        torch.set_rng_state(st["torch_rng"])

    def _resume(self) -> None:
        path = self.out / STATE_FILE
        if not path.is_file():
            raise ConfigError([f"--resume: no {STATE_FILE} in {self.out}"])
        try:
            st = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
            raise ConfigError([f"--resume: {path} is not a training state ({exc.__class__.__name__})"]) from None
        if st.get("state_version") != STATE_VERSION:
            raise ConfigError([f"--resume: {path}: state_version {st.get('state_version')!r} is not {STATE_VERSION}"])
        if st["identity"] != self.s.identity():
            diff = sorted(k for k in set(st["identity"]) | set(self.s.identity())
                          if st["identity"].get(k) != self.s.identity().get(k))
            raise ConfigError([f"--resume: the run in {self.out} was made with different settings ({', '.join(diff)})"])
        self._restore(st)
        log_path = self.out / "log.csv"
        if "log" in st:
            self.log = [dict(r) for r in st["log"]]
        elif log_path.is_file():  # a state written before the log was kept in it
            with log_path.open(newline="") as f:
                rows = list(csv.DictReader(f))[: int(st["log_len"])]
            self.log = [{k: _num(v, log_path, n, k) for k, v in r.items()} for n, r in enumerate(rows, start=2)]
        if len(self.log) != int(st["log_len"]):
            raise ConfigError([f"--resume: {log_path} has fewer rows than the training state"])
        self.progress("resume", {"update": self.update, "episode": self.episode, "done": self.done})

    def card(self) -> dict[str, Any]:
        s = self.s
        return {"cohortsim_version": __version__, "scenario": s.scenario.name,
                "protocol_offer": s.scenario.protocol.offer,
                "scenario_fingerprint": fingerprint(s.scenario), "profiles": self.profiles,
                "slots": self.slot_ids, "phases": [p for p in PHASES if p in self.done or
                                                    (p == "C" and self.update > 0)],
                "updates": self.update, "episodes": self.episode, "seed": s.seed,
                "settings": {k: v for k, v in s.identity().items() if k != "scenario"},
                "eval_seeds": list(s.eval_seeds), "eval_duration_s": s.eval_duration_s,
                "held_out": self.metrics, "command": s.command,
                "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}

    def _save(self, state: dict[str, Any], final: bool = False) -> None:
        buf = io.BytesIO()
        torch.save(state, buf)
        extra = {STATE_FILE: buf.getvalue(), "log.csv": _csv(self.log),
                 "offline.csv": _csv(self.offline_log)}
        if final:
            from cohortsim.plots.training import training_figures  # matplotlib: figures only

            d = self.duals
            extra.update(training_figures(self.log, self.offline_log, self.slot_ids, {
                "miss_limit": d.miss_limit, "pipeline_miss_limit": d.pipeline_miss_limit,
                "energy_limit_w": d.energy_limit_w, "host_miss_limit": d.host_miss_limit}))
        card = self.card()
        if not final:  # the card of an interrupted run says so
            card["in_progress"] = True
        save_policy(self.out, self.actor, card, self.critic, extra)
        self.progress("checkpoint", {"update": self.update, "final": final})


def _num(v: str, path: Path, line: int, column: str) -> int | float:
    """A log.csv cell as the number it was; anything else means the file was edited."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError([f"--resume: {path}: line {line}, {column}: {str(v)[:20]!r} is not a number "
                           "(the log was edited; train afresh with --force)"]) from None
    return int(f) if f.is_integer() and "." not in v and "e" not in v.lower() else f

