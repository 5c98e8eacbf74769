"""A device of the fleet: queues, power, battery, thermal state, radio position and presence.

Power is piecewise constant between events. Every change of load (a stage starting or ending,
a transfer starting or ending, a failure) first calls :meth:`Device.advance`, which integrates
energy, heat and utilisation exactly over the segment that just ended.
"""

from __future__ import annotations

from math import exp as _exp

import simpy

from cohortsim.config.device import DeviceProfile
from cohortsim.config.scenario import FleetMember
from cohortsim.config.workload import STAGES
from cohortsim.models.battery import Battery
from cohortsim.models.compute import Placement, place_stage
from cohortsim.models.mobility import Mobility, Static
from cohortsim.models.sharing import SharedProcessor
from cohortsim.models.slots import Slots
from cohortsim.models.thermal import Thermal

POWER_EWMA_S = 60.0
"""Time constant of the 'recent mean power' behind battery_horizon, s."""


class Device:
    """One robot or executor node inside a running world."""

    def __init__(self, env: simpy.Environment, index: int, member: FleetMember,
                 profile: DeviceProfile, mobility: Mobility) -> None:
        self.env = env
        self.index = index
        self.id = member.id
        self.role = member.role
        self.profile = profile
        self.mobility = mobility
        self._init_compute(env, profile)
        self.battery = Battery(profile.battery, member.initial_soc)
        self.thermal = Thermal(profile.thermal)
        self.eirp_dbm = profile.radio.tx_power_dbm + profile.radio.antenna_gain_dbi
        self.rx_gain_dbi = profile.radio.antenna_gain_dbi
        self._init_state(mobility)
        self._init_power(profile, mobility)
        self._recompute()

    def _init_compute(self, env: simpy.Environment, profile: DeviceProfile) -> None:
        """The processors' lines, the callback model's executors and shared processors, and
        where each stage runs."""
        comp = profile.compute
        cpu = Slots(env, comp.cpu_slots)
        gpu = Slots(env, comp.gpu_slots) if comp.gpu_slots > 0 else cpu  # no GPU: no GPU placement
        self.lines: dict[str, Slots] = {"cpu": cpu, "gpu": gpu}
        """The stage model: the FIFO line in front of each processor's slots. The callback
        model's fifo GPU uses ``lines["gpu"]`` for its kernels."""
        self.callbacks = comp.callbacks
        """Stages run as ROS 2 callbacks (``kernel.frames.serve_callback``), not the stage model."""
        self.executors: dict[str, Slots] = (
            {s: Slots(env, comp.executor_threads) for s in STAGES} if comp.executor_threads > 0 else {})
        """The callback model: one executor line per module (stage), FIFO."""
        self.time_sliced = comp.gpu_sharing == "time_sliced"
        self.gpu_shared = SharedProcessor(env, max(1, comp.gpu_slots), comp.gpu_context_loss,
                                          self._gpu_load) if self.callbacks else None
        """The callback model's time-sliced GPU (processor sharing)."""
        self.cpu_shared = SharedProcessor(env, comp.cores, 0.0, self._cpu_load) if self.callbacks else None
        """The callback model's cores, shared by every runnable CPU phase."""
        self.line_backlog_s: dict[str, float] = {s: 0.0 for s in STAGES}
        """The callback model: mean callback seconds queued or running in each executor line."""
        self.placements: dict[str, tuple[Placement, ...]] = {s: place_stage(profile, s) for s in STAGES}
        self.placement: dict[str, Placement | None] = {
            s: (p[0] if p else None) for s, p in self.placements.items()}

    def _init_state(self, mobility: Mobility) -> None:
        """Membership, load counters and the integrals, all at time 0."""
        # presence: 'present' = in the fleet and powered; 'alive' = compute up (not crashed);
        # 'accepting' = answers calls for bids (false while leaving gracefully).
        self.present = True
        self.alive = True
        self.accepting = True
        self.dead_battery = False
        self.hold_down = False  # a scheduled fail: no random repair brings it back, only a join
        self.failures = 0
        # load counters (drive power) and expected outstanding work (drives bids)
        self.n_gpu = 0
        self.n_cpu = 0
        self.n_tx = 0
        self.n_rx = 0
        self.ram_busy_mb = 0.0
        self.queued = 0
        self.backlog_s = {"gpu": 0.0, "cpu": 0.0}
        # integrals
        self._t = 0.0
        self._dist = mobility.state(0.0)[2]
        self._moves = not isinstance(mobility, Static)  # a static device travels no distance
        self._distance_m = mobility.distance_m
        self.gpu_busy_s = 0.0
        self.cpu_util_s = 0.0
        self.compute_j = 0.0
        self.total_j = 0.0
        self.mean_power_w = 0.0
        self.stages_run = 0

    def _init_power(self, profile: DeviceProfile, mobility: Mobility) -> None:
        """The power formula's constants, and the most the device can draw (the battery
        watchdog's bound)."""
        comp, pw = profile.compute, profile.power
        self._cpu_slots = comp.cores if comp.callbacks else comp.cpu_slots
        self._gpu_slots = max(1, comp.gpu_slots)
        self._cpu_base = comp.cpu_base_util
        self._cpu_per_gpu = comp.cpu_util_per_gpu_stage
        self._cpu_idle, self._cpu_dyn = pw.cpu_idle_w, pw.cpu_peak_w - pw.cpu_idle_w
        self._gpu_idle, self._gpu_dyn = pw.gpu_idle_w, pw.gpu_peak_w - pw.gpu_idle_w
        self._payload = pw.payload_base_w
        self._tx_w, self._rx_w = pw.radio_tx_w, pw.radio_rx_w
        self._platform = pw.platform_base_w
        self._motion = pw.motion_w_per_mps
        self.max_power_w = (pw.cpu_peak_w + pw.gpu_peak_w + self._payload + self._platform
                            + self._motion * mobility.max_speed_mps + 8 * (self._tx_w + self._rx_w))

    # ------------------------------------------------------------------ power and state
    def _recompute(self) -> None:
        """Derive instantaneous power from the load counters and the flags (after they changed)."""
        self.platform_on = self.present and not self.dead_battery
        if self.alive and self.present:
            self.radio_w = self.n_tx * self._tx_w + self.n_rx * self._rx_w
            self._load_changed()  # the processor terms and the total
        else:
            self.cpu_util = self.gpu_util = self.heat_w = self.compute_w = self.radio_w = 0.0
            self.power_w = self.compute_w + self.radio_w + (self._platform if self.platform_on else 0.0)

    def _load_changed(self) -> None:
        """The processor terms of the power after ``n_cpu`` or ``n_gpu`` moved, and the total;
        the radio's term (kept by ``radio``) and the platform's (moved only by ``set_state``)
        stand. A device that is off draws nothing from its processors: nothing moves."""
        if self.alive and self.present:
            # what top and nvidia-smi report: the share of cores busy, the share of time a
            # kernel runs (the callback model may hold more jobs than servers: they share them)
            n_cpu, n_gpu = self.n_cpu, self.n_gpu
            cores, gpus = self._cpu_slots, self._gpu_slots
            util = (self._cpu_base + (n_cpu if n_cpu < cores else cores) / cores
                    + self._cpu_per_gpu * n_gpu)
            self.cpu_util = util if util < 1.0 else 1.0
            self.gpu_util = (n_gpu if n_gpu < gpus else gpus) / gpus
            heat = self._cpu_idle + self._cpu_dyn * self.cpu_util + self._gpu_idle + self._gpu_dyn * self.gpu_util
            self.heat_w = heat
            self.compute_w = heat + self._payload
            self.power_w = self.compute_w + self.radio_w + (self._platform if self.platform_on else 0.0)

    def advance(self, now: float) -> None:
        """Integrate energy, heat and utilisation over [last change, now] at constant power.

        The hot path's most frequent call (about 7 integrations a stage). The thermal step and
        the battery drain stay the models' own methods, so each model has one version; written
        out here they would save a call each, a few per cent of a mission at most."""
        dt = now - self._t
        if dt <= 0.0:
            return
        self._t = now
        self.gpu_busy_s += self.gpu_util * dt
        self.cpu_util_s += self.cpu_util * dt
        self.thermal.advance(dt, self.heat_w)
        joules = self.power_w * dt
        if self._moves:
            dist = self._distance_m(now)
            if self.platform_on:
                joules += self._motion * (dist - self._dist)
            self._dist = dist
        self.compute_j += self.compute_w * dt
        self.total_j += joules
        self.battery.drain(joules)
        self.mean_power_w += (1.0 - _exp(-dt / POWER_EWMA_S)) * (joules / dt - self.mean_power_w)

    def enqueue(self, processor: str, mean_s: float, stage: str | None = None, callback_s: float = 0.0) -> None:
        """A stage now waits for or runs on ``processor``: it counts in the queue length and its
        mean service in the backlog that the device's bids and observations read. Under the
        callback model (``stage`` given) its mean callback also counts in its module's executor
        line."""
        self.queued += 1
        self.backlog_s[processor] += mean_s
        if stage is not None:
            self.line_backlog_s[stage] += callback_s

    def dequeue(self, processor: str, mean_s: float, stage: str | None = None, callback_s: float = 0.0) -> None:
        """The stage that ``enqueue`` counted has ended, or was interrupted."""
        self.queued -= 1
        self.backlog_s[processor] -= mean_s
        if stage is not None:
            self.line_backlog_s[stage] -= callback_s

    def busy(self, now: float, processor: str, delta: int, ram_mb: float) -> None:
        """A stage starts (delta=+1) or ends (delta=-1) on a processor."""
        self.advance(now)
        if processor == "gpu":
            self.n_gpu += delta
        else:
            self.n_cpu += delta
        self.ram_busy_mb += delta * ram_mb
        self._load_changed()

    def _gpu_load(self, now: float, active: int) -> None:
        """The time-sliced GPU's count of active kernels changed (callback model)."""
        self.advance(now)
        self.n_gpu = active
        self._load_changed()

    def _cpu_load(self, now: float, active: int) -> None:
        """The cores' count of runnable CPU phases changed (callback model)."""
        self.advance(now)
        self.n_cpu = active
        self._load_changed()

    def radio(self, now: float, tx: int, rx: int) -> None:
        """A transfer starts (+1) or ends (-1) as sender (tx) or receiver (rx)."""
        self.advance(now)
        self.n_tx += tx
        self.n_rx += rx
        if self.alive and self.present:  # only the radio term moves (_recompute, in part)
            self.radio_w = self.n_tx * self._tx_w + self.n_rx * self._rx_w
            self.power_w = self.compute_w + self.radio_w + (self._platform if self.platform_on else 0.0)

    def set_state(self, now: float, *, present: bool | None = None, alive: bool | None = None,
                  accepting: bool | None = None, dead_battery: bool | None = None) -> None:
        """Change presence flags at ``now`` (energy up to now is charged at the old power)."""
        self.advance(now)
        if present is not None:
            self.present = present
        if alive is not None:
            self.alive = alive
        if accepting is not None:
            self.accepting = accepting
        if dead_battery is not None:
            self.dead_battery = dead_battery
        self._recompute()

    # ------------------------------------------------------------------ what a bidder knows
    @property
    def available(self) -> bool:
        """Answers calls for bids: in the fleet, up and not leaving."""
        return self.present and self.alive and self.accepting

    def position(self, now: float) -> tuple[float, float]:
        x, y, _ = self.mobility.state(now)
        return x, y


    @property
    def ram_util(self) -> float:
        return min(1.0, self.ram_busy_mb / self.profile.compute.ram_mb)
