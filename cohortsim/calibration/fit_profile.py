"""Recordings of one device -> a fitted ``DeviceProfile`` and the radio's fitted parameters.

What comes from where (docs/recordings.md, "What calibrate fits"):
- each (stage, processor) the device ran: its service times, end - start of its stage events;
- each processor's idle and peak power: its rail's power against its utilisation
  (diagnostics), and the compute payload: module power less the rails;
- the platform's power at rest and per m/s: battery power less the compute module's, against
  the odometry's speed, at the battery's stamps (the radio's few watts land in the base);
- the usable battery energy: SoC against the energy the battery delivered;
- path loss (exponent, reference loss, shadowing sigma): the link's RSSI against the distance
  from the odometry to the access point (``/tf_static``), given the device's radiated power and
  gain (from the base profile) and the access point's (from the network settings);
- the RTT's base, knee and slope: RTT against RSSI.

Several recordings pool their samples; the battery fit gives each its own starting charge.
Everything the recordings do not inform stays as in the base profile, and the result says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from cohortsim.calibration import fits
from cohortsim.calibration.fits import Fit, FitError
from cohortsim.config.device import DeviceProfile
from cohortsim.config.loading import validate_device
from cohortsim.config.scenario import Network
from cohortsim.core.errors import ConfigError, format_validation_error
from cohortsim.formats.tables import DIAGNOSTICS_TOPIC, STAGE_TOPIC, Tables, topic

PARTS = ("service", "power", "platform", "battery", "radio")
"""What ``--keep`` can leave as in the base profile (no fit, no error)."""


@dataclass
class Calibration:
    """The fitted profile and network, every fit behind them, and what was kept and why."""

    device: str
    profile: DeviceProfile
    network: Network
    fits: list[Fit]
    kept: list[str] = field(default_factory=list)

    @property
    def warnings(self) -> list[str]:
        return [w for f in self.fits if (w := f.warning)]


def _arr(col: list) -> np.ndarray:
    return np.asarray(col, dtype=float)


def service_samples(tables: Tables, device: str) -> dict[tuple[str, str], list[float]]:
    """(stage, processor) -> the device's service times, end - start of each stage it ran.

    Starts and ends pair by (frame, host, pipeline, stage), in order: a stage run again after a
    failure is a second pair. A start with no end (the run stopped, or the device failed) is
    left out."""
    s = tables.of("stages", device)
    open_: dict[tuple, list[float]] = {}
    out: dict[tuple[str, str], list[float]] = {}
    for i, t in enumerate(s["t"]):
        key = (s["frame_id"][i], s["host"][i], s["pipeline"][i], s["stage"][i])
        if s["event"][i] == "start":
            open_.setdefault(key, []).append(t)
        elif open_.get(key):
            t0 = open_[key].pop(0)
            out.setdefault((s["stage"][i], s["processor"][i]), []).append(t - t0)
    return out


def _rows(recordings: list[Tables], table: str, device: str, topic_name: str, part: str,
          required: bool = True) -> list[dict[str, list]]:
    """The device's rows of ``table`` in each recording that has them."""
    found = [r.of(table, device) for r in recordings]
    found = [f for f in found if f["t"]]
    if not found and required:
        where = recordings[0].source if len(recordings) == 1 else f"{len(recordings)} recordings"
        raise ConfigError([f"{where}: no {topic(device, topic_name)} messages for {device} "
                           f"(needed for the {part} fit; --keep {part} keeps the base profile's)"])
    return found


