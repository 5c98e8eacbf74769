"""Independent runs on a process pool (or a Ray cluster) that stops promptly on Ctrl-C and
keeps what finished.

``compare``, ``sweep``, ``baseline``, ``check`` and ``train``'s held-out evaluations hand their
(scenario, scheduler, seed) runs to :func:`run_all`. Results are reported one by one as they
finish, so the caller can store each at once; on Ctrl-C the pending runs are cancelled, the
workers are terminated (they ignore SIGINT themselves, so a terminal's Ctrl-C, which reaches
the whole process group, cannot kill them half-way through reporting), and
:class:`Interrupted` says how many finished. ``backend="ray"`` sends the same tasks to Ray
tasks instead, on a local Ray or the cluster at ``ray_address``; a run's result does not depend
on where it ran (every run is seeded from its task alone).
"""

from __future__ import annotations

import _signal
import logging
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a batch of runs: ``done`` of ``total`` finished and were reported."""

    def __init__(self, done: int, total: int, kept: str = "", unit: str = "runs") -> None:
        super().__init__(done, total)
        self.done, self.total, self.kept, self.unit = done, total, kept, unit

    def line(self) -> str:
        """The one line the CLI prints: what finished, and what was kept where."""
        text = f"interrupted: {self.done} of {self.total} {self.unit} finished"
        return f"{text}; {self.kept}" if self.kept else text


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _HeldCtrlC:
    """While ``held()`` runs, a Ctrl-C waits until the block has finished, then is raised.

    A result is stored and counted in one such block, so the "N of M finished" line always
    equals what was stored: a Ctrl-C between storing a run and counting it would otherwise say
    one fewer than the files on disk. Outside the block Ctrl-C is raised at once, as usual."""

    def __init__(self) -> None:
        self.holding = False
        self.pending = False

    def handler(self, signum: int, frame: object) -> None:
        if self.holding:
            self.pending = True
        else:
            raise KeyboardInterrupt

    @contextmanager
    def held(self) -> Iterator[None]:
        self.holding = True
        try:
            yield
        finally:
            self.holding = False
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    @contextmanager
    def installed(self) -> Iterator[None]:
        """Handle SIGINT here for the duration (the main thread only: elsewhere a signal
        handler cannot be set, and there is no Ctrl-C to receive either)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        previous = signal.signal(signal.SIGINT, self.handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


class ctrl_c_held:  # noqa: N801 - used as a function: ``with ctrl_c_held():``
    """Run the block whole: a Ctrl-C that arrives during it is raised as it ends. For a short
    exchange with worker processes (one step of every world) that an interrupt halfway would
    leave with answers unread. Only where Python's own Ctrl-C handler is in place: a program
    that set its own, or ignores SIGINT, keeps what it chose.

    A plain class on ``_signal`` (the C module under ``signal``): the vector env enters it at
    every step, and ``signal.signal``'s enum conversions and two generator-based context
    managers cost 22 us an exchange against 1 us for this."""

    __slots__ = ("holding", "pending", "previous")

    def __init__(self) -> None:
        self.holding = False
        self.pending = False

    def _handler(self, signum: int, frame: object) -> None:
        self.pending = True

    def __enter__(self) -> None:
        if (threading.current_thread() is threading.main_thread()
                and _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler):
            self.previous = _signal.signal(_signal.SIGINT, self._handler)
            self.holding = True

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        if self.holding:
            self.holding = False
            _signal.signal(_signal.SIGINT, self.previous)
            if self.pending and kind is None:  # the block's own error, if any, goes first
                self.pending = False
                raise KeyboardInterrupt


BACKENDS = ("local", "ray")


def check_backend(backend: str) -> None:
    """Refuse an unknown backend, and ``ray`` without Ray installed, in one line each."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be local or ray (got {backend!r})")
    if backend == "ray":
        try:
            import ray  # noqa: F401 - optional: only the ray backend needs it
        except ImportError:
            raise ValueError("--backend ray needs the ray extra: pip install 'cohortsim[ray]'") from None


def run_all(fn: Callable[[T], R], tasks: Sequence[T], *, jobs: int | None,
            on_result: Callable[[int, R], None], backend: str = "local",
            ray_address: str | None = None) -> None:
    """Call ``fn`` on every task, ``jobs`` at a time, and ``on_result(index, result)`` in the
    parent as each finishes (in completion order). A task's exception propagates after the
    pool has stopped. Ctrl-C raises :class:`Interrupted` within about a second.

    ``backend="ray"``: each task is a Ray task, on the cluster at ``ray_address`` or on a local
    Ray started for the call with ``jobs`` CPUs (and shut down after it); ``fn`` and the tasks
    must pickle, as they must for the process pool."""
    check_backend(backend)
    if backend == "ray":
        _run_all_ray(fn, tasks, jobs, on_result, ray_address)
        return
    total = len(tasks)
    jobs = max(1, min(jobs or os.cpu_count() or 1, total or 1))
    done = 0
    ctrl_c = _HeldCtrlC()
    if jobs == 1:
        try:
            with ctrl_c.installed():
                for i, task in enumerate(tasks):
                    result = fn(task)
                    with ctrl_c.held():
                        on_result(i, result)
                        done += 1
        except KeyboardInterrupt:
            raise Interrupted(done, total) from None
        return
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_sigint)
    futures: dict[Future, int] = {}
    try:
        with ctrl_c.installed():
            futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
            pending = set(futures)
            while pending:
                # a timeout keeps the main thread waking up, so Ctrl-C is seen at once
                finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for fut in finished:
                    result = fut.result()
                    with ctrl_c.held():
                        on_result(futures[fut], result)
                        done += 1
    except KeyboardInterrupt:
        _stop(pool)
        raise Interrupted(done, total) from None
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


def _run_all_ray(fn: Callable[[T], R], tasks: Sequence[T], jobs: int | None,
                 on_result: Callable[[int, R], None], address: str | None) -> None:
    import ray  # optional: checked by check_backend

    total, done = len(tasks), 0
    started = not ray.is_initialized()
    if started:
        # Ray's own start-up notes would break the one-line progress and error output
        kwargs: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False,
                                  "logging_level": logging.ERROR}
        if address:
            kwargs["address"] = address
        elif jobs:
            kwargs["num_cpus"] = jobs
        ray.init(**kwargs)
    ctrl_c = _HeldCtrlC()
    refs: dict[Any, int] = {}
    try:
        with ctrl_c.installed():
            remote = ray.remote(fn)
            refs = {remote.remote(task): i for i, task in enumerate(tasks)}
            pending = list(refs)
            while pending:
                # a timeout keeps the main thread waking up, so Ctrl-C is seen at once
                ready, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in ready:
                    result = _ray_result(ray, ref)
                    with ctrl_c.held():
                        on_result(refs[ref], result)
                        done += 1
    except KeyboardInterrupt:
        _cancel(ray, refs)
        raise Interrupted(done, total) from None
    except BaseException:
        _cancel(ray, refs)
        raise
    finally:
        if started:
            ray.shutdown()


def _ray_result(ray: Any, ref: Any) -> Any:  # noqa: ANN401 - Ray's module and object ref
    """A task's result; a task that raised re-raises its own exception here (a ConfigError
    stays a ConfigError), not Ray's wrapper of it."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as err:
        cause = getattr(err, "cause", None)
        if isinstance(cause, BaseException):
            raise cause from None
        raise


