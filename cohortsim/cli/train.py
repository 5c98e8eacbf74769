"""``cohortsim train``: the hybrid-RL trainer (Phase A BC, Phase B AWR, Phase C MAPPO-Lagrangian)."""

from __future__ import annotations

import os
import shlex
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cohortsim.cli import (
    SET_HELP,
    BackendOption,
    RayAddressOption,
    app,
    apply_sets,
    check_backend_flag,
    reports_interrupts,
)
from cohortsim.cli.progress import RunProgress
from cohortsim.config.loading import load_scenario
from cohortsim.core import atomic
from cohortsim.core.workers import Interrupted

if TYPE_CHECKING:
    from cohortsim.config.scenario import Scenario


def parse_limits(text: str | None) -> dict[str, float]:
    """``husky=125,spot=200`` -> {"husky": 125.0, "spot": 200.0}."""
    out: dict[str, float] = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        key, sep, val = part.partition("=")
        try:
            w = float(val)
        except ValueError:
            w = float("nan")
        if not sep or not key.strip() or not (0 < w < float("inf")):
            raise typer.BadParameter(f"--energy-limit-w: {part.strip()!r} is not DEVICE=WATTS with WATTS > 0")
        out[key.strip()] = w
    return out


def parse_eval_seeds(text: str) -> tuple[int, ...]:
    if text.strip().lower() in ("", "none"):
        return ()
    try:
        seeds = tuple(int(x) for x in text.split(","))
    except ValueError:
        raise typer.BadParameter(f"--eval-seeds must be a comma list of integers or 'none' (got {text!r})") from None
    if any(s < 0 for s in seeds):
        raise typer.BadParameter("--eval-seeds must be >= 0")
    return seeds


class _Progress:
    """Rich progress: one bar per phase, a line per milestone."""

    def __init__(self, updates: int, quiet: bool) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.console = Console(stderr=True, quiet=quiet)
        self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("{task.fields[info]}"), TimeElapsedColumn(), TextColumn("ETA"),
                            TimeRemainingColumn(), console=self.console,
                            transient=False)
        self.updates = updates
        self.task: Any = None
        # not on a terminal (a CI log) the bar is not drawn: a plain line every few seconds
        self.plain = RunProgress("Phase C", updates, unit="updates") \
            if not self.console.is_terminal and not quiet else None
        self.plain_begun = False

    def __enter__(self) -> _Progress:
        self.bar.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.__exit__(*exc)

    def __call__(self, kind: str, info: dict[str, Any]) -> None:
        log = self.bar.console.print
        if kind == "collect":
            log(f"collecting auction decisions: seed {info['seed']} ({info['k'] + 1}/{info['of']})")
        elif kind == "phase":
            log(f"Phase {info['phase']} on {info['rows']} decisions")
        elif kind == "done":
            extra = ", ".join(f"{k} {v:.3f}" for k, v in info.items() if isinstance(v, float))
            log(f"Phase {info['phase']} done: {extra}")
        elif kind == "eval":
            log(f"held-out ({info['who']}): success " + ", ".join(f"{h} {v:.1f} %" for h, v in info["success"].items())
                + " (" + ", ".join(f"{p} {v:.1f} %" for p, v in info.get("pipeline_success", {}).items())
                + "); compute " + ", ".join(f"{d} {w:.0f} W" for d, w in info["compute_w"].items()))
        elif kind == "resume":
            log(f"resuming at update {info['update']} (episode {info['episode']}; done: {info['done'] or 'none'})")
        elif kind == "update":
            if self.plain is not None:
                if not self.plain_begun:  # the updates before a resume do not set the rate
                    self.plain.update(info["update"] - 1)
                    self.plain_begun = True
                self.plain.update(info["update"], f"team reward {info['mean_reward']:+.2f}/s, "
                                                  f"success {info['success_rate']:.2f}")
                return
            if self.task is None:
                self.task = self.bar.add_task("Phase C", total=self.updates, completed=info["update"] - 1, info="")
            self.bar.update(self.task, completed=info["update"],
                            info=f"team reward {info['mean_reward']:+.2f}/s  success {info['success_rate']:.2f}")