def calibrate(recordings: list[Tables], device: str, base: DeviceProfile, network: Network, *,
              name: str, empirical: bool = False, keep: tuple[str, ...] = ()) -> Calibration:
    """Fit ``device``'s profile from ``recordings``, starting from ``base``. A ``FitError`` or a
    missing topic becomes a ConfigError naming it."""
    if not any(device in r.devices() for r in recordings):
        have = sorted({d for r in recordings for d in r.devices()})
        raise ConfigError([f"{recordings[0].source}: no records of device {device!r} "
                           f"(it has {', '.join(have) or 'none'}; choose one with --device)"])
    data: dict[str, Any] = base.model_dump(mode="json")
    data["name"] = name
    data["description"] = f"Calibrated from recordings of {device}, starting from the {base.name} profile."
    net: dict[str, Any] = network.model_dump(mode="json")
    done: list[Fit] = []
    kept: list[str] = [f"{p}: kept from the base profile (--keep)" for p in keep]
    if base.compute.callbacks and "service" not in keep:
        # a recording's stage times are whole callbacks (CPU phases, executor wait, a shared
        # GPU): fitting them as kernel times would count the phases twice
        keep = (*keep, "service")
        kept.append(f"service: kept from the base profile ({base.name} runs stages as ROS 2 callbacks, and "
                    "a recorded stage time is a whole callback, which this fit does not split into phases)")
    try:
        if "service" not in keep:
            _service(recordings, device, data, done, kept, empirical)
        if "power" not in keep:
            _power(recordings, device, base, data, done, kept)
        if "platform" not in keep:
            _platform(recordings, device, data, done, kept)
        if "battery" not in keep:
            _battery(recordings, device, base, data, done, kept)
        if "radio" not in keep:
            _radio(recordings, device, base, network, net, done, kept)
    except FitError as exc:
        raise ConfigError([f"{exc} (--keep PART keeps the base profile's; parts: {', '.join(PARTS)})"]) from None

    profile = validate_device(data, source=f"the profile fitted for {device}")
    try:
        fitted_net = Network.model_validate(net)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, net, Network),
                          source="the fitted network settings are not valid") from None
    return Calibration(device, profile, fitted_net, done, kept)


def _service(recordings: list[Tables], device: str, data: dict, done: list[Fit], kept: list[str],
             empirical: bool) -> None:
    samples: dict[tuple[str, str], list[float]] = {}
    for r in recordings:
        for key, xs in service_samples(r, device).items():
            samples.setdefault(key, []).extend(xs)
    where = topic(device, STAGE_TOPIC)
    if not samples:
        raise ConfigError([f"{recordings[0].source}: no stage events with an end for {device} on {where} "
                           "(needed for the service fits; --keep service keeps the base profile's)"])
    fitted = 0
    for (stage, proc), xs in sorted(samples.items()):
        if stage not in data["stages"]:
            raise ConfigError([f"{where}: stage {stage!r} is not in the base profile (give a --profile that has it)"])
        if proc not in ("gpu", "cpu"):
            raise ConfigError([f"{where}: processor {proc!r} of stage {stage!r} must be gpu or cpu"])
        what = f"service {stage} on the {proc}"
        if len(xs) < fits.MIN_SAMPLES:
            kept.append(f"{what}: {len(xs)} samples < {fits.MIN_SAMPLES}, kept from the base profile")
            continue
        f = fits.lognormal(np.asarray(xs), what)
        done.append(f)
        fitted += 1
        data["stages"][stage][proc] = ({"kind": "empirical", "samples_s": [float(x) for x in xs]} if empirical
                                       else {"kind": "lognormal", "mean_s": f["mean_s"].value, "cv": f["cv"].value})
    if not fitted:
        most = max(len(v) for v in samples.values())
        raise ConfigError([f"{where}: no stage of {device} has {fits.MIN_SAMPLES} samples (the most: {most})"])


def _power(recordings: list[Tables], device: str, base: DeviceProfile, data: dict, done: list[Fit],
           kept: list[str]) -> None:
    rows = _rows(recordings, "diagnostics", device, DIAGNOSTICS_TOPIC, "power")
    col = {c: np.concatenate([_arr(d[c]) for d in rows]) for c in rows[0] if c not in ("t", "device")}
    rails = [("cpu", "cpu_util", "cpu_power_w")]
    if base.compute.gpu_slots > 0:
        rails.append(("gpu", "gpu_util", "gpu_power_w"))
    else:
        kept.append("power gpu: the base profile has no GPU")
    for proc, util, watts in rails:
        f = fits.power(col[util], col[watts], proc)
        done.append(f)
        data["power"][f"{proc}_idle_w"] = max(0.0, f[f"{proc}_idle_w"].value)
        data["power"][f"{proc}_peak_w"] = max(data["power"][f"{proc}_idle_w"], f[f"{proc}_peak_w"].value)
    payload = col["compute_power_w"] - col["cpu_power_w"] - col["gpu_power_w"]
    data["power"]["payload_base_w"] = max(0.0, float(payload.mean()))


def _battery_power(b: dict[str, list]) -> np.ndarray:
    return -_arr(b["voltage_v"]) * _arr(b["current_a"])  # ROS: current < 0 while discharging


