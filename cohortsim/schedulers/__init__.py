"""Schedulers: the plugin contract, the registry, and the built-ins."""

from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.registry import available_schedulers, make_scheduler
from cohortsim.schedulers.conformance import check_scheduler

__all__ = ["Scheduler", "SchedulerContext", "available_schedulers", "check_scheduler", "make_scheduler"]
