"""``workers.run_all``: results reported as they finish, and a Ctrl-C that arrives while one is
being stored is held until it is stored and counted, so "N of M finished" equals what was kept."""

from __future__ import annotations

import os
import signal

import pytest

from cohortsim.core.workers import Interrupted, run_all
from tests.standin_ray import StandInRay


def _square(x: int) -> int:
    return x * x


# --- the Ray backend against a stand-in Ray (Ray itself is never started here) ---

class _StandInRay(StandInRay):
    """``order`` is the order in which tasks finish (by task value); ``wait`` hands back one
    finished task a call; cancelling a task in ``cancel_fails`` raises, as for a finished one."""

    def __init__(self, initialized: bool = False, order: list | None = None,
                 cancel_fails: tuple = ()) -> None:
        super().__init__(initialized)
        self.order, self.cancel_fails = order, cancel_fails

    def wait(self, pending, num_returns, timeout=None):  # noqa: ANN001, ANN201
        self.calls.append(("wait", [r.task for r in pending], num_returns, timeout))
        first = pending[0] if self.order is None else min(pending, key=lambda r: self.order.index(r.task))
        return [first], [r for r in pending if r is not first]

    def get(self, ref):  # noqa: ANN001, ANN201
        self.calls.append(("get", ref.task))
        return ref.fn(ref.task)

    def cancel(self, ref, force=False):  # noqa: ANN001, ANN201
        self.calls.append(("cancel", ref.task, force, signal.getsignal(signal.SIGINT) is signal.SIG_IGN))
        if ref.task in self.cancel_fails:
            raise RuntimeError("already finished")


_QUIET = {"log_to_driver": False, "include_dashboard": False, "logging_level": 40}  # logging.ERROR


def _ray(monkeypatch, **kw):  # noqa: ANN001, ANN003, ANN202
    return _StandInRay(**kw).install(monkeypatch)


def test_the_ray_backend_reports_each_result_with_its_index_as_it_finishes(monkeypatch):
    ray = _ray(monkeypatch, order=[3, 1, 2])
    got: list = []
    handler = signal.getsignal(signal.SIGINT)
    run_all(_square, [1, 2, 3], jobs=2, backend="ray", on_result=lambda i, v: got.append((i, v)))
    assert got == [(2, 9), (0, 1), (1, 4)]  # completion order, each with its task's index
    assert ray.calls[0] == ("init", {**_QUIET, "num_cpus": 2})
    assert [c for c in ray.calls if c[0] == "submit"] == [("submit", 1), ("submit", 2), ("submit", 3)]
    waits = [c for c in ray.calls if c[0] == "wait"]
    assert [w[1:3] for w in waits] == [([1, 2, 3], 1), ([1, 2], 1), ([2], 1)]
    assert all(0 < w[3] <= 1.0 for w in waits)  # it wakes up, so a Ctrl-C is seen within a second
    assert ray.calls[-1] == ("shutdown",) and signal.getsignal(signal.SIGINT) is handler


def test_the_ray_backend_starts_ray_on_the_address_or_with_jobs_cpus_and_leaves_a_running_one(monkeypatch):
    ray = _ray(monkeypatch)
    run_all(_square, [1], jobs=4, backend="ray", ray_address="ray://head:10001", on_result=lambda i, v: None)
    assert ray.calls[0] == ("init", {**_QUIET, "address": "ray://head:10001"})  # the cluster's CPUs, not 4
    ray = _ray(monkeypatch)
    run_all(_square, [1], jobs=None, backend="ray", on_result=lambda i, v: None)
    assert ray.calls[0] == ("init", _QUIET)  # no jobs: Ray counts the CPUs
    ray = _ray(monkeypatch, initialized=True)  # the caller's Ray: used as it is, and left running
    got: dict = {}
    run_all(_square, [1, 2], jobs=2, backend="ray", on_result=got.__setitem__)
    assert got == {0: 1, 1: 4}
    assert not [c for c in ray.calls if c[0] in ("init", "shutdown")]