def _platform(recordings: list[Tables], device: str, data: dict, done: list[Fit], kept: list[str]) -> None:
    speeds, watts = [], []
    for r in recordings:
        b = r.of("battery", device)
        if not b["t"]:
            continue
        d = _rows([r], "diagnostics", device, DIAGNOSTICS_TOPIC, "platform")[0]
        o = _rows([r], "odom", device, "odom", "platform")[0]
        t = _arr(b["t"])
        watts.append(_battery_power(b) - np.interp(t, _arr(d["t"]), _arr(d["compute_power_w"])))
        speeds.append(np.interp(t, _arr(o["t"]), _arr(o["speed_mps"])))
    if not watts:
        kept.append("platform: no battery messages to fit it from, kept from the base profile")
        return
    speed, w = np.concatenate(speeds), np.concatenate(watts)
    try:
        f = fits.platform(speed, w)
    except FitError:
        if len(w) < fits.MIN_SAMPLES:
            raise
        kept.append("motion_w_per_mps: the device never moved, kept from the base profile")
        data["power"]["platform_base_w"] = max(0.0, float(w.mean()))
        return
    done.append(f)
    data["power"]["platform_base_w"] = max(0.0, f["platform_base_w"].value)
    data["power"]["motion_w_per_mps"] = max(0.0, f["motion_w_per_mps"].value)


def _battery(recordings: list[Tables], device: str, base: DeviceProfile, data: dict, done: list[Fit],
             kept: list[str]) -> None:
    if base.battery.mains_powered:
        kept.append("battery: mains-powered in the base profile, nothing to fit")
        return
    rows = _rows(recordings, "battery", device, "battery", "battery")
    seg = np.concatenate([np.full(len(b["t"]), k) for k, b in enumerate(rows)])
    f = fits.battery(np.concatenate([_arr(b["t"]) for b in rows]), np.concatenate([_arr(b["soc"]) for b in rows]),
                     np.concatenate([_battery_power(b) for b in rows]), seg)
    data["battery"]["capacity_wh"] = f["capacity_wh"].value
    done.append(f)


def _radio(recordings: list[Tables], device: str, base: DeviceProfile, network: Network, net: dict,
           done: list[Fit], kept: list[str]) -> None:
    rssi, rtt, dist = [], [], []
    no_ap = False
    for r in _rows(recordings, "links", device, DIAGNOSTICS_TOPIC, "radio"):
        up = np.array(r["up"], dtype=bool)
        if not up.any():
            continue
        rssi.append(_arr(r["rssi_dbm"])[up])
        rtt.append(_arr(r["rtt_ms"])[up] / 1000.0)
    for rec in recordings:
        lk = rec.of("links", device)
        up = np.array(lk["up"], dtype=bool)
        if not up.any():
            continue
        ap = rec.data["access_point"]
        if not ap["x_m"] or {p for p, u in zip(lk["peer"], up, strict=True) if u} != {"access_point"}:
            no_ap = True
            continue
        o = _rows([rec], "odom", device, "odom", "radio")[0]
        t = _arr(lk["t"])[up]
        x = np.interp(t, _arr(o["t"]), _arr(o["x_m"]))
        y = np.interp(t, _arr(o["t"]), _arr(o["y_m"]))
        dist.append(np.hypot(x - ap["x_m"][0], y - ap["y_m"][0]))
    if not rssi:
        raise FitError(f"{topic(device, DIAGNOSTICS_TOPIC)}: the link of {device} is never up")
    all_rssi = np.concatenate(rssi)
    f = fits.rtt(all_rssi, np.concatenate(rtt))
    done.append(f)
    net["rtt"] = {"base_s": max(0.0, f["base_s"].value), "knee_dbm": f["knee_dbm"].value,
                  "slope_s_per_db": f["slope_s_per_db"].value}
    if no_ap or not dist:
        kept.append("path loss: needs links to an access point whose position is on /tf_static; "
                    "kept from the network settings")
        return
    eirp = base.radio.tx_power_dbm + base.radio.antenna_gain_dbi
    k = min(eirp, network.access_point_tx_power_dbm) + base.radio.antenna_gain_dbi
    f = fits.path_loss(np.concatenate(dist), all_rssi, k, network.path_loss.reference_distance_m)
    done.append(f)
    net["path_loss"].update(exponent=f["exponent"].value, reference_loss_db=f["reference_loss_db"].value)
    net["shadowing"]["sigma_db"] = f["sigma_db"].value
