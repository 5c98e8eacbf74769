"""Schedulers: the plugin contract, the registry, and the built-ins."""

from cohortsim.schedulers.base import Scheduler, SchedulerContext
from cohortsim.schedulers.registry import available_schedulers, make_scheduler

__all__ = ["Scheduler", "SchedulerContext", "available_schedulers", "make_scheduler"]