def test_a_ctrl_c_under_ray_cancels_every_task_and_says_what_finished(monkeypatch):
    ray = _ray(monkeypatch, cancel_fails=(10,))
    handler = signal.getsignal(signal.SIGINT)

    def on_result(i: int, value: int) -> None:
        if i == 1:
            os.kill(os.getpid(), signal.SIGINT)  # while the second result is stored: held, then raised

    with pytest.raises(Interrupted) as stop:
        run_all(_square, [10, 20, 30, 40], jobs=2, backend="ray", on_result=on_result)
    assert (stop.value.done, stop.value.total) == (2, 4)
    # every task is cancelled (one that finished may refuse: the rest still are), with Ctrl-C ignored meanwhile
    assert [c for c in ray.calls if c[0] == "cancel"] == [("cancel", t, True, True) for t in (10, 20, 30, 40)]
    assert ray.calls[-1] == ("shutdown",) and signal.getsignal(signal.SIGINT) is handler


def test_a_tasks_error_under_ray_is_its_own_exception_after_the_tasks_are_cancelled(monkeypatch):
    from cohortsim.core.errors import ConfigError

    ray = _ray(monkeypatch)

    def get(ref):  # noqa: ANN001, ANN202 - Ray wraps what the task raised
        ray.calls.append(("get", ref.task))
        if ref.task == 2:
            err = ray.exceptions.RayTaskError("wrapped")
            err.cause = ConfigError(["scenario: bad"])
            raise err
        return ref.fn(ref.task)

    ray.get = get
    got: list = []
    with pytest.raises(ConfigError) as info:
        run_all(_square, [1, 2, 3], jobs=1, backend="ray", on_result=lambda i, v: got.append(v))
    assert str(info.value) == str(ConfigError(["scenario: bad"])) and info.value.__suppress_context__
    assert got == [1] and [c[1] for c in ray.calls if c[0] == "cancel"] == [1, 2, 3]
    assert ray.calls[-1] == ("shutdown",)

    def get_without_cause(ref):  # noqa: ANN001, ANN202 - a wrapper that carries no cause
        raise ray.exceptions.RayTaskError("no cause")

    ray.get = get_without_cause
    with pytest.raises(_StandInRay.exceptions.RayTaskError, match="no cause"):
        run_all(_square, [1], jobs=1, backend="ray", on_result=lambda i, v: None)


def test_an_error_while_handing_tasks_to_ray_is_raised_as_it_is(monkeypatch):
    ray = _ray(monkeypatch)

    def remote(fn):  # noqa: ANN001, ANN202 - a function Ray cannot serialise
        raise TypeError("cannot pickle 'generator' object")

    ray.remote = remote
    with pytest.raises(TypeError) as info:
        run_all(_square, [1, 2], jobs=2, backend="ray", on_result=lambda i, v: None)
    assert str(info.value) == "cannot pickle 'generator' object"  # not an error of the clean-up
    assert not [c for c in ray.calls if c[0] == "cancel"] and ray.calls[-1] == ("shutdown",)


def test_an_unknown_backend_and_ray_not_installed_are_refused_in_one_line(monkeypatch):
    import sys

    from cohortsim.core.workers import check_backend

    with pytest.raises(ValueError) as err:
        run_all(_square, [1], jobs=1, backend="dask", on_result=lambda i, v: None)
    assert str(err.value) == "backend must be local or ray (got 'dask')"
    check_backend("local")
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ValueError) as err:
        check_backend("ray")
    assert str(err.value) == "--backend ray needs the ray extra: pip install 'cohortsim[ray]'"
    assert err.value.__cause__ is None and err.value.__suppress_context__


