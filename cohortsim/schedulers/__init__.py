"""Schedulers: the plugin contract, the registry, and the built-ins."""

from cohortsim.schedulers.base import Scheduler, SchedulerContext
from cohortsim.schedulers.conformance import check_scheduler
from cohortsim.schedulers.registry import available_schedulers, make_scheduler

__all__ = ["Scheduler", "SchedulerContext", "available_schedulers", "check_scheduler", "make_scheduler"]
