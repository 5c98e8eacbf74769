"""Runs out as recordings: the export's records, read back the same from every format (rosbags
for bags and MCAP, the ``mcap`` package's own reader for MCAP), and bad recordings refused in
one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap")

from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.formats.read import read_recording  # noqa: E402
from cohortsim.formats.tables import COLUMNS, Tables  # noqa: E402
from cohortsim.recordings.export import write_bag, write_csv, write_mcap  # noqa: E402
from tests.clirun import run_cli  # noqa: E402
from tests.recordings.make_data import MCAP, fresh_tables  # noqa: E402

# BatteryState's fields are float32 on the wire; everything else is float64 or text
FLOAT32 = {("battery", "soc"), ("battery", "voltage_v"), ("battery", "current_a")}


@pytest.fixture(scope="module")
def tables() -> Tables:
    return fresh_tables()


def same_tables(a: Tables, b: Tables) -> list[str]:
    """Where two recordings' tables differ (floats to 1e-6 relative for float32 fields)."""
    off = []
    for name, cols in COLUMNS.items():
        for c in cols:
            x, y = a.data[name][c], b.data[name][c]
            if len(x) != len(y):
                off.append(f"{name}.{c}: {len(x)} != {len(y)} rows")
                continue
            for i, (u, v) in enumerate(zip(x, y, strict=True)):
                if isinstance(u, float):
                    tol = 1e-6 * max(1.0, abs(u)) if (name, c) in FLOAT32 else 0.0
                    if not (math.isnan(u) and math.isnan(v)) and abs(u - v) > tol:
                        off.append(f"{name}.{c}[{i}]: {u!r} != {v!r}")
                        break
                elif u != v:
                    off.append(f"{name}.{c}[{i}]: {u!r} != {v!r}")
                    break
    return off


def test_the_export_holds_what_the_run_did(tables):
    """300 s at 0.1 s telemetry: 3,001 samples of each device; a start and an end per stage;
    the battery's power is the total energy drawn per interval."""
    assert tables.devices() == ["jackal", "husky"]
    assert len(tables.of("odom", "jackal")["t"]) == len(tables.of("diagnostics", "husky")["t"]) == 3001
    s = tables.data["stages"]
    # CLIP 4 FPS and SAM 2 FPS, three stages each, for 300 s: at most 5,400 stages
    assert s["event"].count("start") == s["event"].count("end")
    assert 0.9 * 5400 < s["event"].count("end") <= 5400
    assert tables.data["access_point"] == {"x_m": [5.0], "y_m": [20.0]}
    b = tables.of("battery", "jackal")
    power = -np.array(b["voltage_v"]) * np.array(b["current_a"])
    # Jackal's platform (34 W) and motion (50.5 W per m/s at 1 m/s) dominate its draw
    assert 34.0 < power.min() and power.max() < 34.0 + 50.5 + 15 + 21.5 + 3 + 1e-6
    o = tables.of("odom", "jackal")
    assert max(o["speed_mps"]) == pytest.approx(1.0) and min(o["speed_mps"]) == 0.0  # the pauses
    up = tables.of("links", "jackal")["up"]
    assert 0 < up.count(False) < 0.01 * len(up)  # a few samples beyond range at the far end
    assert all(math.isnan(r) for r, u in zip(tables.of("links", "jackal")["rssi_dbm"], up, strict=True) if not u)


@pytest.mark.slow  # 16 s: every format written and read back; in make test-slow
def test_every_format_reads_back_the_same_tables(tables, tmp_path):
    write_bag(tables, tmp_path / "sqlite", "sqlite3")
    write_bag(tables, tmp_path / "mcapbag", "mcap")
    write_csv(tables, tmp_path / "csv")
    write_mcap(tables, tmp_path / "plain.mcap")
    for path in (tmp_path / "sqlite", tmp_path / "mcapbag", tmp_path / "csv", tmp_path / "plain.mcap", MCAP):
        assert same_tables(tables, read_recording(path)) == [], path
    assert (tmp_path / "sqlite" / "metadata.yaml").is_file()
    assert next((tmp_path / "sqlite").glob("*.db3")).stat().st_size > 0


def test_the_mcap_packages_reader_sees_ros2_schemas_and_cdr(tmp_path):
    """Foxglove and the ros2 tools read MCAP by these: profile ros2, ros2msg schemas, CDR."""
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    with MCAP.open("rb") as fh:
        reader = make_reader(fh)
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == "ros2"
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {"nav_msgs/msg/Odometry", "sensor_msgs/msg/BatteryState",
                                "diagnostic_msgs/msg/DiagnosticArray", "std_msgs/msg/String",
                                "tf2_msgs/msg/TFMessage"}
        assert all(s.encoding == "ros2msg" for s in schemas.values())
        assert "MSG: builtin_interfaces/Time" in schemas["nav_msgs/msg/Odometry"].data.decode()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"/tf_static", "/jackal/odom", "/jackal/battery", "/jackal/diagnostics",
                               "/jackal/stage_events", "/husky/odom", "/husky/battery",
                               "/husky/diagnostics", "/husky/stage_events"}
        assert all(c.message_encoding == "cdr" for c in topics.values())
        counts = summary.statistics.channel_message_counts
        assert counts[topics["/jackal/odom"].id] == 3001
        fh.seek(0)
        for schema, _, message in make_reader(fh).iter_messages(topics=["/jackal/odom"]):
            odom = ts.deserialize_cdr(message.data, schema.name)
            assert odom.child_frame_id == "jackal/base_link" and odom.header.frame_id == "map"
            assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == (9.0, 20.0)  # its start
            assert message.log_time == 0
            break
        fh.seek(0)
        for _, _, message in make_reader(fh).iter_messages(topics=["/husky/stage_events"]):
            event = json.loads(ts.deserialize_cdr(message.data, "std_msgs/msg/String").data)
            assert set(event) == {"t", "event", "frame_id", "host", "pipeline", "stage", "processor", "executor"}
            assert event["executor"] == "husky" and event["host"] == "jackal"
            assert message.log_time == round(event["t"] * 1e9)
            break


