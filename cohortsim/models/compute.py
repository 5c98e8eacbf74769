"""Where a stage runs on a device and how long it takes (the VRAM check and service sampling).

Service times use one standard-normal draw ``z`` per (frame, stage), drawn by the workload's
stream, mapped through the executor's distribution. The same frame stage therefore gets the same
quantile whichever device wins it: common random numbers across schedulers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from cohortsim.config.device import DeviceProfile
from cohortsim.config.distributions import (
    Deterministic,
    Empirical,
    Exponential,
    LogNormal,
    mean_of,
)
from cohortsim.config.workload import STAGES

_SQRT2 = math.sqrt(2.0)


class Sampler:
    """Maps a standard-normal draw z to a service time from one distribution."""

    __slots__ = ("kind", "mean_s", "_mu", "_sigma", "_samples")

    def __init__(self, dist: LogNormal | Exponential | Deterministic | Empirical) -> None:
        self.mean_s = mean_of(dist)
        # each kind reads only what it sets below
        self._samples: tuple[float, ...] = ()
        self._mu = self._sigma = 0.0
        if isinstance(dist, LogNormal):
            self.kind = "lognormal" if dist.cv > 0 else "deterministic"
            self._sigma = math.sqrt(math.log1p(dist.cv**2))
            self._mu = math.log(dist.mean_s) - 0.5 * self._sigma**2
        elif isinstance(dist, Exponential):
            self.kind = "exponential"
        elif isinstance(dist, Deterministic):
            self.kind = "deterministic"
        else:
            self.kind = "empirical"
            self._samples = tuple(dist.samples_s)

    def __call__(self, z: float) -> float:
        kind = self.kind
        if kind == "lognormal":
            return math.exp(self._mu + self._sigma * z)
        if kind == "deterministic":
            return self.mean_s
        tail = 0.5 * math.erfc(z / _SQRT2)  # 1 - Phi(z), in (0, 1)
        if kind == "exponential":
            return -self.mean_s * math.log(tail)
        n = len(self._samples)
        return self._samples[min(n - 1, int((1.0 - tail) * n))]


Processor = Literal["gpu", "cpu"]


@dataclass(frozen=True, slots=True)
class Placement:
    """A stage's processor on one device, with its sampler and memory needs."""

    processor: Processor
    sampler: Sampler
    ram_mb: float
    dyn_power_w: float = 0.0
    """Power above idle while the stage runs: the whole GPU, or one CPU slot's share."""
    slots: int = 1
    """Stages the processor runs at once on this device."""
    stage: str = ""
    """The stage (the ROS 2 module whose executor line runs it, in the callback model)."""
    cpu_in_s: float = 0.0
    """Callback model: CPU seconds before the kernels (deserialize the input, pre-process)."""
    cpu_out_s: float = 0.0
    """Callback model: CPU seconds after them (post-process, serialize the output)."""
    phase_cv: float = 0.0
    """Callback model: the CPU phases' coefficient of variation (log-normal, mean 1 factor)."""
    deserialize_s: float = 0.0
    """Callback model: the part of ``cpu_in_s`` that deserializes the input message (the rest
    pre-processes); the trace splits the measured phase in this proportion."""
    serialize_s: float = 0.0
    """Callback model: the part of ``cpu_out_s`` that serializes the output (the rest
    post-processes)."""
    mean_s: float = field(init=False)
    """The sampler's mean service time, s (a field: bids read it for every bidder)."""
    phase: Sampler = field(init=False)
    """Maps the stage's draw z to the CPU phases' factor (mean 1)."""
    callback_s: float = field(init=False)
    """A callback's mean time with its processors to itself: CPU phases plus the kernels, s."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean_s", self.sampler.mean_s)
        object.__setattr__(self, "phase", Sampler(LogNormal(kind="lognormal", mean_s=1.0, cv=self.phase_cv)))
        object.__setattr__(self, "callback_s", self.cpu_in_s + self.sampler.mean_s + self.cpu_out_s)


def place_stage(profile: DeviceProfile, stage: str) -> tuple[Placement, ...]:
    """Where a stage can run here, default first: the GPU if the device has one and the model
    fits in free VRAM, then the CPU. Empty when neither can run it (infeasible here).

    Free VRAM is total minus the reserved share (drivers, desktop, other processes). The local
    Baseline always uses the default; a bidder may offer its CPU instead when that is quicker.
    """
    cost = profile.stages.get(stage)
    if cost is None or cost.ram_mb > profile.compute.ram_mb:
        return ()
    comp = profile.compute
    free_vram = comp.vram_mb - comp.vram_reserved_mb
    pw = profile.power
    spec = STAGES[stage]
    # the callback model's CPU phases: the message's bytes and the stage's own pre/post work
    deser = comp.deserialize_s_per_mb * spec.input_bytes / 1e6
    ser = comp.serialize_s_per_mb * spec.output_bytes / 1e6
    cpu_in = cost.pre_s + deser
    cpu_out = cost.post_s + ser
    cpus = comp.cores if comp.callbacks else comp.cpu_slots
    out = []
    if cost.gpu is not None and comp.gpu_slots > 0 and cost.vram_mb <= free_vram:
        out.append(Placement("gpu", Sampler(cost.gpu), cost.ram_mb, pw.gpu_peak_w - pw.gpu_idle_w,
                             comp.gpu_slots, stage, cpu_in, cpu_out, comp.cpu_phase_cv, deser, ser))
    if cost.cpu is not None:
        out.append(Placement("cpu", Sampler(cost.cpu), cost.ram_mb,
                             (pw.cpu_peak_w - pw.cpu_idle_w) / cpus, cpus, stage, cpu_in, cpu_out,
                             comp.cpu_phase_cv, deser, ser))
    return tuple(out)
