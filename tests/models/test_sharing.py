"""Processor sharing (``models.sharing``): hand-worked completion times, the rate law with
servers and context-switch loss, withdrawal, work conservation, and M/G/1-PS theory."""

from __future__ import annotations

import random

import pytest
import simpy

from cohortsim.models.sharing import SharedProcessor


def _run(jobs: list[tuple[float, float]], servers: int = 1, loss: float = 0.0,
         cancel: dict[int, float] | None = None) -> tuple[dict[int, float], list[tuple[float, int]]]:
    """Start job j of ``work`` at ``t0`` for each (t0, work); return each finished job's end time
    and the (time, active) changes the owner was told of."""
    env = simpy.Environment()
    changes: list[tuple[float, int]] = []
    ps = SharedProcessor(env, servers, loss, lambda now, k: changes.append((now, k)))
    ends: dict[int, float] = {}

    def one(j: int, t0: float, work: float):  # noqa: ANN202
        yield env.timeout(t0)
        job = ps.start(work)
        if cancel and j in cancel:
            yield env.timeout(cancel[j])
            ps.cancel(job)
            return
        yield job.done
        ends[j] = env.now

    for j, (t0, w) in enumerate(jobs):
        env.process(one(j, t0, w))
    env.run()
    return ends, changes


def test_two_kernels_share_one_gpu_then_the_survivor_runs_alone():
    ends, changes = _run([(0.0, 1.0), (0.0, 2.0)])
    # both at 1/2 until the short one has had its 1 s (t = 2), then the other alone for 1 s
    assert ends == {0: pytest.approx(2.0), 1: pytest.approx(3.0)}
    assert changes == [(0.0, 1), (0.0, 2), (pytest.approx(2.0), 1), (pytest.approx(3.0), 0)]


def test_a_late_arrival_slows_the_running_job_from_its_arrival_on():
    ends, _ = _run([(0.0, 1.0), (0.5, 1.0)])
    # job 0: 0.5 s alone, then 0.5 s of work at 1/2 -> ends at 1.5; job 1 has had 0.5 by then
    assert ends[0] == pytest.approx(1.5)
    assert ends[1] == pytest.approx(2.0)


def test_the_rate_law_with_servers_and_context_loss():
    env = simpy.Environment()
    ps = SharedProcessor(env, 2, 0.1)
    assert [ps.rate(k) for k in (1, 2)] == [1.0, 1.0]
    assert ps.rate(3) == pytest.approx(2 / 3 / 1.1)
    assert ps.rate(5) == pytest.approx(2 / 5 / 1.3)
    ends, _ = _run([(0.0, 1.0)] * 3, servers=2, loss=0.1)
    assert all(t == pytest.approx(1.0 / (2 / 3 / 1.1)) for t in ends.values())
    ends, _ = _run([(0.0, 1.0)] * 2, servers=2, loss=0.5)  # no more jobs than servers: no loss
    assert all(t == pytest.approx(1.0) for t in ends.values())


def test_a_withdrawn_job_frees_its_share_at_once():
    ends, changes = _run([(0.0, 1.0), (0.0, 10.0)], cancel={1: 0.4})
    # job 0 gets 0.2 s of work by t = 0.4, then runs alone: 0.8 s more
    assert ends == {0: pytest.approx(1.2)}
    assert changes[-1] == (pytest.approx(1.2), 0)


def test_work_is_conserved_one_busy_server_does_one_second_of_work_per_second():
    rng = random.Random(3)
    jobs = [(rng.uniform(0, 20), rng.expovariate(2.0)) for _ in range(60)]
    ends, changes = _run(jobs)
    assert len(ends) == 60
    busy = sum(t1 - t0 for (t0, k), (t1, _) in zip(changes, changes[1:], strict=False) if k > 0)
    assert busy == pytest.approx(sum(w for _, w in jobs))
    assert all(ends[j] >= t0 + w - 1e-9 for j, (t0, w) in enumerate(jobs))


def test_replaced_timers_complete_nothing():
    """Each arrival replaces the pending completion (SimPy cannot unschedule one): the timers
    it replaced still fire, and must finish no job early."""
    ends, changes = _run([(0.0, 1.0), (0.0, 2.0), (0.0, 3.0)])
    # three at 1/3 until t = 3 (job 0 done), two at 1/2 until t = 5, the last alone until 6
    assert ends == {0: pytest.approx(3.0), 1: pytest.approx(5.0), 2: pytest.approx(6.0)}
    assert [k for _, k in changes] == [1, 2, 3, 2, 1, 0]


def test_a_finished_job_resumes_its_process_in_the_completion_timers_own_step():
    """A completion costs one SimPy event, its timer: the waiting process resumes inside it,
    at the same instant, with no wake-up event of its own (a third of the callback model's
    events were those)."""
    env = simpy.Environment()
    ps = SharedProcessor(env, 1)
    seen = []

    def jobs():  # noqa: ANN202
        for _ in range(5):
            yield ps.start(1.0).done
            seen.append(env.now)

    env.process(jobs())
    env.run()
    assert seen == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert next(env._eid) == 1 + 5 + 1  # the process's start, five timers, the process's end


@pytest.mark.parametrize("kind", ["exponential", "deterministic"])
def test_mean_sojourn_is_the_mg1_ps_law_whatever_the_service_distribution(kind):
    """M/G/1-PS: E[T] = E[S] / (1 - rho), insensitive to the service distribution."""
    env = simpy.Environment()
    ps = SharedProcessor(env, 1)
    rng = random.Random(11)
    lam, mean_s, n = 6.0, 0.1, 40_000  # rho = 0.6
    sojourn: list[float] = []

    def job(work: float):  # noqa: ANN202
        t0 = env.now
        yield ps.start(work).done
        sojourn.append(env.now - t0)

    def arrivals():  # noqa: ANN202
        for _ in range(n):
            yield env.timeout(rng.expovariate(lam))
            env.process(job(rng.expovariate(1 / mean_s) if kind == "exponential" else mean_s))

    env.process(arrivals())
    env.run()
    expected = mean_s / (1 - lam * mean_s)
    assert sum(sojourn) / len(sojourn) == pytest.approx(expected, rel=0.05)


def test_bad_arguments_are_refused():
    env = simpy.Environment()
    with pytest.raises(ValueError, match="servers must be >= 1"):
        SharedProcessor(env, 0)
    with pytest.raises(ValueError, match="loss must be >= 0"):
        SharedProcessor(env, 1, -0.1)
