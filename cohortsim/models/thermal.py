"""First-order thermal model of a compute module, solved exactly between power changes.

C dT/dt = P - (T - T_amb) / R  =>  T(t + dt) = T_inf + (T(t) - T_inf) exp(-dt / tau),
T_inf = T_amb + P R (docs/calibration.md §8). Above the throttle threshold service slows by
``slowdown_per_c`` per degree, capped at ``max_slowdown`` (clock throttling: latency ~ 1 / f).
"""

from __future__ import annotations

import math

from cohortsim.config.device import ThermalSpec


class Thermal:
    """Temperature state of one device."""

    __slots__ = ("ambient_c", "r_th", "tau_s", "_thr", "_slope", "_cap", "temp_c")

    def __init__(self, spec: ThermalSpec) -> None:
        self.ambient_c, self.r_th, self.tau_s = spec.ambient_c, spec.r_th_k_per_w, spec.tau_s
        self._thr, self._slope, self._cap = spec.throttle_c, spec.slowdown_per_c, spec.max_slowdown
        self.temp_c = spec.ambient_c

    def advance(self, dt: float, heat_w: float) -> None:
        """Move the temperature forward by dt seconds under constant heat_w (``Device.advance``
        has this step written out)."""
        t_inf = self.ambient_c + heat_w * self.r_th
        self.temp_c = t_inf + (self.temp_c - t_inf) * math.exp(-dt / self.tau_s)


    def slowdown(self) -> float:
        """Service-time multiplier at the current temperature (1 when cool)."""
        over = self.temp_c - self._thr
        if over <= 0.0:
            return 1.0
        return min(self._cap, 1.0 + self._slope * over)