def test_the_cli_exports_every_format_and_refuses_a_folder_that_is_not_a_run(tmp_path):
    run = tmp_path / "run"
    assert run_cli("run", "fault-sprint", "--duration", "5", "--out", str(run)).returncode == 0
    p = run_cli("export", str(run), "--mcap", str(tmp_path / "r.mcap"), "--bag", str(tmp_path / "bag"),
                "--storage", "sqlite3", "--csv", str(tmp_path / "csv"))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert lines[0].startswith(f"wrote {tmp_path / 'r.mcap'} (") and "sqlite3 storage" in lines[1]
    assert same_tables(read_recording(tmp_path / "r.mcap"), read_recording(tmp_path / "bag")) == []
    p = run_cli("export", str(tmp_path), "--mcap", str(tmp_path / "x.mcap"))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: {tmp_path}: no summary.json (give a folder written by `cohortsim run --out`)")
    assert not (tmp_path / "x.mcap").exists()
    p = run_cli("export", str(run))
    assert p.returncode == 2 and "give at least one of --mcap FILE, --bag DIR, --csv DIR" in p.stderr
    p = run_cli("export", str(run), "--bag", str(tmp_path / "csv"))
    assert p.returncode == 2 and "exists and is not an empty folder" in p.stderr


def _csv_folder(tables: Tables, tmp_path, edit=None):  # noqa: ANN001, ANN202
    folder = tmp_path / "rec"
    write_csv(tables, folder)
    if edit:
        edit(folder)
    return folder


def test_bad_recordings_are_refused_in_one_line(tables, tmp_path):
    def backwards(folder):  # noqa: ANN001, ANN202
        lines = (folder / "odom.csv").read_text().splitlines()
        lines[3], lines[5] = lines[5], lines[3]  # rows 4 and 6 (t 0.1 and 0.2 of jackal, husky)
        (folder / "odom.csv").write_text("\n".join(lines) + "\n")

    with pytest.raises(ConfigError) as err:
        read_recording(_csv_folder(tables, tmp_path / "a", backwards))
    assert str(err.value).endswith("odom.csv: jackal: time goes backwards at t = 0.100000 s (row 6, after 0.200000 s)")

    def no_column(folder):  # noqa: ANN001, ANN202
        text = (folder / "battery.csv").read_text().replace("current_a", "amps", 1)
        (folder / "battery.csv").write_text(text)

    with pytest.raises(ConfigError, match=r"battery.csv: no column current_a \(docs/recordings.md lists the layout\)"):
        read_recording(_csv_folder(tables, tmp_path / "b", no_column))
    with pytest.raises(ConfigError, match="not a recording"):
        read_recording(tmp_path)
    with pytest.raises(ConfigError, match="no such file or folder"):
        read_recording(tmp_path / "nope.mcap")
    (tmp_path / "broken.mcap").write_bytes(b"\x89MCAP0\r\nnot really")
    with pytest.raises(ConfigError, match="cannot read it as a ROS 2 recording"):
        read_recording(tmp_path / "broken.mcap")


def test_the_parquet_layout_reads_as_the_csv_one(tables, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    import pyarrow as pa

    write_csv(tables, tmp_path / "csv")
    folder = tmp_path / "parquet"
    folder.mkdir()
    for name, cols in COLUMNS.items():
        data = tables.data[name]
        pq.write_table(pa.table({c: data[c] for c in cols}), folder / f"{name}.parquet")
    assert same_tables(read_recording(tmp_path / "csv"), read_recording(folder)) == []


def test_calibrating_from_a_recording_without_a_topic_names_it_and_writes_nothing(tables, tmp_path):
    folder = _csv_folder(tables, tmp_path)
    (folder / "battery.csv").unlink()
    out = tmp_path / "j.yaml"
    p = run_cli("calibrate", str(folder), "--profile", "jackal", "--device", "jackal", "--out", str(out))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: {folder}: no /jackal/battery messages for jackal (needed for the battery fit; "
        "--keep battery keeps the base profile's)")
    assert not out.exists() and not (tmp_path / "j.calibration").exists()
    p = run_cli("calibrate", str(folder), "--profile", "jackal", "--device", "jackal", "--out", str(out),
                "--keep", "battery", "--keep", "platform")
    assert p.returncode == 0, p.stderr
    assert "- battery: kept from the base profile (--keep)" in (tmp_path / "j.calibration" / "report.md").read_text()
