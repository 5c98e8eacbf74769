"""Device profile schema: one YAML per platform in ``devices/`` (sources: docs/calibration.md)."""

from __future__ import annotations

from pydantic import Field, model_validator

from cohortsim.config.base import Strict
from cohortsim.config.distributions import Distribution

MAX_POWER_W = 10_000.0
"""The most any one power figure may be (10 kW; a robot's computers draw well under 1 kW). The
battery's watchdog wakes in steps of usable energy / peak power, so an absurd peak would make
a run take millions of steps."""

class ComputeSpec(Strict):
    """Processors and memory of a device."""

    gpu_slots: int = Field(ge=0, le=64, description="Concurrent GPU kernels (capacity of the GPU queue); 0 means no GPU.")
    vram_mb: float = Field(ge=0, description="Total GPU memory in MiB (0 without a GPU).")
    vram_reserved_mb: float = Field(0.0, ge=0, description="GPU memory held by the OS, drivers and other processes, in MiB.")
    cpu_slots: int = Field(ge=1, le=256, description="Concurrent CPU inference jobs (capacity of the CPU queue).")
    ram_mb: float = Field(gt=0, description="System memory available to perception models, in MiB.")
    cpu_base_util: float = Field(0.0, ge=0, le=1, description="Background CPU load (ROS, navigation) as a fraction of CPU capacity.")
    cpu_util_per_gpu_stage: float = Field(0.0, ge=0, le=1, description="CPU load (fraction of CPU capacity) while a GPU stage runs: pre/post-processing.")


class StageCost(Strict):
    """Service time and memory of one pipeline stage on this device."""

    gpu: Distribution | None = Field(None, description="Service time on the GPU; null when the stage cannot use the GPU here.")
    cpu: Distribution | None = Field(None, description="Service time on the CPU fallback; null when the CPU cannot run it.")
    vram_mb: float = Field(0.0, ge=0, description="GPU memory the model needs, in MiB (VRAM check: GPU only if it fits).")
    ram_mb: float = Field(0.0, ge=0, description="System memory the model needs on either processor, in MiB.")


class PowerSpec(Strict):
    """Power model: compute (CPU, GPU, payload) and platform (base, motion) sinks, in watts."""

    cpu_idle_w: float = Field(ge=0, le=MAX_POWER_W, description="CPU package power when idle, W.")
    cpu_peak_w: float = Field(ge=0, le=MAX_POWER_W, description="CPU package power at full utilisation, W.")
    gpu_idle_w: float = Field(0.0, ge=0, le=MAX_POWER_W, description="GPU board power when idle, W.")
    gpu_peak_w: float = Field(0.0, ge=0, le=MAX_POWER_W, description="GPU board power at full utilisation, W.")
    payload_base_w: float = Field(0.0, ge=0, le=MAX_POWER_W, description="Constant compute-payload power (carrier board, sensors), counted as compute energy, W.")
    radio_tx_w: float = Field(ge=0, le=MAX_POWER_W, description="Extra radio power while transmitting, W.")
    radio_rx_w: float = Field(ge=0, le=MAX_POWER_W, description="Extra radio power while receiving, W.")
    platform_base_w: float = Field(ge=0, le=MAX_POWER_W, description="Platform power at rest (drives, controllers, sensors), W; not compute energy.")
    motion_w_per_mps: float = Field(0.0, ge=0, le=MAX_POWER_W, description="Extra locomotion power per m/s of speed, W/(m/s).")

    @model_validator(mode="after")
    def _peaks_above_idle(self) -> PowerSpec:
        if self.cpu_peak_w < self.cpu_idle_w:
            raise ValueError("cpu_peak_w must be >= cpu_idle_w")
        if self.gpu_peak_w < self.gpu_idle_w:
            raise ValueError("gpu_peak_w must be >= gpu_idle_w")
        return self


class BatterySpec(Strict):
    """Battery pack."""

    capacity_wh: float = Field(gt=0, description="Usable pack energy at 100 % SoC, Wh.")
    cutoff_soc: float = Field(0.05, ge=0, lt=1, description="SoC (fraction) at which the device shuts down.")
    mains_powered: bool = Field(False, description="True for a node on mains power: SoC never falls.")


class ThermalSpec(Strict):
    """First-order thermal model of the compute module: C dT/dt = P - (T - T_amb) / R."""

    ambient_c: float = Field(25.0, description="Ambient temperature, deg C.")
    r_th_k_per_w: float = Field(gt=0, description="Thermal resistance, K/W (steady T = ambient + P R).")
    tau_s: float = Field(gt=0, description="Thermal time constant R C, seconds.")
    throttle_c: float = Field(description="Temperature above which service slows, deg C.")
    slowdown_per_c: float = Field(0.01, ge=0, description="Fractional service-time increase per deg C above throttle_c.")
    max_slowdown: float = Field(2.0, ge=1, description="Largest service-time multiplier from throttling.")


class RadioSpec(Strict):
    """Wi-Fi front end."""

    tx_power_dbm: float = Field(description="Transmit power, dBm.")
    antenna_gain_dbi: float = Field(0.0, description="Antenna gain, dBi (added on both transmit and receive).")


class MobilitySpec(Strict):
    """Platform motion limits."""

    max_speed_mps: float = Field(ge=0, description="Top speed, m/s (0 for a static node).")


class DeviceProfile(Strict):
    """A platform: compute, per-stage costs, power, battery, thermal, radio and motion."""

    name: str = Field(min_length=1, description="Profile name (e.g. husky).")
    description: str = Field("", description="Free text: the hardware this profile models.")
    compute: ComputeSpec = Field(description="Processors and memory.")
    stages: dict[str, StageCost] = Field(description="Per-stage service times and memory, keyed by stage name.")
    power: PowerSpec = Field(description="Power model.")
    battery: BatterySpec = Field(description="Battery pack.")
    thermal: ThermalSpec = Field(description="Thermal model.")
    radio: RadioSpec = Field(description="Wi-Fi radio.")
    mobility: MobilitySpec = Field(description="Motion limits.")
