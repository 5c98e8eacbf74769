"""A stand-in for the ``ray`` module: what ``core.workers``' Ray backend asks of Ray, answered
in this process, so the backend's tests never start Ray. Each test file subclasses
``StandInRay`` with the ``wait``, ``get`` and ``cancel`` its cases need."""

from __future__ import annotations

import sys
from typing import Any


class Ref:
    """A stand-in ObjectRef: the task and the function that runs it when it is got (hashable,
    as Ray's are)."""

    def __init__(self, fn, task) -> None:  # noqa: ANN001
        self.fn, self.task = fn, task


class StandInRay:
    """``init``, ``shutdown``, ``is_initialized`` and ``remote`` as Ray has them; every call is
    appended to ``calls``, a submitted task as ``("submit", *self.submitted(task))``."""

    class exceptions:  # noqa: N801 - Ray's module of that name
        class RayTaskError(Exception):
            pass

    def __init__(self, initialized: bool = False) -> None:
        self.initialized = initialized
        self.calls: list = []

    def submitted(self, task: Any) -> tuple:
        """What the record of a submitted task holds (all of it, unless a subclass says)."""
        return (task,)

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kw):  # noqa: ANN003, ANN201
        self.calls.append(("init", kw))
        self.initialized = True

    def shutdown(self) -> None:
        self.calls.append(("shutdown",))

    def remote(self, fn):  # noqa: ANN001, ANN201
        ray = self

        class Remote:
            @staticmethod
            def remote(task):  # noqa: ANN001, ANN205
                ray.calls.append(("submit", *ray.submitted(task)))
                return Ref(fn, task)
        return Remote

    def install(self, monkeypatch) -> StandInRay:  # noqa: ANN001
        """Put this stand-in where ``import ray`` finds it, for one test."""
        monkeypatch.setitem(sys.modules, "ray", self)
        return self