def _cancel(ray: Any, refs: dict[Any, int]) -> None:  # noqa: ANN401
    """Cancel every task not yet finished (a finished one ignores it); a second Ctrl-C cannot
    interrupt this."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        for ref in refs:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - a task that already finished or failed
                pass
    finally:
        signal.signal(signal.SIGINT, previous)


_STUCK: list[Any] = []
"""Pool manager threads that ``_stop`` left blocked (see ``left_blocked``)."""


def _stop(pool: ProcessPoolExecutor, join_s: float = 2.0) -> None:
    """Cancel what has not started and terminate what has; a second Ctrl-C cannot interrupt
    this (it takes a few milliseconds), which is what once left a process hanging."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        processes: dict[Any, Any] = dict(getattr(pool, "_processes", None) or {})
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes.values():
            proc.terminate()
        for proc in processes.values():
            proc.join(timeout=join_s)
            if proc.is_alive():  # not gone in time on a loaded machine: no second chance
                proc.kill()
                proc.join(timeout=join_s)
        # A worker terminated while it was writing its result leaves half a message in the
        # result pipe, and the pool's manager thread then waits for the rest for ever; the
        # interpreter would wait for that thread at exit, so a stuck one is left behind instead.
        manager = getattr(pool, "_executor_manager_thread", None)
        if manager is not None:
            manager.join(timeout=join_s)
            if manager.is_alive():
                _STUCK.append(manager)
    finally:
        signal.signal(signal.SIGINT, previous)


def left_blocked() -> bool:
    """Whether a stopped pool left its manager thread blocked: the process must then end with
    ``os._exit`` (after flushing its output), since a normal exit would wait for that thread."""
    return any(t.is_alive() for t in _STUCK)