def test_ctrl_c_held_raises_a_ctrl_c_after_the_block_and_keeps_a_programs_own_handler():
    import threading

    from cohortsim.core.workers import ctrl_c_held

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        done = []
        with pytest.raises(KeyboardInterrupt), ctrl_c_held():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("rest of the block")  # runs: the Ctrl-C waits for the block's end
        assert done == ["rest of the block"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        with ctrl_c_held():  # no Ctrl-C: nothing raised
            pass
        with pytest.raises(ValueError, match="the block's own"), ctrl_c_held():
            os.kill(os.getpid(), signal.SIGINT)
            raise ValueError("the block's own error")  # goes first; the held Ctrl-C is dropped
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

        seen = []
        own = signal.signal(signal.SIGINT, lambda s, f: seen.append(s))  # a program's own handler
        with ctrl_c_held():
            assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(10_000))
        assert seen == [signal.SIGINT]
        signal.signal(signal.SIGINT, own)

        inside = []

        def other_thread() -> None:
            with ctrl_c_held():
                inside.append(signal.getsignal(signal.SIGINT))

        t = threading.Thread(target=other_thread)
        t.start()
        t.join()
        assert inside == [signal.default_int_handler]  # no handler set outside the main thread
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.parametrize("jobs", [1, 2])
def test_every_result_is_reported_once_with_its_index(jobs):
    got: dict[int, int] = {}
    run_all(_square, [1, 2, 3, 4, 5], jobs=jobs, on_result=got.__setitem__)
    assert got == {0: 1, 1: 4, 2: 9, 3: 16, 4: 25}


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_ctrl_c_while_a_result_is_stored_counts_that_result(jobs):
    stored: list[int] = []

    def on_result(i: int, value: int) -> None:
        stored.append(value)  # the run file is on disk ...
        if len(stored) == 2:
            os.kill(os.getpid(), signal.SIGINT)  # ... when Ctrl-C comes, before it is counted
        sum(range(10_000))  # the rest of the storing: Python code the signal would interrupt

    with pytest.raises(Interrupted) as stop:
        run_all(_square, list(range(6)), jobs=jobs, on_result=on_result)
    assert stop.value.done == len(stored) == 2 and stop.value.total == 6


def test_a_ctrl_c_outside_storing_is_raised_at_once_and_the_handler_is_restored():
    before = signal.getsignal(signal.SIGINT)

    def slow(x: int) -> int:
        if x == 1:
            os.kill(os.getpid(), signal.SIGINT)
        return x

    got: list[int] = []
    with pytest.raises(Interrupted) as stop:
        run_all(slow, [0, 1, 2], jobs=1, on_result=lambda i, v: got.append(v))
    assert got == [0] and stop.value.done == 1
    assert signal.getsignal(signal.SIGINT) is before


def _raise(exc: BaseException):  # noqa: ANN202
    def on_result(i: int, result: object) -> None:
        raise exc
    return on_result


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), ValueError("bad result")], ids=["ctrl-c", "error"])
def test_a_stop_terminates_the_running_workers_at_once(exc):
    """Workers still running long tasks are terminated, not waited for; the Ctrl-C handler is
    back as it was; a Ctrl-C becomes Interrupted with the count, any other error is re-raised."""
    import multiprocessing
    import time

    handler = signal.getsignal(signal.SIGINT)
    t0 = time.monotonic()
    with pytest.raises(type(exc) if not isinstance(exc, KeyboardInterrupt) else Interrupted) as info:
        run_all(time.sleep, [0.0, 60.0, 60.0], jobs=2, on_result=_raise(exc))
    assert time.monotonic() - t0 < 20.0  # far less than one 60 s task
    # gone: a terminated process is reaped as the OS gets to it, so a loaded machine gets a moment
    deadline = time.monotonic() + 10.0
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert multiprocessing.active_children() == []
    assert signal.getsignal(signal.SIGINT) is handler
    if isinstance(exc, KeyboardInterrupt):
        assert (info.value.done, info.value.total) == (0, 3)
        assert info.value.line() == "interrupted: 0 of 3 runs finished"
        assert Interrupted(2, 5, "2 kept in x", unit="rows").line() == "interrupted: 2 of 5 rows finished; 2 kept in x"


# --- the pieces one by one: fast, and first for a workers mutant ---

def test_interrupted_says_what_finished_and_what_was_kept():
    stop = Interrupted(2, 5)
    assert isinstance(stop, KeyboardInterrupt) and stop.args == (2, 5)
    assert (stop.done, stop.total, stop.kept, stop.unit) == (2, 5, "", "runs")
    assert stop.line() == "interrupted: 2 of 5 runs finished"
    kept = Interrupted(0, 3, "nothing kept", unit="rows")
    assert kept.line() == "interrupted: 0 of 3 rows finished; nothing kept"


def _handler(_: int) -> object:
    return signal.getsignal(signal.SIGINT)


def _fail(x: int) -> int:
    if x == 2:
        raise ValueError(f"task {x} failed")
    return x


