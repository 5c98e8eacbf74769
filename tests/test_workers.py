"""``workers.run_all``: results reported as they finish, and a Ctrl-C that arrives while one is
being stored is held until it is stored and counted, so "N of M finished" equals what was kept."""

from __future__ import annotations

import os
import signal

import pytest

from cohortsim.core.workers import Interrupted, run_all


def _square(x: int) -> int:
    return x * x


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