@app.command()
@reports_interrupts
def train(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    out: Annotated[Path, typer.Option(help="Policy folder to write (e.g. policies/NAME).")] = ...,  # type: ignore[assignment]
    phases: Annotated[str, typer.Option(help="Comma list of phases to run, in order: A (BC), B (AWR), C (MAPPO).")] = "A,B,C",
    dataset: Annotated[Path | None, typer.Option(help="Offline dataset from `cohortsim collect` (default: collect one on training seeds).")] = None,
    updates: Annotated[int, typer.Option(help="Phase C updates (one per --decisions-per-update decisions of the fleet).")] = 300,
    decisions_per_update: Annotated[int, typer.Option(help="Phase C batch: the fleet's stage decisions per PPO update.")] = 2048,
    dual_lr: Annotated[float, typer.Option(help="K_i of the PID Lagrangian duals: the integral gain (alone, the step of plain dual ascent), per update.")] = 0.2,
    dual_kp: Annotated[float, typer.Option(help="K_p of the PID duals: the price of the current violation (0 with --dual-kd 0 and --dual-cap inf: plain dual ascent).")] = 5.0,
    dual_kd: Annotated[float, typer.Option(help="K_d of the PID duals, on a violation's rise.")] = 0.0,
    dual_cap: Annotated[float, typer.Option(help="The largest value a dual may take ('inf': no cap).")] = 10.0,
    horizon_s: Annotated[float, typer.Option(help="Phase C: discount by simulated time, exp(-dt / HORIZON) between decisions, s (SAM's outcomes land seconds after the decision; 0.99 per decision, about 41 a second, would look 0.4 s ahead).")] = 5.0,
    actor_lr: Annotated[float, typer.Option(help="Phase C: the actor's Adam step size.")] = 3e-4,
    entropy: Annotated[float, typer.Option(help="Phase C: the weight of the entropy bonus in the actor's loss (0: none).")] = 0.01,
    clock_period: Annotated[float | None, typer.Option(help="A what-if, not the paper's observation: the actor also sees the clock's phase in this period, s (sin and cos), so bids can take turns. Default: no clock.")] = None,
    seed: Annotated[int, typer.Option(help="Root seed of the whole run (networks, data, episodes).")] = 0,
    resume: Annotated[bool, typer.Option("--resume", help="Continue the run in --out exactly where its last checkpoint left it.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing policy in --out.")] = False,
    episode_s: Annotated[float | None, typer.Option(help="Simulated seconds per Phase C episode, a fresh world each (default: the scenario's duration, one whole mission).")] = None,
    collect_seeds: Annotated[int, typer.Option(help="Auction runs to collect when no --dataset is given.")] = 2,
    collect_duration: Annotated[float, typer.Option(help="Simulated seconds per collected run.")] = 600.0,
    energy_limit_w: Annotated[str | None, typer.Option(help="Per-device mean compute power limits, DEVICE=W,... (default: the scenario's constraints).")] = None,
    miss_limit: Annotated[float | None, typer.Option(help="Largest deadline-miss share (default: the scenario's constraints).")] = None,
    eval_seeds: Annotated[str, typer.Option(help="Held-out seeds for the card's success metrics, comma list or 'none'.")] = "0,1,2",
    eval_duration: Annotated[float | None, typer.Option(help="Simulated seconds per held-out evaluation run (default: the scenario's duration).")] = None,
    bc_epochs: Annotated[int, typer.Option(help="Phase A epochs.")] = 30,
    awr_epochs: Annotated[int, typer.Option(help="Phase B critic and actor epochs.")] = 10,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress output.")] = False,
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    jobs: Annotated[int | None, typer.Option(help="Processes for the held-out evaluation runs (default: the core count); training itself is one process.", min=1)] = None,
    backend: BackendOption = "local",
    ray_address: RayAddressOption = None,
) -> None:
    """Train the hybrid-RL policy: behaviour cloning, AWR, then MAPPO with Lagrangian duals."""
    from cohortsim.rl.trainer import PHASES  # torch: only for training

    check_backend_flag(backend)

    _check_positive({"--episode-s": episode_s, "--collect-duration": collect_duration,
                     "--eval-duration": eval_duration, "--dual-lr": dual_lr, "--horizon-s": horizon_s,
                     "--clock-period": clock_period, "--actor-lr": actor_lr})
    _check_duals({"--dual-kp": dual_kp, "--dual-kd": dual_kd, "--entropy": entropy}, dual_cap)
    wanted = _phases(phases, PHASES)
    _check_at_least({"--updates": (updates, 0), "--seed": (seed, 0), "--collect-seeds": (collect_seeds, 1),
                     "--bc-epochs": (bc_epochs, 1), "--awr-epochs": (awr_epochs, 1),
                     "--decisions-per-update": (decisions_per_update, 8)})
    if miss_limit is not None and not (0 <= miss_limit <= 1):
        raise typer.BadParameter(f"--miss-limit must be in [0, 1] (got {miss_limit:g})")
    _check_files(out, dataset, resume, force)
    sc = apply_sets(load_scenario(scenario), set_)
    settings = _settings(
        sc, wanted, _energy_limits(sc, energy_limit_w), seed=seed, dataset=dataset,
        collect_seeds=collect_seeds, collect_duration=collect_duration, updates=updates,
        episode_s=episode_s, miss_limit=miss_limit, eval_seeds=eval_seeds, eval_duration=eval_duration,
        bc_epochs=bc_epochs, awr_epochs=awr_epochs, decisions_per_update=decisions_per_update,
        dual_lr=dual_lr, dual_kp=dual_kp, dual_kd=dual_kd, dual_cap=dual_cap, horizon_s=horizon_s)
    settings = replace(settings, eval_jobs=jobs or os.cpu_count(), backend=backend, ray_address=ray_address,
                       clock_period_s=clock_period, ppo=replace(settings.ppo, actor_lr=actor_lr, entropy=entropy))
    trainer = _run(settings, out, updates, quiet, resume)
    _print_results(trainer, out)