class _Pool:
    """What ``ProcessPoolExecutor`` was asked for, without starting processes for it."""

    made: list[dict] = []

    def __init__(self, max_workers, initializer):  # noqa: ANN001
        from concurrent.futures import ThreadPoolExecutor

        self.made.append({"max_workers": max_workers, "initializer": initializer})
        self._pool = ThreadPoolExecutor(max_workers=max_workers)
        self.shutdowns = []

    def submit(self, fn, task):  # noqa: ANN001, ANN201
        return self._pool.submit(fn, task)

    def shutdown(self, **kw):  # noqa: ANN003
        self.shutdowns.append(kw)
        self._pool.shutdown(wait=kw.get("wait", True))


@pytest.mark.parametrize(("jobs", "ntasks", "workers"), [(None, 7, "cpus"), (3, 7, 3), (5, 2, 2), (0, 3, "cpus"),
                                                         (-4, 3, None), (1, 4, None), (4, 0, None), (None, 1, None)])
def test_the_pool_has_as_many_workers_as_asked_but_no_more_than_tasks(monkeypatch, jobs, ntasks, workers):
    from cohortsim.core import workers as mod

    monkeypatch.setattr(mod, "ProcessPoolExecutor", _Pool)
    monkeypatch.setattr(mod.os, "cpu_count", lambda: 2)
    _Pool.made = []
    got: dict[int, int] = {}
    run_all(_square, list(range(ntasks)), jobs=jobs, on_result=got.__setitem__)
    assert got == {i: i * i for i in range(ntasks)}
    expected = {"cpus": 2}.get(workers, workers)
    if expected is None:  # one at a time, in this process: no pool at all
        assert _Pool.made == []
    else:
        assert _Pool.made == [{"max_workers": expected, "initializer": mod._ignore_sigint}]
    monkeypatch.setattr(mod.os, "cpu_count", lambda: None)  # unknown: one at a time
    _Pool.made = []
    run_all(_square, [1, 2], jobs=None, on_result=got.__setitem__)
    assert _Pool.made == []


def test_one_job_runs_in_this_process_and_the_workers_ignore_ctrl_c():
    import multiprocessing

    pid = os.getpid()
    got: list[int] = []
    run_all(lambda _: os.getpid(), [0, 1], jobs=1, on_result=lambda i, v: got.append(v))  # a lambda: no pickling
    assert got == [pid, pid]
    handlers: list[object] = []
    run_all(_handler, [0, 1], jobs=2, on_result=lambda i, v: handlers.append(v))
    assert handlers == [signal.SIG_IGN, signal.SIG_IGN]
    assert multiprocessing.active_children() == []  # waited for: the pool is shut down before returning


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_tasks_error_is_raised_as_it_is_after_the_pool_has_stopped(jobs):
    import multiprocessing

    before = signal.getsignal(signal.SIGINT)
    got: list[int] = []
    with pytest.raises(ValueError, match="^task 2 failed$"):
        run_all(_fail, [0, 1, 2, 3], jobs=jobs, on_result=lambda i, v: got.append(v))
    assert set(got) <= {0, 1, 3} and (jobs == 2 or got == [0, 1])
    import time

    deadline = time.monotonic() + 10.0  # terminated workers are reaped as the OS gets to them
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert multiprocessing.active_children() == []
    assert signal.getsignal(signal.SIGINT) is before


def test_outside_the_main_thread_no_handler_is_set_and_the_runs_still_report():
    import threading

    got: dict[int, int] = {}
    errors: list[BaseException] = []

    def work() -> None:
        try:
            run_all(_square, [1, 2, 3], jobs=1, on_result=got.__setitem__)
        except BaseException as exc:  # noqa: BLE001 - the test reports it
            errors.append(exc)

    before = signal.getsignal(signal.SIGINT)
    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert errors == [] and got == {0: 1, 1: 4, 2: 9}
    assert signal.getsignal(signal.SIGINT) is before


