"""Battery with exact energy accounting (coulomb counting, docs/calibration.md §7).

Power is piecewise constant between events, so the energy of each segment is P * dt exactly;
there is no fixed tick. Motion energy is k * distance, also exact for piecewise-linear paths.
"""

from __future__ import annotations

from cohortsim.config.device import BatterySpec

J_PER_WH = 3600.0


class Battery:
    """Charge state of one pack; energies in joules."""

    __slots__ = ("capacity_j", "cutoff_soc", "mains", "energy_j", "initial_soc")

    def __init__(self, spec: BatterySpec, initial_soc: float) -> None:
        self.capacity_j = spec.capacity_wh * J_PER_WH
        self.cutoff_soc = spec.cutoff_soc
        self.mains = spec.mains_powered
        self.initial_soc = initial_soc
        self.energy_j = initial_soc * self.capacity_j

    @property
    def soc(self) -> float:
        """State of charge as a fraction."""
        return self.energy_j / self.capacity_j

    @property
    def usable_j(self) -> float:
        """Energy left before the cutoff SoC, J (never negative)."""
        return max(0.0, self.energy_j - self.cutoff_soc * self.capacity_j)

    def drain(self, joules: float) -> None:
        """Remove energy (mains-powered nodes keep their charge)."""
        if not self.mains:
            self.energy_j -= joules

    def horizon_s(self, mean_power_w: float) -> float:
        """battery_horizon: usable energy / recent mean power, s (capped at one week)."""
        if self.mains or mean_power_w <= 0:
            return 604_800.0
        return min(604_800.0, self.usable_j / mean_power_w)