def _check_duals(gains: dict[str, float], dual_cap: float) -> None:
    """The PID gains (and the entropy weight) must be finite numbers >= 0, the cap a number > 0
    (inf: no cap)."""
    for name, value in gains.items():
        if not (0 <= value < float("inf")):
            raise typer.BadParameter(f"{name} must be a finite number >= 0 (got {value:g})")
    if not dual_cap > 0:  # inf is allowed: no cap
        raise typer.BadParameter(f"--dual-cap must be > 0 or inf (got {dual_cap:g})")


def _check_at_least(counts: dict[str, tuple[int, int]]) -> None:
    """Each count flag must be at least its lower bound (flag -> (value, bound))."""
    for name, (n, low) in counts.items():
        if n < low:
            raise typer.BadParameter(f"{name} must be >= {low} (got {n})")


def _energy_limits(sc: Scenario, text: str | None) -> dict[str, float]:
    """The scenario's compute power limits with ``--energy-limit-w`` over them, each a device of the fleet."""
    limits = dict(sc.constraints.energy_w)
    limits.update(parse_limits(text))
    ids = [m.id for m in sc.fleet]
    unknown = [k for k in limits if k not in ids]
    if unknown:
        raise typer.BadParameter(f"--energy-limit-w: unknown device {unknown[0]!r} (fleet: {', '.join(ids)})")
    return limits


