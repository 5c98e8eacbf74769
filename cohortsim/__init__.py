"""cohortsim: a discrete-event simulator of heterogeneous edge fleets (the COHORT system).

The curated API for scripting what-if scenarios::

    import cohortsim as cs
    sc = cs.load_scenario("paper-3robots")                      # bundled name or a YAML path
    sc2 = cs.with_changes(sc, {"fleet.jackal.battery.capacity_wh": 135})
    summary = cs.run(sc2, scheduler="auction", seed=0)
    print(summary.success("jackal"), summary.to_json())
"""

# first: the compiled hot modules are imported only when their build matches the sources
from cohortsim.core import accel as _accel

_accel.install()

from cohortsim.api import run
from cohortsim.config.loading import (
    bundled_devices,
    bundled_scenarios,
    load_device,
    load_scenario,
    with_changes,
)
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError
from cohortsim.core.version import __version__
from cohortsim.experiments.conformance import check_scheduler
from cohortsim.kernel.world import ConservationError, World
from cohortsim.metrics.summary import Summary, summarize
from cohortsim.protocol.observation import OBS_FIELDS, BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.schedulers import Scheduler, SchedulerContext, available_schedulers, make_scheduler

__all__ = [
    "OBS_FIELDS",
    "BidderView",
    "ConfigError",
    "ConservationError",
    "Scenario",
    "Scheduler",
    "SchedulerContext",
    "StageRequest",
    "Summary",
    "World",
    "__version__",
    "available_schedulers",
    "bundled_devices",
    "check_scheduler",
    "bundled_scenarios",
    "load_device",
    "load_scenario",
    "make_scheduler",
    "run",
    "summarize",
    "with_changes",
]
