"""Schedulers: the built-ins, and the plugin contract and registry re-exported for plugin authors
(they live in ``cohortsim.protocol``, below the kernel that calls them)."""

from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.registry import available_schedulers, make_scheduler

__all__ = ["Scheduler", "SchedulerContext", "available_schedulers", "make_scheduler"]