def _settings(sc: Scenario, wanted: tuple[str, ...], limits: dict[str, float], *,
              seed: int, dataset: Path | None, collect_seeds: int, collect_duration: float, updates: int,
              episode_s: float | None, miss_limit: float | None, eval_seeds: str,
              eval_duration: float | None, bc_epochs: int, awr_epochs: int, decisions_per_update: int,
              dual_lr: float, dual_kp: float, dual_kd: float, dual_cap: float,
              horizon_s: float) -> Any:  # noqa: ANN401 - rl.trainer.TrainSettings (torch)
    """The trainer's settings: the flags, with the scenario's duration and constraints where a flag is not given."""
    from cohortsim.rl.awr import AWRConfig  # torch: only for training
    from cohortsim.rl.bc import BCConfig  # torch: only for training
    from cohortsim.rl.mappo import PPOConfig  # torch: only for training
    from cohortsim.rl.trainer import TrainSettings  # torch: only for training

    return TrainSettings(
        scenario=sc, seed=seed, phases=wanted, dataset=str(dataset) if dataset else None,
        collect_seeds=collect_seeds, collect_duration_s=collect_duration, updates=updates,
        episode_s=episode_s if episode_s is not None else sc.duration_s, energy_limit_w=limits,
        miss_limit=miss_limit if miss_limit is not None else sc.constraints.deadline_miss_rate,
        pipeline_miss_limit=dict(sc.constraints.pipeline_miss_rate),
        host_miss_limit=dict(sc.constraints.host_miss_rate),
        eval_seeds=parse_eval_seeds(eval_seeds),
        eval_duration_s=eval_duration if eval_duration is not None else sc.duration_s,
        bc=BCConfig(epochs=bc_epochs), awr=AWRConfig(critic_epochs=awr_epochs, actor_epochs=awr_epochs),
        ppo=PPOConfig(decisions_per_update=decisions_per_update, dual_lr=dual_lr, dual_kp=dual_kp,
                      dual_kd=dual_kd, dual_cap=dual_cap, horizon_s=horizon_s),
        command=atomic.command_line())


def _run(settings: Any, out: Path, updates: int, quiet: bool, resume: bool) -> Any:  # noqa: ANN401 - rl.trainer's TrainSettings, Trainer (torch)
    """Run the trainer under its progress display; Ctrl-C says what is kept and how to resume."""
    from cohortsim.rl.trainer import Trainer  # torch: only for training

    with _Progress(updates, quiet) as progress:
        trainer = Trainer(settings, out, progress)
        try:
            trainer.run(resume=resume)
        except KeyboardInterrupt:
            again = shlex.join(["cohortsim", *[a for a in sys.argv[1:] if a not in ("--resume", "--force")],
                                "--resume"])
            kept = (f"the last checkpoint in {out} is kept; resume with: {again}"
                    if (out / "train_state.pt").is_file() else f"no checkpoint was written yet in {out}")
            raise Interrupted(trainer.update, updates, kept, unit="updates") from None
    return trainer


def _check_positive(values: dict[str, float | None]) -> None:
    """Each flag given must be a finite number > 0."""
    for name, value in values.items():
        if value is not None and not (0 < value < float("inf")):
            raise typer.BadParameter(f"{name} must be a finite number > 0 (got {value:g})")


def _phases(text: str, known: tuple[str, ...]) -> tuple[str, ...]:
    """``--phases``: distinct known phases, returned in the order they run."""
    wanted = tuple(p.strip().upper() for p in text.split(",") if p.strip())
    if not wanted or any(p not in known for p in wanted) or len(set(wanted)) != len(wanted):
        raise typer.BadParameter(f"--phases must be a comma list of distinct A, B, C (got {text!r})")
    return tuple(p for p in known if p in wanted)


def _check_files(out: Path, dataset: Path | None, resume: bool, force: bool) -> None:
    """The dataset exists; a resume has a state to resume; a new run starts in an empty folder."""
    if dataset is not None and not dataset.is_file():
        raise typer.BadParameter(f"--dataset: no file {dataset}")
    if resume and not (out / "train_state.pt").is_file():
        raise typer.BadParameter(f"--resume: {out} holds no training state (train_state.pt)")
    if not resume and out.exists() and any(out.iterdir()) and not force:
        raise typer.BadParameter(f"--out {out} exists and is not empty; pass --resume to continue it or --force to replace it")


def _print_results(trainer: Any, out: Path) -> None:  # noqa: ANN401 - rl.trainer.Trainer (torch)
    """What the run wrote, and each phase's held-out success and compute power."""
    m = trainer.metrics
    typer.echo(f"wrote {out}: phases {','.join(trainer.card()['phases'])}, {trainer.update} updates")
    for who in ("A", "B", "C", "auction"):
        ev = m.get(who, {}).get("eval")
        if ev:
            typer.echo(f"  {who:>7} held-out success %: " + "  ".join(f"{h} {v:.1f}" for h, v in ev["success"].items())
                       + "   compute W: " + "  ".join(f"{d} {w:.0f}" for d, w in ev["compute_w"].items()))
