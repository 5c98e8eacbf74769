"""Recordings in: a rosbag2 folder (sqlite3 or MCAP storage), a plain ``.mcap`` file, or a
folder in the CSV / Parquet layout, read into ``Tables``.

Bags and MCAP are read with ``rosbags`` (pure Python, no ROS install), by the standard message
types of ``tables.MSGTYPES`` on the topics of docs/recordings.md. Time is each message's header
stamp (the log time for ``std_msgs/String``), in seconds from the recording's first message.
Topics nobody asked about are ignored. Within a topic, time must not go backwards.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

from cohortsim.core.errors import ConfigError
from cohortsim.formats.tables import (
    COLUMNS,
    DIAGNOSTICS_TOPIC,
    MSGTYPES,
    STAGE_TOPIC,
    TEXT,
    Tables,
)

FORMATS = "a rosbag2 folder (metadata.yaml), an .mcap file, or a folder of the CSV / Parquet layout"


def read_recording(path: Path) -> Tables:
    """``Tables`` of one recording; a ConfigError (one line) names what is wrong with it."""
    path = Path(path)
    if path.is_dir() and (path / "metadata.yaml").is_file() or path.suffix == ".mcap" and path.is_file():
        return _read_ros(path)
    if path.is_dir() and any((path / f"{n}.{ext}").is_file() for n in ("odom", "stages") for ext in ("csv", "parquet")):
        return _read_table_folder(path)
    if not path.exists():
        raise ConfigError([f"{path}: no such file or folder"])
    raise ConfigError([f"{path}: not a recording (give {FORMATS})"])


class _Clock:
    """Seconds from the first stamp seen, and a check that each topic's time moves forward."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.t0: int | None = None
        self.last: dict[str, float] = {}

    def seconds(self, ns: int, topic: str) -> float:
        if self.t0 is None:
            self.t0 = ns
        t = (ns - self.t0) / 1e9
        if t < self.last.get(topic, -math.inf):
            raise ConfigError([f"{self.source}: {topic}: time goes backwards at t = {t:.6f} s "
                               f"(after {self.last[topic]:.6f} s)"])
        self.last[topic] = t
        return t


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _num(values: dict[str, str], key: str, where: str) -> float:
    try:
        return float(values[key])
    except KeyError:
        raise ConfigError([f"{where}: no key {key!r}"]) from None
    except ValueError:
        raise ConfigError([f"{where}: {key} = {values[key]!r} is not a number"]) from None


def _read_ros(path: Path) -> Tables:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ConfigError(["reading ROS 2 recordings needs the `ros` extra: pip install 'cohortsim[ros]'"]) from None
    out = Tables(source=str(path))
    clock = _Clock(str(path))
    wanted = {MSGTYPES["odom"], MSGTYPES["battery"], MSGTYPES["diagnostics"], MSGTYPES[STAGE_TOPIC],
              MSGTYPES["tf_static"]}
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for damaged files
        raise ConfigError([f"{path}: cannot read it as a ROS 2 recording ({exc.__class__.__name__}: {exc})"]) from None
    try:
        conns = [c for c in reader.connections if c.msgtype in wanted]
        for conn, log_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            _add_message(out, clock, conn.topic, conn.msgtype, msg, log_ns)
    finally:
        reader.close()
    return out


def _device_of(topic: str) -> str:
    parts = topic.strip("/").split("/")
    return parts[0] if len(parts) == 2 else ""


