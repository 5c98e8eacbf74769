"""Plant faults a user would feel, one at a time, and check that the tests named for each catch it.

    python tools/planted_faults.py [--package rl] [--fault NAME ...] [--jobs 2] [--control] [--list]

Mutation testing (``make mutation``) cannot reach the torch code: importing torch under
mutmut's call tracking crashed CPython 3.11 here. For ``rl`` (and for the faults the issue
tracker found passing the whole suite elsewhere) this is the hand-written substitute: each fault
is one exact text substitution in one source file, the bug it stands for, and the tests that
must fail when it is in. Each fault is applied to a fresh copy of the repository in a temporary
folder (the working tree is never edited), and its tests run there with pytest; the fault is
*caught* when pytest reports failing tests (exit code 1). Any other exit code (a collection
error, an interrupted run) is reported as an error, not as a catch.

``--control`` first runs every fault's tests on the unchanged copy: they must pass, or a catch
would mean nothing. ``tests/test_planted_faults.py`` (in the default suite) checks that every
substitution still matches its source exactly once, so the list cannot rot silently.

Ctrl-C stops promptly; the faults already run are reported.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COPIED = ("cohortsim", "tests", "scenarios", "devices", "policies", "examples", "sweeps", "docs",
          "pyproject.toml", "README.md")


@dataclass(frozen=True)
class Fault:
    """One planted fault: replace ``old`` (which occurs exactly once) by ``new`` in ``path``."""

    name: str
    path: str
    old: str
    new: str
    bug: str
    tests: tuple[str, ...]

    @property
    def package(self) -> str:
        parts = Path(self.path).parts
        return parts[1] if len(parts) > 2 else Path(parts[1]).stem


R = "tests/rl/"
FAULTS: tuple[Fault, ...] = (
    # --- rl: the PPO surrogate ---
    Fault("ppo-no-clip", "cohortsim/rl/mappo.py",
          "surr = -torch.min(ratio * adv, torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * adv)",
          "surr = -(ratio * adv)",
          "PPO's surrogate without its clip", (R + "test_ppo_surrogate.py",)),
    Fault("ppo-max-not-min", "cohortsim/rl/mappo.py",
          "surr = -torch.min(ratio * adv,", "surr = -torch.max(ratio * adv,",
          "the pessimistic bound taken the wrong way (max)", (R + "test_ppo_surrogate.py",)),
    Fault("ppo-ratio-inverted", "cohortsim/rl/mappo.py",
          "ratio = torch.exp(logp - b[\"logp\"])", "ratio = torch.exp(b[\"logp\"] - logp)",
          "the importance ratio upside down", (R + "test_ppo_surrogate.py",)),
    Fault("clip-fraction-inverted", "cohortsim/rl/mappo.py",
          "clipped = ((ratio - 1).abs() > cfg.clip)", "clipped = ((ratio - 1).abs() < cfg.clip)",
          "the logged clip fraction counts the unclipped ratios", (R + "test_ppo_surrogate.py",)),
    Fault("entropy-bonus-sign", "cohortsim/rl/mappo.py",
          "loss = surr.mean() - cfg.entropy * ent", "loss = surr.mean() + cfg.entropy * ent",
          "the entropy bonus penalises exploration", (R + "test_ppo_surrogate.py",)),
    Fault("critic-target-raw", "cohortsim/rl/mappo.py",
          "target = ((b[\"ret\"] - vnorm.mean) / torch.sqrt(vnorm.var + 1e-8)).to(torch.float32)",
          "target = b[\"ret\"].to(torch.float32)",
          "the critic fits raw returns while its output is read as normalised",
          (R + "test_ppo_surrogate.py",)),
    # --- rl: the Lagrangian duals ---
    Fault("dual-no-projection", "cohortsim/rl/mappo.py",
          "self._set(key, min(cfg.dual_cap, max(0.0, lam)))", "self._set(key, min(cfg.dual_cap, lam))",
          "a dual goes negative (a reward for missing) when satisfied",
          (R + "test_rl_learning.py::test_dual_rises_while_violated_and_stays_zero_otherwise",
           R + "test_rl_learning.py::test_pid_dual_answers_at_once_and_falls_with_the_violation")),
    Fault("dual-sign", "cohortsim/rl/mappo.py",
          "errors[\"deadline\"] = miss_rate - self.miss_limit", "errors[\"deadline\"] = self.miss_limit - miss_rate",
          "the deadline dual falls while the constraint is violated",
          (R + "test_rl_learning.py::test_dual_rises_while_violated_and_stays_zero_otherwise",)),
    Fault("energy-dual-unscaled", "cohortsim/rl/mappo.py",
          "(energy_w.get(k, 0.0) - limit) / limit", "(energy_w.get(k, 0.0) - limit)",
          "the energy dual's error in watts instead of the limit's fraction",
          (R + "test_rl_learning.py::test_dual_rises_while_violated_and_stays_zero_otherwise",)),
    Fault("pipeline-dual-nan", "cohortsim/rl/mappo.py",
          "            if not math.isnan(e):\n                self._pid",
          "            if True:\n                self._pid",
          "a window with no resolved frame of a pipeline or host turns its dual into NaN",
          (R + "test_rl_learning.py::test_pipeline_and_host_duals_leave_nan_windows_alone",)),
    Fault("pid-wind-up", "cohortsim/rl/mappo.py",
          "        if lam > cfg.dual_cap and cfg.dual_lr > 0:", "        if False:",
          "the integral winds up past the cap, so a dual stays at the cap long after the violation",
          (R + "test_rl_learning.py::test_pid_dual_is_capped_without_wind_up",)),
    Fault("pid-derivative-both-ways", "cohortsim/rl/mappo.py",
          "rise = max(0.0, e - self.last_error.get(key, e))", "rise = e - self.last_error.get(key, e)",
          "the D term also acts on a falling error",
          (R + "test_rl_learning.py::test_pid_dual_derivative_acts_on_a_rise_only",)),
    Fault("pipeline-cost-dropped", "cohortsim/rl/mappo.py",
          "cols.append(b[\"pipe_cost\"][:, list(pipeline_names).index(name)])",
          "cols.append(0 * b[\"pipe_cost\"][:, list(pipeline_names).index(name)])",
          "a pipeline's constraint never reaches its cost critic",
          (R + "test_rl_learning.py::test_cost_columns_follow_the_constraint_keys",)),
    Fault("advantage-unscaled", "cohortsim/rl/mappo.py",
          "return (a - norm(adv_c) @ lambdas) / (1.0 + lambdas.sum())", "return a - norm(adv_c) @ lambdas",
          "the combined advantage grows with the prices (PPO's step size with it)",
          (R + "test_rl_learning.py::test_combined_advantage_moves_the_direction_not_the_size",)),
    Fault("graded-cost-binary", "cohortsim/rl/reward.py",
          "    return max(late, deficit)", "    return 1.0",
          "every miss costs a whole frame: a decision that helps SAM is not credited",
          (R + "test_reward.py",)),
    Fault("kept-is-last", "cohortsim/rl/learner.py",
          "if self.kept is None or score > tuple(self.kept[\"score\"]):", "if True:",
          "the policy is the last update's actor, not the best-feasible one",
          (R + "test_train.py::test_the_kept_actor_is_the_best_windows_not_the_last_updates",)),
    # --- rl: returns, AWR, BC, the actor ---
    Fault("gae-no-lambda", "cohortsim/rl/returns.py",
          "last = delta[t] + discount[t] * lam * last", "last = delta[t] + discount[t] * last",
          "GAE ignores lambda",
          (R + "test_awr.py::test_gae_matches_a_hand_computation_and_bootstraps_the_truncated_end",)),
    Fault("gae-no-bootstrap", "cohortsim/rl/returns.py",
          "nxt = np.append(values[1:], bootstrap)", "nxt = np.append(values[1:], 0.0)",
          "a truncated stream is treated as terminated",
          (R + "test_awr.py::test_gae_matches_a_hand_computation_and_bootstraps_the_truncated_end",)),
    Fault("time-discount-ignored", "cohortsim/rl/returns.py",
          "delta = rewards + discount * nxt - values", "delta = rewards + gamma * nxt - values",
          "a time discount applied to the advantage's recursion but not to the next state's value",
          (R + "test_awr.py::test_gae_discounts_each_step_by_its_own_factor_when_given",)),
    Fault("awr-unnormalised", "cohortsim/rl/awr.py",
          "adv = (adv - adv.mean()) / (adv.std() + 1e-8)", "adv = adv",
          "AWR's advantages not normalised over the batch",
          (R + "test_awr.py::test_advantage_weights_and_the_awr_loss_on_a_hand_worked_case",)),
    Fault("awr-loss-sign", "cohortsim/rl/awr.py",
          "return -(weights * logp).mean()", "return (weights * logp).mean()",
          "AWR pushes the recorded winners' likelihood down",
          (R + "test_awr.py::test_advantage_weights_and_the_awr_loss_on_a_hand_worked_case",)),
    Fault("reward-energy-sign", "cohortsim/rl/reward.py",
          "return successes - self.deadline * misses - self.energy_per_j * energy_j",
          "return successes - self.deadline * misses + self.energy_per_j * energy_j",
          "energy is rewarded instead of priced",
          (R + "test_awr.py::test_the_streams_reward_counts_every_frame_and_the_energy",)),
    Fault("bc-bids-unmasked", "cohortsim/rl/bc.py",
          "sq = ((mean - target) ** 2 * mask).sum(-1)", "sq = ((mean - target) ** 2).sum(-1)",
          "BC fits the bids of slots that were not there",
          (R + "test_bc_loss.py", R + "test_rl_learning.py::test_masked_slots_change_neither_losses_nor_gradients")),
    Fault("bc-unweighted", "cohortsim/rl/bc.py",
          "loss = (weight * (ce + cfg.bid_weight * sq)).mean()", "loss = (ce + cfg.bid_weight * sq).mean()",
          "BC drops the per-decision weights (the rare winners' rebalancing)", (R + "test_bc_loss.py",)),
    Fault("softmax-not-softmin", "cohortsim/rl/networks.py",
          "return (-mean / tau).masked_fill(~mask, float(\"-inf\"))",
          "return (mean / tau).masked_fill(~mask, float(\"-inf\"))",
          "the actor's highest bid wins instead of its lowest",
          (R + "test_bc_loss.py", R + "test_ppo_surrogate.py")),
    Fault("running-norm-no-cross-term", "cohortsim/rl/networks.py",
          " + delta**2 * self.count * b_n / total) / total", ") / total",
          "the running variance forgets the shift of the mean between batches",
          (R + "test_bc.py::test_running_norm_matches_batch_statistics",)),
    # --- found passing the whole suite before (issue tracker), kept planted ---
    Fault("gate-direction-from-tolerance", "cohortsim/experiments/gate.py",
          "bad = delta < -limit if GATED[m].higher_is_better else delta > limit",
          "bad = delta < -limit if m in RELATIVE else delta > limit",
          "the gate's direction from the tolerance table: a worse SoC drop passes",
          ("tests/test_gate.py",)),
    Fault("atomic-in-place", "cohortsim/core/atomic.py",
          "        write(tmp)\n", "        write(path)\n        tmp.write_bytes(path.read_bytes())\n",
          "a writer that writes the target in place (the rename then only copies it back)",
          ("tests/test_atomic.py",)),
    Fault("env-keep-ignored", "cohortsim/env/parallel.py",
          "kept = host is not None and host_action is not None and self.act_map.keep(host_action)",
          "kept = False", "the parallel env ignores the host's keep", ("tests/env/test_env.py",)),
    Fault("gym-keep-ignored", "cohortsim/env/gym_env.py",
          "kept = host is not None and self.act_map.keep(action)", "kept = False",
          "the Gym env ignores its keep entry", ("tests/env/test_env.py",)),
    Fault("ga-no-elites", "cohortsim/schedulers/evolver.py",
          "elite = pop[order[: ops.elite]]", "elite = pop[order[:0]]",
          "the GA drops its elites", ("tests/schedulers/test_evolver_elitism.py",)),
    Fault("auction-energy-sign", "cohortsim/schedulers/cost.py",
          "return cost * POINTS_PER_S + energy_weight", "return cost * POINTS_PER_S - energy_weight",
          "the auction's energy term rewards a low battery",
          ("tests/schedulers/test_schedulers.py::test_the_auctions_energy_term_makes_a_low_battery_bid_higher",)),
)


def check(fault: Fault, root: Path = ROOT) -> str | None:
    """Why ``fault`` cannot be planted in ``root`` (None if its text occurs exactly once)."""
    text = (root / fault.path).read_text(encoding="utf-8")
    n = text.count(fault.old)
    return None if n == 1 else f"{fault.name}: its text occurs {n} times in {fault.path}"


def copy_tree(dest: Path) -> None:
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        elif src.exists():
            shutil.copy2(src, dest / name)


def run_tests(fault: Fault, planted: bool) -> tuple[str, float]:
    """Run ``fault``'s tests on a fresh copy (with the fault in if ``planted``): the outcome
    ('caught', 'missed', or 'error: ...') and the wall seconds."""
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="cohortsim-fault-") as tmp:
        root = Path(tmp)
        copy_tree(root)
        if planted:
            target = root / fault.path
            target.write_text(target.read_text(encoding="utf-8").replace(fault.old, fault.new, 1),
                              encoding="utf-8")
        env = {**os.environ, "PYTHONPATH": str(root), "PYTHONDONTWRITEBYTECODE": "1"}
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                               *fault.tests], cwd=root, env=env,
                              capture_output=True, text=True, check=False)
    took = time.monotonic() - start
    if proc.returncode == 0:
        return "missed" if planted else "passed", took
    if proc.returncode == 1:
        return "caught" if planted else "error: the unchanged code fails these tests", took
    tail = (proc.stdout + proc.stderr).strip().splitlines()[-1:] or ["(no output)"]
    return f"error: pytest exit {proc.returncode}: {tail[0]}", took


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--package", help="only the faults of this package (rl, gate, env, ...)")
    ap.add_argument("--fault", action="append", help="only this fault (repeatable; --list names them)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--control", action="store_true", help="first check the tests pass unchanged")
    ap.add_argument("--list", action="store_true", help="list the faults and stop")
    args = ap.parse_args(argv)
    faults = [f for f in FAULTS if args.package in (None, f.package)
              and (not args.fault or f.name in args.fault)]
    unknown = sorted(set(args.fault or ()) - {f.name for f in FAULTS})
    if unknown or not faults:
        print(f"no such planted fault: {', '.join(unknown)}" if unknown
              else f"no planted faults in package {args.package!r}", file=sys.stderr)
        return 2
    problems = [p for f in faults if (p := check(f))]
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 2
    if args.list:
        for f in faults:
            print(f"{f.package:12} {f.name:30} {f.bug}")
        return 0
    results: dict[str, tuple[str, float]] = {}
    try:
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            if args.control:
                jobs = {pool.submit(run_tests, f, False): f for f in faults}
                for job in as_completed(jobs):
                    outcome, took = job.result()
                    if outcome != "passed":
                        print(f"control {jobs[job].name}: {outcome}", file=sys.stderr)
                        return 1
                print(f"control: the tests of all {len(faults)} faults pass on the unchanged code")
            jobs = {pool.submit(run_tests, f, True): f for f in faults}
            for job in as_completed(jobs):
                f = jobs[job]
                results[f.name] = job.result()
                print(f"[{len(results)}/{len(faults)}] {f.package:10} {f.name:30} "
                      f"{results[f.name][0]} ({results[f.name][1]:.0f} s)", flush=True)
    except KeyboardInterrupt:
        print(f"\nstopped: {len(results)} of {len(faults)} faults run; rerun to run them all",
              file=sys.stderr)
        return 130
    per = Counter()
    caught = Counter()
    for f in faults:
        per[f.package] += 1
        caught[f.package] += results[f.name][0] == "caught"
    print("\n| package | caught / planted |\n|---|---|")
    for pkg in sorted(per):
        print(f"| `{pkg}` | {caught[pkg]} / {per[pkg]} |")
    missed = [f for f in faults if results[f.name][0] != "caught"]
    for f in missed:
        print(f"NOT CAUGHT: {f.name} ({f.bug}): {results[f.name][0]}", file=sys.stderr)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
