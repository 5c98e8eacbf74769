"""Typed configuration: the only gate between YAML and the simulator."""

from cohortsim.config.device import DeviceProfile
from cohortsim.config.loading import load_device, load_scenario, resolve_scenario_path
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError

__all__ = [
    "ConfigError",
    "DeviceProfile",
    "Scenario",
    "load_device",
    "load_scenario",
    "resolve_scenario_path",
]
