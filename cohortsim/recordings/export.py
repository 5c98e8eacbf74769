"""A simulated run as a recording: run folder -> ``Tables`` -> ROS 2 bag, MCAP or CSV.

What each record is, from the run folder (``cohortsim run --out``):
- odometry: the telemetry's position at each sample; the speed is the distance from the last
  sample over the time between (the mean speed of the interval, which is what motion energy
  is charged on);
- battery: the SoC, and the current of the mean total power drawn over the interval that ends
  at the sample (from the telemetry's cumulative ``total_energy_wh``, as a battery monitor's
  coulomb counter integrates it), at ``NOMINAL_VOLTAGE_V``;
- diagnostics: CPU and GPU utilisation, temperature, queue length, and the power of the CPU
  and GPU rails and of the whole compute module. The simulator samples utilisation; the rails
  follow from it by the device's own power model (idle + (peak - idle) x utilisation), as
  they do inside the simulator;
- links: the RSSI and RTT of the link the device reports (to the access point, or to its
  nearest peer in ad-hoc mode), empty while the link is down, as a real radio reports none;
  a crashed device's computer publishes neither diagnostics nor links;
- stage events: a ``start`` and an ``end`` per executed stage, on the executor's topic;
- the access point's position as a static transform.

Nothing is published for a device while it is out of the fleet (before a join, after a leave).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

from cohortsim.config.loading import read_yaml, resolve_profiles, validate_scenario
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.formats.tables import (
    COLUMNS,
    DIAGNOSTICS_TOPIC,
    MSGTYPES,
    NOMINAL_VOLTAGE_V,
    STAGE_TOPIC,
    TF_STATIC,
    Tables,
    topic,
)

NEEDED = ("summary.json", "trace.csv", "telemetry.csv", "scenario.yaml")


def _csv_rows(path: Path, need: tuple[str, ...]) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in need if c not in (reader.fieldnames or [])]
        if missing:
            raise ConfigError([f"{path}: no column {', '.join(missing)} (written by an older "
                               "cohortsim; run it again with this one)"])
        return list(reader)


def tables_from_run(folder: Path) -> Tables:
    """The records of a ``cohortsim run --out`` folder, as a recording would hold them."""
    folder = Path(folder)
    for name in NEEDED:
        if not (folder / name).is_file():
            raise ConfigError([f"{folder}: no {name} (give a folder written by `cohortsim run --out`)"])
    scenario = validate_scenario(read_yaml(folder / "scenario.yaml"), source=str(folder / "scenario.yaml"),
                                 base_dir=folder)
    profiles = resolve_profiles(scenario, folder)
    out = Tables(source=str(folder))
    net = scenario.network
    ap = net.topology == "access_point"
    if ap:
        x, y = net.access_point_position_m or (0.0, 0.0)
        out.add("access_point", x_m=float(x), y_m=float(y))
    _add_telemetry(out, folder, profiles, "access_point" if ap else "nearest_peer")
    for r in _csv_rows(folder / "trace.csv", ("frame_id", "executor", "t_start", "t_end", "outcome", "processor")):
        if r["outcome"] != "done":
            continue
        for event, key in (("start", "t_start"), ("end", "t_end")):
            out.add("stages", t=float(r[key]), device=r["executor"], event=event,
                    frame_id=int(r["frame_id"]), host=r["host"], pipeline=r["pipeline"],
                    stage=r["stage"], processor=r["processor"])
    out.sort()
    return out


def _add_telemetry(out: Tables, folder: Path, profiles: dict[str, Any], peer: str) -> None:
    """Each telemetry row of a present device as the topics a robot publishes: odometry, its
    battery (not on mains), and while its compute is up, diagnostics and its link."""
    tele = _csv_rows(folder / "telemetry.csv", ("t", "device", "present", "alive", "soc", "total_energy_wh"))
    last: dict[str, dict[str, str]] = {}
    for r in tele:
        dev, t = r["device"], float(r["t"])
        prev = last.get(dev)
        last[dev] = r
        if r["present"] != "True":
            continue
        x, y = float(r["x_m"]), float(r["y_m"])
        speed = 0.0
        if prev is not None and t > float(prev["t"]):
            dt = t - float(prev["t"])
            speed = math.hypot(x - float(prev["x_m"]), y - float(prev["y_m"])) / dt
        out.add("odom", t=t, device=dev, x_m=x, y_m=y, speed_mps=speed)
        prof = profiles[dev]
        if not prof.battery.mains_powered:
            if prev is not None and t > float(prev["t"]):
                joules = 3600.0 * (float(r["total_energy_wh"]) - float(prev["total_energy_wh"]))
                power = joules / (t - float(prev["t"]))
            else:
                power = float(r["power_w"])
            out.add("battery", t=t, device=dev, soc=float(r["soc"]), voltage_v=NOMINAL_VOLTAGE_V,
                    current_a=-power / NOMINAL_VOLTAGE_V)
        if r["alive"] != "True":
            continue  # a crashed compute module publishes no diagnostics (the platform still does)
        pw = prof.power
        cpu, gpu = float(r["cpu"]), float(r["gpu"])
        cpu_w = pw.cpu_idle_w + (pw.cpu_peak_w - pw.cpu_idle_w) * cpu
        gpu_w = pw.gpu_idle_w + (pw.gpu_peak_w - pw.gpu_idle_w) * gpu
        out.add("diagnostics", t=t, device=dev, cpu_util=cpu, gpu_util=gpu,
                temperature_c=float(r["temp_c"]), queue=float(r["queue"]), cpu_power_w=cpu_w,
                gpu_power_w=gpu_w, compute_power_w=cpu_w + gpu_w + pw.payload_base_w)
        up = float(r["rtt_ms"]) < 1e4
        out.add("links", t=t, device=dev, peer=peer, up=up,
                rssi_dbm=float(r["rssi_dbm"]) if up else math.nan,
                rtt_ms=float(r["rtt_ms"]) if up else math.nan)


# ---------------------------------------------------------------------------------- writing
def _ros() -> Any:
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ConfigError(["ROS 2 recordings need the `ros` extra: pip install 'cohortsim[ros]'"]) from None
    return get_typestore(Stores.ROS2_HUMBLE)


def _stamp(ts: Any, t: float) -> Any:
    ns = round(t * 1e9)
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ts: Any, t: float, frame: str) -> Any:
    return ts.types["std_msgs/msg/Header"](stamp=_stamp(ts, t), frame_id=frame)


def _kv(ts: Any, values: dict[str, object]) -> list[Any]:
    kv = ts.types["diagnostic_msgs/msg/KeyValue"]
    return [kv(key=k, value=repr(v) if isinstance(v, float) else str(v)) for k, v in values.items()]


Message = tuple[float, str, str, Any]
"""(t, topic, message type, message object)."""


def messages(tables: Tables, ts: Any) -> list[Message]:
    """Every record as (t, topic, message type, message object), in time order (at one time:
    the access point's transform, odometry, battery, diagnostics, then stage events)."""
    out = [*_tf_messages(tables, ts), *_odom_messages(tables, ts), *_battery_messages(tables, ts),
           *_diagnostics_messages(tables, ts), *_stage_messages(tables, ts)]
    out.sort(key=lambda m: m[0])
    return out


def _tf_messages(tables: Tables, ts: Any) -> list[Message]:
    """The access point's static transform, when the run had one."""
    T = ts.types
    ap = tables.data["access_point"]
    if not ap["x_m"]:
        return []
    vec = T["geometry_msgs/msg/Vector3"](x=ap["x_m"][0], y=ap["y_m"][0], z=0.0)
    rot = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    tf = T["geometry_msgs/msg/TransformStamped"](header=_header(ts, 0.0, "map"), child_frame_id="access_point",
                                                   transform=T["geometry_msgs/msg/Transform"](translation=vec, rotation=rot))
    return [(0.0, TF_STATIC, MSGTYPES["tf_static"], T["tf2_msgs/msg/TFMessage"](transforms=[tf]))]


def _odom_messages(tables: Tables, ts: Any) -> list[Message]:
    import numpy as np

    T = ts.types
    zeros36 = np.zeros(36, dtype=np.float64)
    o = tables.data["odom"]
    out = []
    for i, t in enumerate(o["t"]):
        dev = o["device"][i]
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=o["x_m"][i], y=o["y_m"][i], z=0.0),
                                           orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
        twist = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=o["speed_mps"][i], y=0.0, z=0.0),
                                             angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0))
        msg = T["nav_msgs/msg/Odometry"](
            header=_header(ts, t, "map"), child_frame_id=f"{dev}/base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zeros36),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=zeros36))
        out.append((t, topic(dev, "odom"), MSGTYPES["odom"], msg))
    return out


def _battery_messages(tables: Tables, ts: Any) -> list[Message]:
    import numpy as np

    b = tables.data["battery"]
    B = ts.types["sensor_msgs/msg/BatteryState"]
    empty = np.zeros(0, dtype=np.float32)
    out = []
    for i, t in enumerate(b["t"]):
        dev = b["device"][i]
        msg = B(header=_header(ts, t, f"{dev}/base_link"), voltage=b["voltage_v"][i], temperature=math.nan,
                current=b["current_a"][i], charge=math.nan, capacity=math.nan, design_capacity=math.nan,
                percentage=b["soc"][i], power_supply_status=B.POWER_SUPPLY_STATUS_DISCHARGING,
                power_supply_health=B.POWER_SUPPLY_HEALTH_GOOD, power_supply_technology=B.POWER_SUPPLY_TECHNOLOGY_LION,
                present=True, cell_voltage=empty, cell_temperature=empty, location="", serial_number="")
        out.append((t, topic(dev, "battery"), MSGTYPES["battery"], msg))
    return out


def _diagnostics_messages(tables: Tables, ts: Any) -> list[Message]:
    """The compute module's status and, at the same time, the link's, in one array."""
    T = ts.types
    d, lk = tables.data["diagnostics"], tables.data["links"]
    link_at = {(lk["device"][i], lk["t"][i]): i for i in range(len(lk["t"]))}
    status = T["diagnostic_msgs/msg/DiagnosticStatus"]
    out = []
    for i, t in enumerate(d["t"]):
        dev = d["device"][i]
        statuses = [status(level=0, name=f"{dev}/compute", message="", hardware_id=dev, values=_kv(ts, {
            c: d[c][i] for c in COLUMNS["diagnostics"][2:]}))]
        j = link_at.get((dev, t))
        if j is not None:
            up = lk["up"][j]
            values: dict[str, object] = {"peer": lk["peer"][j], "up": "true" if up else "false"}
            if up:
                values.update(rssi_dbm=lk["rssi_dbm"][j], rtt_ms=lk["rtt_ms"][j])
            statuses.append(status(level=0 if up else 2, name=f"{dev}/link", message="" if up else "link down",
                                   hardware_id=dev, values=_kv(ts, values)))
        msg = T["diagnostic_msgs/msg/DiagnosticArray"](header=_header(ts, t, f"{dev}/base_link"), status=statuses)
        out.append((t, topic(dev, DIAGNOSTICS_TOPIC), MSGTYPES["diagnostics"], msg))
    return out


def _stage_messages(tables: Tables, ts: Any) -> list[Message]:
    s = tables.data["stages"]
    S = ts.types["std_msgs/msg/String"]
    out = []
    for i, t in enumerate(s["t"]):
        body = {c: s[c][i] for c in COLUMNS["stages"] if c != "device"}
        body["executor"] = s["device"][i]
        out.append((t, topic(s["device"][i], STAGE_TOPIC), MSGTYPES[STAGE_TOPIC], S(data=json.dumps(body))))
    return out


def write_mcap(tables: Tables, path: Path) -> int:
    """A plain MCAP file with ros2msg schemas and CDR messages (what Foxglove reads); returns
    the number of messages."""

    ts = _ros()
    try:
        from mcap.writer import Writer
    except ImportError:
        raise ConfigError(["MCAP export needs the `ros` extra: pip install 'cohortsim[ros]'"]) from None
    msgs = messages(tables, ts)

    def write(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            w = Writer(fh)
            w.start(profile="ros2", library="cohortsim")
            schemas: dict[str, int] = {}
            channels: dict[str, int] = {}
            for t, name, msgtype, msg in msgs:
                if msgtype not in schemas:
                    text = ts.generate_msgdef(msgtype, ros_version=2)[0]
                    schemas[msgtype] = w.register_schema(name=msgtype, encoding="ros2msg", data=text.encode())
                if name not in channels:
                    channels[name] = w.register_channel(topic=name, message_encoding="cdr",
                                                        schema_id=schemas[msgtype])
                ns = round(t * 1e9)
                w.add_message(channels[name], log_time=ns, data=bytes(ts.serialize_cdr(msg, msgtype)),
                              publish_time=ns)
            w.finish()

    atomic.write_with(Path(path), write, suffix=".mcap")
    return len(msgs)


def write_bag(tables: Tables, folder: Path, storage: str = "mcap") -> int:
    """A rosbag2 folder (``storage``: ``sqlite3`` or ``mcap``), as ``ros2 bag`` reads it;
    returns the number of messages. The folder appears whole or not at all."""

    ts = _ros()
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}[storage]
    msgs = messages(tables, ts)
    folder = Path(folder)
    tmp = atomic.new_folder_beside(folder)
    bag = tmp / folder.name
    try:
        with Writer(bag, version=9, storage_plugin=plugin) as w:
            conns: dict[str, Any] = {}
            for t, name, msgtype, msg in msgs:
                if name not in conns:
                    conns[name] = w.add_connection(name, msgtype, typestore=ts)
                w.write(conns[name], round(t * 1e9), ts.serialize_cdr(msg, msgtype))
        atomic.swap_in(bag, folder)
    finally:
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
    return len(msgs)


def write_csv(tables: Tables, folder: Path) -> int:
    """The CSV layout: one file per table in ``folder``; returns the number of rows."""

    folder = Path(folder)
    tmp = atomic.new_folder_beside(folder)
    n = 0
    for name, cols in COLUMNS.items():
        data = tables.data[name]
        with (tmp / f"{name}.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for i in range(len(data[cols[0]])):
                w.writerow(["" if isinstance(v, float) and math.isnan(v) else repr(v) if isinstance(v, float) else v
                            for v in (data[c][i] for c in cols)])
                n += 1
    tmp.chmod(0o755)  # a temporary folder is private; the layout is for others to read
    atomic.swap_in(tmp, folder)
    return n
