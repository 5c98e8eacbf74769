"""Scheduler lookup: a lazy built-in table, the ``cohortsim.schedulers`` entry-point group, and
``"module:Class"`` strings. Unknown names get a "did you mean" error."""

from __future__ import annotations

import difflib
import importlib
from importlib.metadata import entry_points
from typing import Any

from cohortsim.protocol.contract import Scheduler

BUILTINS: dict[str, str] = {
    "local": "cohortsim.schedulers.local:LocalScheduler",
    "auction": "cohortsim.schedulers.auction:AuctionScheduler",
    "ga": "cohortsim.schedulers.ga:GAScheduler",
    "rl": "cohortsim.rl.scheduler:RLScheduler",
}
"""Built-in schedulers, imported only when asked for."""

ENTRY_POINT_GROUP = "cohortsim.schedulers"


class SchedulerError(ValueError):
    """An unknown or broken scheduler name, or bad scheduler options."""


def _plugins() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_schedulers() -> list[str]:
    """Names that ``make_scheduler`` accepts (built-ins and installed plugins)."""
    return sorted(set(BUILTINS) | set(_plugins()))


def _import(target: str) -> type:
    module, _, attr = target.partition(":")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise SchedulerError(f"cannot import scheduler {target!r}: {exc}") from None
    return obj


def resolve_scheduler(name: str) -> type[Scheduler]:
    """The scheduler class for a name, plugin name or ``module:Class`` string."""
    if ":" in name:
        cls = _import(name)
    elif name in BUILTINS:
        cls = _import(BUILTINS[name])
    else:
        plugins = _plugins()
        if name not in plugins:
            known = available_schedulers()
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise SchedulerError(f"unknown scheduler {name!r} (known: {', '.join(known)}){hint}")
        cls = plugins[name].load()
    if not (isinstance(cls, type) and issubclass(cls, Scheduler)):
        raise SchedulerError(f"{name!r} is not a cohortsim.schedulers.Scheduler subclass")
    return cls


def make_scheduler(name: str | Scheduler, **options: Any) -> Scheduler:
    """An instance of the named scheduler (an instance passes through unchanged)."""
    if isinstance(name, Scheduler):
        return name
    cls = resolve_scheduler(name)
    try:
        return cls(**options)
    except (TypeError, ValueError) as exc:
        raise SchedulerError(f"scheduler {name!r}: {exc}") from None