def test_a_held_ctrl_c_is_raised_once_after_the_block_and_not_again():
    from cohortsim.core.workers import _HeldCtrlC

    held = _HeldCtrlC()
    assert (held.holding, held.pending) == (False, False)
    with pytest.raises(KeyboardInterrupt):
        held.handler(signal.SIGINT, None)
    with pytest.raises(KeyboardInterrupt), held.held():
        assert held.holding is True
        held.handler(signal.SIGINT, None)  # held: nothing raised here
        assert held.pending is True
    assert (held.holding, held.pending) == (False, False)
    with held.held():  # nothing pending: nothing raised
        pass
    with pytest.raises(RuntimeError), held.held():
        raise RuntimeError
    assert held.holding is False


class _Proc:
    def __init__(self, log: list, name: str, dies_on: str) -> None:
        self.log, self.name, self.dies_on, self.alive = log, name, dies_on, True

    def terminate(self) -> None:
        self.log.append(("terminate", self.name))
        os.kill(os.getpid(), signal.SIGINT)  # a second Ctrl-C while stopping: ignored
        if self.dies_on == "terminate":
            self.alive = False

    def kill(self) -> None:
        self.log.append(("kill", self.name))
        self.alive = False

    def join(self, timeout: float) -> None:
        self.log.append(("join", self.name, timeout))

    def is_alive(self) -> bool:
        return self.alive


class _Thread:
    def __init__(self, log: list, stuck: bool) -> None:
        self.log, self.stuck = log, stuck

    def join(self, timeout: float) -> None:
        self.log.append(("manager join", timeout))

    def is_alive(self) -> bool:
        return self.stuck


class _StoppedPool:
    def __init__(self, log: list, procs: dict, manager: object) -> None:
        self.log, self._processes, self._executor_manager_thread = log, procs, manager

    def shutdown(self, **kw: object) -> None:
        self.log.append(("shutdown", kw))


def test_stop_terminates_every_worker_kills_the_stubborn_and_leaves_a_stuck_manager(monkeypatch):
    from cohortsim.core import workers as mod

    monkeypatch.setattr(mod, "_STUCK", [])
    log: list = []
    procs = {1: _Proc(log, "a", "terminate"), 2: _Proc(log, "b", "kill")}
    handler = signal.getsignal(signal.SIGINT)
    mod._stop(_StoppedPool(log, procs, _Thread(log, stuck=True)), join_s=0.25)
    assert log == [("shutdown", {"wait": False, "cancel_futures": True}),
                   ("terminate", "a"), ("terminate", "b"),
                   ("join", "a", 0.25), ("join", "b", 0.25), ("kill", "b"), ("join", "b", 0.25),
                   ("manager join", 0.25)]
    assert signal.getsignal(signal.SIGINT) is handler
    assert mod.left_blocked() is True and len(mod._STUCK) == 1

    monkeypatch.setattr(mod, "_STUCK", [])
    log.clear()
    mod._stop(_StoppedPool(log, {1: _Proc(log, "a", "terminate")}, _Thread(log, stuck=False)))
    assert log == [("shutdown", {"wait": False, "cancel_futures": True}), ("terminate", "a"),
                   ("join", "a", 2.0), ("manager join", 2.0)]
    assert mod._STUCK == [] and mod.left_blocked() is False
    log.clear()
    mod._stop(_StoppedPool(log, None, None))  # nothing started yet
    assert log == [("shutdown", {"wait": False, "cancel_futures": True})]
    assert mod.left_blocked() is False


def test_stop_restores_the_handler_when_stopping_fails(monkeypatch):
    from cohortsim.core import workers as mod

    class Broken:
        _processes = None

        def shutdown(self, **kw: object) -> None:
            raise OSError("gone")

    handler = signal.getsignal(signal.SIGINT)
    with pytest.raises(OSError, match="gone"):
        mod._stop(Broken())
    assert signal.getsignal(signal.SIGINT) is handler


def test_a_workers_initializer_makes_it_ignore_ctrl_c():
    from cohortsim.core import workers as mod

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        mod._ignore_sigint()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_stop_does_not_need_the_pools_private_attributes():
    """``_processes`` and the manager thread are the pool's private parts: a pool without them
    (another Python's) is still shut down, and nothing is left blocked."""
    from cohortsim.core import workers as mod

    log: list = []

    class Bare:
        def shutdown(self, **kw: object) -> None:
            log.append(kw)

    mod._stop(Bare())
    assert log == [{"wait": False, "cancel_futures": True}] and mod.left_blocked() is False