def _add_message(out: Tables, clock: _Clock, topic: str, msgtype: str, msg: Any, log_ns: int) -> None:
    dev = _device_of(topic)
    if msgtype == MSGTYPES["tf_static"]:
        for tf in msg.transforms:
            if tf.child_frame_id == "access_point":
                out.data["access_point"] = {"x_m": [float(tf.transform.translation.x)],
                                            "y_m": [float(tf.transform.translation.y)]}
        return
    if not dev:
        return
    if msgtype == MSGTYPES["odom"] and topic.endswith("/odom"):
        t = clock.seconds(_stamp_ns(msg.header), topic)
        tw = msg.twist.twist.linear
        out.add("odom", t=t, device=dev, x_m=float(msg.pose.pose.position.x), y_m=float(msg.pose.pose.position.y),
                speed_mps=math.hypot(float(tw.x), float(tw.y)))
    elif msgtype == MSGTYPES["battery"] and topic.endswith("/battery"):
        t = clock.seconds(_stamp_ns(msg.header), topic)
        out.add("battery", t=t, device=dev, soc=float(msg.percentage), voltage_v=float(msg.voltage),
                current_a=float(msg.current))
    elif msgtype == MSGTYPES["diagnostics"] and topic.endswith(f"/{DIAGNOSTICS_TOPIC}"):
        t = clock.seconds(_stamp_ns(msg.header), topic)
        for st in msg.status:
            values, where = _values(st), f"{topic} status {st.name!r}"
            if st.name == f"{dev}/compute":
                out.add("diagnostics", t=t, device=dev,
                        **{c: _num(values, c, where) for c in COLUMNS["diagnostics"][2:]})
            elif st.name == f"{dev}/link":
                up = values.get("up", "true").lower() == "true"
                out.add("links", t=t, device=dev, peer=values.get("peer", "access_point"), up=up,
                        rssi_dbm=_num(values, "rssi_dbm", where) if up else math.nan,
                        rtt_ms=_num(values, "rtt_ms", where) if up else math.nan)
    elif msgtype == MSGTYPES[STAGE_TOPIC] and topic.endswith(f"/{STAGE_TOPIC}"):
        t = clock.seconds(log_ns, topic)
        try:
            body = json.loads(msg.data)
            if "t" in body:  # the exact time, on the stamps' clock (log times are rounded to ns)
                t = float(body["t"]) - (clock.t0 or 0) / 1e9
            row = {c: body[c] for c in COLUMNS["stages"] if c not in ("t", "device")}
        except (ValueError, KeyError, TypeError) as exc:
            raise ConfigError([f"{topic}: a stage event at t = {t:.6f} s is not the documented JSON "
                               f"({exc.__class__.__name__}: {exc})"]) from None
        if row["event"] not in ("start", "end"):
            raise ConfigError([f"{topic}: event must be 'start' or 'end' (got {row['event']!r})"])
        out.add("stages", t=t, device=dev, **row)


# ------------------------------------------------------------------ the CSV / Parquet layout
def _cast(col: str, text: Any, where: str) -> Any:
    if col in TEXT:
        return str(text)
    if col == "up":
        return str(text).lower() in ("true", "1")
    if col == "frame_id":
        try:
            return int(text)
        except (TypeError, ValueError):
            raise ConfigError([f"{where}: frame_id {text!r} is not an integer"]) from None
    if text in ("", None):
        return math.nan
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ConfigError([f"{where}: {col} {text!r} is not a number"]) from None


def _table_rows(path: Path) -> tuple[list[str], list[list[Any]]]:
    if path.suffix == ".parquet":
        try:
            import pyarrow.parquet as pq
        except ImportError:
            raise ConfigError([f"{path}: reading Parquet needs pyarrow (pip install pyarrow)"]) from None
        tab = pq.read_table(path)
        cols = tab.column_names
        data = [tab.column(c).to_pylist() for c in cols]
        return cols, [list(r) for r in zip(*data, strict=True)]
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, [])
        return header, list(reader)


def _read_table_folder(folder: Path) -> Tables:
    out = Tables(source=str(folder))
    for name, cols in COLUMNS.items():
        path = next((folder / f"{name}.{ext}" for ext in ("parquet", "csv") if (folder / f"{name}.{ext}").is_file()), None)
        if path is None:
            continue
        header, rows = _table_rows(path)
        missing = [c for c in cols if c not in header]
        if missing:
            raise ConfigError([f"{path}: no column {', '.join(missing)} (docs/recordings.md lists the layout)"])
        idx = [header.index(c) for c in cols]
        last: dict[str, float] = {}
        for k, r in enumerate(rows):
            where = f"{path} row {k + 2}"
            row = {c: _cast(c, r[i], where) for c, i in zip(cols, idx, strict=True)}
            if "t" in row:
                key = row["device"]
                if row["t"] < last.get(key, -math.inf):
                    raise ConfigError([f"{path}: {key}: time goes backwards at t = {row['t']:.6f} s "
                                       f"(row {k + 2}, after {last[key]:.6f} s)"])
                last[key] = row["t"]
            out.add(name, **row)
    return out
