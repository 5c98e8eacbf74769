"""The fields a recording holds, as column tables, and the topics and message types they map to.

One table per kind of record. Every table has ``t`` (seconds since the recording's start) and
``device``; the columns are the contract that the export writes, the readers return and the
calibration reads (docs/recordings.md, "Topics").

| table | topic | message type |
|---|---|---|
| odom | ``/<device>/odom`` | ``nav_msgs/msg/Odometry`` |
| battery | ``/<device>/battery`` | ``sensor_msgs/msg/BatteryState`` |
| diagnostics | ``/<device>/diagnostics`` (status ``<device>/compute``) | ``diagnostic_msgs/msg/DiagnosticArray`` |
| links | ``/<device>/diagnostics`` (status ``<device>/link``) | ``diagnostic_msgs/msg/DiagnosticArray`` |
| stages | ``/<device>/stage_events`` (JSON) | ``std_msgs/msg/String`` |
| access_point | ``/tf_static`` (frame ``access_point`` in ``map``) | ``tf2_msgs/msg/TFMessage`` |
"""

from __future__ import annotations

from dataclasses import dataclass, field

COLUMNS: dict[str, tuple[str, ...]] = {
    "odom": ("t", "device", "x_m", "y_m", "speed_mps"),
    "battery": ("t", "device", "soc", "voltage_v", "current_a"),
    "diagnostics": ("t", "device", "cpu_util", "gpu_util", "temperature_c", "queue",
                    "cpu_power_w", "gpu_power_w", "compute_power_w"),
    "links": ("t", "device", "peer", "up", "rssi_dbm", "rtt_ms"),
    "stages": ("t", "device", "event", "frame_id", "host", "pipeline", "stage", "processor"),
    "access_point": ("x_m", "y_m"),
}
"""Columns per table. In ``stages``, ``device`` is the executor and ``event`` is ``start`` or
``end``; in ``battery``, ``current_a`` is negative while discharging (the ROS convention), the
mean over the interval that ends at ``t``; in ``links``, ``rssi_dbm`` and ``rtt_ms`` are empty
(NaN) while the link is down."""

TEXT = {"device", "peer", "event", "host", "pipeline", "stage", "processor"}
"""Text columns; ``up`` is a boolean, ``frame_id`` an integer, every other column a float."""

STAGE_TOPIC = "stage_events"
DIAGNOSTICS_TOPIC = "diagnostics"
TF_STATIC = "/tf_static"
MSGTYPES = {
    "odom": "nav_msgs/msg/Odometry",
    "battery": "sensor_msgs/msg/BatteryState",
    "diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    STAGE_TOPIC: "std_msgs/msg/String",
    "tf_static": "tf2_msgs/msg/TFMessage",
}
NOMINAL_VOLTAGE_V = 24.0
"""The pack voltage the export writes: cohortsim models energy, not voltage. Power is
``-voltage x current`` either way, so any constant gives the same power."""


def topic(device: str, name: str) -> str:
    """``/<device>/<name>``: every device publishes under its own namespace."""
    return f"/{device}/{name}"


@dataclass
class Tables:
    """Column tables of a recording (``COLUMNS``), each a dict of equally long lists."""

    data: dict[str, dict[str, list]] = field(
        default_factory=lambda: {name: {c: [] for c in cols} for name, cols in COLUMNS.items()})
    source: str = ""
    """Where the tables came from (a path), for error messages."""

    def add(self, table: str, **row: object) -> None:
        """Append one row; every column of the table must be given (a KeyError names the first
        missing one, and nothing is appended: the columns stay the same length)."""
        cols = self.data[table]
        values = [row[c] for c in COLUMNS[table]]
        for c, v in zip(COLUMNS[table], values, strict=True):
            cols[c].append(v)

    def rows(self, table: str) -> int:
        return len(self.data[table][COLUMNS[table][0]])

    def of(self, table: str, device: str) -> dict[str, list]:
        """The rows of one device, column by column."""
        cols = self.data[table]
        keep = [i for i, d in enumerate(cols["device"]) if d == device]
        return {c: [v[i] for i in keep] for c, v in cols.items()}

    def devices(self) -> list[str]:
        """Devices that appear in any table, in order of first appearance."""
        seen: dict[str, None] = {}
        for name in ("odom", "battery", "diagnostics", "links", "stages"):
            for d in self.data[name]["device"]:
                seen.setdefault(d, None)
        return list(seen)

    def sort(self) -> None:
        """Order every table by time, stably (devices' rows interleave as they were written)."""
        for cols in self.data.values():
            if "t" not in cols or not cols["t"]:
                continue
            order = sorted(range(len(cols["t"])), key=cols["t"].__getitem__)
            for c in cols:
                cols[c] = [cols[c][i] for i in order]
