"""Held-out evaluation: the same numbers on one process, on two, and on Ray, and the same as
the rl scheduler run directly; where it runs is not part of a training run's identity."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

import cohortsim as cs  # noqa: E402
from cohortsim.config.loading import with_changes  # noqa: E402
from cohortsim.rl.evaluation import EvalTask, held_out  # noqa: E402
from cohortsim.rl.networks import NumpyActor, SharedActor  # noqa: E402
from cohortsim.rl.scheduler import RLScheduler  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM  # noqa: E402
from cohortsim.rl.trainer import TrainSettings  # noqa: E402

PROFILES = ("husky", "jackal", "spot")


@pytest.fixture(scope="module")
def tasks() -> list[EvalTask]:
    torch.manual_seed(3)
    actor = SharedActor(AGENT_DIM, hidden=8)
    sc = with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 20.0})
    fast = NumpyActor(actor)
    return [EvalTask(sc, seed, fast, PROFILES) for seed in (0, 1)]


def test_the_held_out_means_are_each_seeds_run_averaged(tasks: list[EvalTask]) -> None:
    got = held_out(tasks, jobs=1)
    direct = [cs.run(t.scenario, RLScheduler.from_numpy(t.actor, {"profiles": list(PROFILES)}), seed=t.seed)
              for t in tasks]
    for host in ("husky", "jackal", "spot"):
        assert got["success"][host] == pytest.approx(
            sum(100 * d.success(host) for d in direct) / len(direct), abs=1e-9)
    assert set(got["pipeline_success"]) == {"clip", "sam"}
    assert all(w > 0 for w in got["compute_w"].values())
    # the auction's task carries no actor
    auction = held_out([EvalTask(t.scenario, t.seed, None, PROFILES) for t in tasks])
    ref = [cs.run(t.scenario, "auction", seed=t.seed) for t in tasks]
    assert auction["success"]["spot"] == pytest.approx(sum(100 * r.success("spot") for r in ref) / 2, abs=1e-9)


@pytest.mark.heavy
def test_two_processes_give_the_same_numbers_as_one(tasks: list[EvalTask]) -> None:
    assert held_out(tasks, jobs=2) == held_out(tasks, jobs=1)


@pytest.mark.slow  # starting Ray takes most of it; compare's Ray test runs in the default suite
def test_ray_gives_the_same_numbers_as_one_process(tasks: list[EvalTask]) -> None:
    pytest.importorskip("ray")
    assert held_out(tasks, jobs=2, backend="ray") == held_out(tasks, jobs=1)


def test_where_the_held_out_runs_go_is_not_part_of_a_runs_identity() -> None:
    sc = cs.load_scenario("paper-3robots")
    plain = TrainSettings(scenario=sc).identity()
    assert TrainSettings(scenario=sc, eval_jobs=4, backend="ray", ray_address="auto").identity() == plain
