"""The recording formats piece by piece, on hand-made messages and files: the column tables,
the clock, each topic's message decoded, the CSV layout's cells, and every refusal's exact
line. Fast, and first for a mutant of ``cohortsim.formats``."""

from __future__ import annotations

import json
import math
import sys
from types import SimpleNamespace as NS

import pytest

from cohortsim.core.errors import ConfigError
from cohortsim.formats import read
from cohortsim.formats.read import FORMATS, _add_message, _Clock, read_recording
from cohortsim.formats.tables import COLUMNS, MSGTYPES, Tables, topic


def test_tables_add_rows_pick_a_device_list_devices_and_sort_stably():
    t = Tables(source="x")
    assert t.rows("odom") == 0 and set(t.data) == set(COLUMNS)
    assert all(list(t.data[name]) == list(cols) for name, cols in COLUMNS.items())
    t.add("odom", t=2.0, device="b", x_m=1.0, y_m=2.0, speed_mps=0.5, extra="ignored")
    t.add("odom", t=1.0, device="a", x_m=3.0, y_m=4.0, speed_mps=0.0)
    t.add("odom", t=2.0, device="a", x_m=5.0, y_m=6.0, speed_mps=1.0)
    t.add("battery", t=0.0, device="c", soc=0.5, voltage_v=24.0, current_a=-1.0)
    t.add("stages", t=0.5, device="d", event="start", frame_id=1, host="a", pipeline="p", stage="s",
          processor="gpu")
    t.add("access_point", x_m=5.0, y_m=20.0)
    assert t.rows("odom") == 3 and t.rows("battery") == 1 and t.rows("links") == 0
    assert t.of("odom", "a") == {"t": [1.0, 2.0], "device": ["a", "a"], "x_m": [3.0, 5.0], "y_m": [4.0, 6.0],
                                 "speed_mps": [0.0, 1.0]}
    assert t.of("odom", "z") == {c: [] for c in COLUMNS["odom"]}
    assert t.devices() == ["b", "a", "c", "d"]  # first appearance, table by table
    t.sort()
    odom = t.data["odom"]
    # by time; the two rows at t = 2 keep the order they were added in
    assert odom["t"] == [1.0, 2.0, 2.0] and odom["device"] == ["a", "b", "a"] and odom["x_m"] == [3.0, 1.0, 5.0]
    assert t.data["access_point"] == {"x_m": [5.0], "y_m": [20.0]}  # no time: left as it is
    # an empty table on the way stops nothing: the tables after it are sorted too
    late = Tables()
    late.add("stages", t=2.0, device="d", event="end", frame_id=1, host="a", pipeline="p", stage="s", processor="gpu")
    late.add("stages", t=1.0, device="d", event="start", frame_id=1, host="a", pipeline="p", stage="s", processor="gpu")
    late.sort()
    assert late.data["stages"]["t"] == [1.0, 2.0] and late.data["stages"]["event"] == ["start", "end"]
    assert topic("jackal", "odom") == "/jackal/odom"


def test_the_clock_counts_from_the_first_stamp_and_refuses_time_going_back_per_topic():
    clock = _Clock("rec.mcap")
    assert clock.t0 is None
    assert clock.seconds(5_000_000_000, "/a/odom") == 0.0 and clock.t0 == 5_000_000_000
    assert clock.seconds(6_500_000_000, "/a/odom") == 1.5
    assert clock.seconds(6_000_000_000, "/b/odom") == 1.0  # another topic has its own last time
    assert clock.seconds(6_500_000_000, "/a/odom") == 1.5  # the same time again is fine
    with pytest.raises(ConfigError) as err:
        clock.seconds(6_250_000_000, "/a/odom")
    assert str(err.value) == "rec.mcap: /a/odom: time goes backwards at t = 1.250000 s (after 1.500000 s)"
    assert clock.seconds(4_000_000_000, "/c/odom") == -1.0  # before the first stamp: the first on its topic


def _header(ns):  # noqa: ANN001, ANN202
    return NS(stamp=NS(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))


def _kv(**values):  # noqa: ANN003, ANN202
    return [NS(key=k, value=v) for k, v in values.items()]


def _decode(*messages):  # noqa: ANN002, ANN202 - (topic, msgtype, msg, log_ns) in order
    out, clock = Tables(source="rec"), _Clock("rec")
    for top, msgtype, msg, log_ns in messages:
        _add_message(out, clock, top, msgtype, msg, log_ns)
    return out


COMPUTE = {"cpu_util": "0.25", "gpu_util": "0.5", "temperature_c": "41.5", "queue": "2",
           "cpu_power_w": "10", "gpu_power_w": "20", "compute_power_w": "33"}


def test_each_topic_decodes_into_its_table():
    odom = NS(header=_header(1_000_000_000), pose=NS(pose=NS(position=NS(x=1.5, y=-2.0))),
              twist=NS(twist=NS(linear=NS(x=3.0, y=4.0))))
    odom2 = NS(header=_header(1_250_000_000), pose=NS(pose=NS(position=NS(x=2.0, y=-2.0))),
               twist=NS(twist=NS(linear=NS(x=0.0, y=0.0))))
    battery = NS(header=_header(1_500_000_000), percentage=0.75, voltage=24.0, current=-2.5)
    diag = NS(header=_header(2_000_000_000), status=[
        NS(name="a/compute", values=_kv(**COMPUTE)),
        NS(name="a/link", values=_kv(peer="b", up="True", rssi_dbm="-61.5", rtt_ms="3.25")),
        NS(name="a/other", values=_kv(x="1")),  # a status nobody asked about
    ])
    down = NS(header=_header(3_000_000_000), status=[NS(name="a/link", values=_kv(up="false"))])
    no_peer = NS(header=_header(3_500_000_000), status=[NS(name="a/link", values=_kv(rssi_dbm="-70", rtt_ms="9"))])
    tf = NS(transforms=[NS(child_frame_id="base", transform=NS(translation=NS(x=9.0, y=9.0))),
                        NS(child_frame_id="access_point", transform=NS(translation=NS(x=5.0, y=20.0)))])
    body = {"t": 4.0, "event": "start", "frame_id": 7, "host": "a", "pipeline": "clip", "stage": "enc",
            "processor": "gpu", "executor": "b"}
    stage = NS(data=json.dumps(body))
    stage_no_t = NS(data=json.dumps({k: v for k, v in body.items() if k != "t"} | {"event": "end"}))
    out = _decode(
        ("/tf_static", MSGTYPES["tf_static"], tf, 0),
        ("/a/odom", MSGTYPES["odom"], odom, 0),
        ("/a/odom", MSGTYPES["odom"], odom2, 0),
        ("/a/battery", MSGTYPES["battery"], battery, 0),
        ("/a/diagnostics", MSGTYPES["diagnostics"], diag, 0),
        ("/a/diagnostics", MSGTYPES["diagnostics"], down, 0),
        ("/a/diagnostics", MSGTYPES["diagnostics"], no_peer, 0),
        ("/b/stage_events", MSGTYPES["stage_events"], stage, 4_800_000_000),  # the body's t wins
        ("/b/stage_events", MSGTYPES["stage_events"], stage_no_t, 5_500_000_000),  # the log time
        # on the wrong topic for its type, or outside a device's namespace: ignored
        ("/a/cmd_vel", MSGTYPES["odom"], odom, 0), ("/odom", MSGTYPES["odom"], odom, 0),
        ("/a/b/odom", MSGTYPES["odom"], odom, 0), ("/a/battery_state", MSGTYPES["battery"], battery, 0),
        ("/a/diag", MSGTYPES["diagnostics"], diag, 0), ("/a/events", MSGTYPES["stage_events"], stage, 0),
        ("/a/odom", "geometry_msgs/msg/Twist", odom, 0),
    )
    d = out.data
    assert d["access_point"] == {"x_m": [5.0], "y_m": [20.0]}
    assert d["odom"] == {"t": [0.0, 0.25], "device": ["a", "a"], "x_m": [1.5, 2.0], "y_m": [-2.0, -2.0],
                         "speed_mps": [5.0, 0.0]}  # the speed is the twist's length
    assert d["battery"] == {"t": [0.5], "device": ["a"], "soc": [0.75], "voltage_v": [24.0], "current_a": [-2.5]}
    assert d["diagnostics"] == {"t": [1.0], "device": ["a"], "cpu_util": [0.25], "gpu_util": [0.5],
                                "temperature_c": [41.5], "queue": [2.0], "cpu_power_w": [10.0],
                                "gpu_power_w": [20.0], "compute_power_w": [33.0]}
    links = d["links"]
    assert links["t"] == [1.0, 2.0, 2.5] and links["device"] == ["a"] * 3
    assert links["peer"] == ["b", "access_point", "access_point"] and links["up"] == [True, False, True]
    assert links["rssi_dbm"][::2] == [-61.5, -70.0] and links["rtt_ms"][::2] == [3.25, 9.0]
    assert math.isnan(links["rssi_dbm"][1]) and math.isnan(links["rtt_ms"][1])  # no reading while down
    assert d["stages"] == {"t": [3.0, 4.5], "device": ["b", "b"], "event": ["start", "end"], "frame_id": [7, 7],
                           "host": ["a", "a"], "pipeline": ["clip", "clip"], "stage": ["enc", "enc"],
                           "processor": ["gpu", "gpu"]}
    # the body's t is on the stamps' clock, taken from the first stamp (1 s here), not the log time
    only_stage = _decode(("/b/stage_events", MSGTYPES["stage_events"], stage, 2_000_000_000))
    assert only_stage.data["stages"]["t"] == [4.0 - 2.0]


def _refused(*messages):  # noqa: ANN002, ANN202
    with pytest.raises(ConfigError) as err:
        _decode(*messages)
    return str(err.value)


def test_a_message_that_breaks_the_documented_form_is_refused_in_one_line():
    diag = MSGTYPES["diagnostics"]
    missing = {k: v for k, v in COMPUTE.items() if k != "queue"}
    assert _refused(("/a/diagnostics", diag, NS(header=_header(0), status=[NS(name="a/compute", values=_kv(**missing))]), 0)
                    ) == "/a/diagnostics status 'a/compute': no key 'queue'"
    assert _refused(("/a/diagnostics", diag, NS(header=_header(0), status=[
        NS(name="a/compute", values=_kv(**(COMPUTE | {"gpu_util": "busy"})))]), 0)
    ) == "/a/diagnostics status 'a/compute': gpu_util = 'busy' is not a number"
    assert _refused(("/a/diagnostics", diag, NS(header=_header(0), status=[
        NS(name="a/link", values=_kv(up="TRUE", rtt_ms="3"))]), 0)) == "/a/diagnostics status 'a/link': no key 'rssi_dbm'"
    assert _refused(("/a/diagnostics", diag, NS(header=_header(0), status=[
        NS(name="a/link", values=_kv(rssi_dbm="-60"))]), 0)) == "/a/diagnostics status 'a/link': no key 'rtt_ms'"
    st = MSGTYPES["stage_events"]
    assert _refused(("/b/stage_events", st, NS(data="{not json"), 2_500_000_000)) == (
        "/b/stage_events: a stage event at t = 0.000000 s is not the documented JSON "
        "(JSONDecodeError: Expecting property name enclosed in double quotes: line 1 column 2 (char 1))")
    first = ("/b/odom", MSGTYPES["odom"], NS(header=_header(1_000_000_000), pose=NS(pose=NS(position=NS(x=0, y=0))),
                                            twist=NS(twist=NS(linear=NS(x=0, y=0)))), 0)
    assert _refused(first, ("/b/stage_events", st, NS(data=json.dumps({"event": "end"})), 2_500_000_000)) == (
        "/b/stage_events: a stage event at t = 1.500000 s is not the documented JSON (KeyError: 'frame_id')")
    assert _refused(("/b/stage_events", st, NS(data="[1]"), 0)) == (
        "/b/stage_events: a stage event at t = 0.000000 s is not the documented JSON "
        "(TypeError: list indices must be integers or slices, not str)")
    body = {"event": "begin", "frame_id": 1, "host": "a", "pipeline": "p", "stage": "s", "processor": "cpu"}
    assert _refused(("/b/stage_events", st, NS(data=json.dumps(body)), 0)) == (
        "/b/stage_events: event must be 'start' or 'end' (got 'begin')")


def _write(folder, name, header, *rows):  # noqa: ANN001, ANN002, ANN202
    folder.mkdir(exist_ok=True)
    (folder / name).write_text("\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n", encoding="utf-8")


def test_the_csv_layout_reads_each_kind_of_cell(tmp_path):
    rec = tmp_path / "rec"
    _write(rec, "links.csv", ("rtt_ms", "t", "device", "peer", "up", "rssi_dbm", "extra"),  # any column order
           ("3.5", "0.0", "a", "b", "True", "-60", "x"), ("", "0.5", "a", "b", "false", "", "y"),
           ("1e1", "1.0", "a", "ap", "1", "-70.25", "z"), ("2", "1.0", "b", "ap", "0", "-1", ""))
    _write(rec, "stages.csv", COLUMNS["stages"], ("0.25", "a", "start", "12", "h", "p", "s", "gpu"))
    got = read_recording(rec)
    assert got.source == str(rec)
    links = got.data["links"]
    assert links["t"] == [0.0, 0.5, 1.0, 1.0] and links["device"] == ["a", "a", "a", "b"]
    assert links["peer"] == ["b", "b", "ap", "ap"] and links["up"] == [True, False, True, False]
    assert links["rtt_ms"][0] == 3.5 and math.isnan(links["rtt_ms"][1]) and links["rtt_ms"][2:] == [10.0, 2.0]
    assert links["rssi_dbm"][0] == -60.0 and math.isnan(links["rssi_dbm"][1]) and links["rssi_dbm"][2:] == [-70.25, -1.0]
    assert got.data["stages"] == {"t": [0.25], "device": ["a"], "event": ["start"], "frame_id": [12], "host": ["h"],
                                  "pipeline": ["p"], "stage": ["s"], "processor": ["gpu"]}
    assert got.rows("odom") == got.rows("battery") == got.rows("diagnostics") == 0  # files not there: empty


def test_a_parquet_file_goes_before_a_csv_of_the_same_table(tmp_path):
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    rec = tmp_path / "rec"
    _write(rec, "odom.csv", COLUMNS["odom"], ("0", "csv", "1", "2", "3"))
    pq.write_table(pa.table({"t": [0.5], "device": ["pq"], "x_m": [1.0], "y_m": [2.0], "speed_mps": [None]}),
                   rec / "odom.parquet")
    got = read_recording(rec).data["odom"]
    assert got["t"] == [0.5] and got["device"] == ["pq"] and got["x_m"] == [1.0] and math.isnan(got["speed_mps"][0])
    only = tmp_path / "only"
    only.mkdir()
    pq.write_table(pa.table({"t": [0.0], "device": ["a"], "x_m": [1.0], "y_m": [2.0], "speed_mps": [3.0]}),
                   only / "odom.parquet")
    assert read_recording(only).data["odom"]["speed_mps"] == [3.0]  # a Parquet file alone is a recording


def test_every_refusal_of_the_csv_layout_names_the_file_and_row(tmp_path):
    def refused(name, header, *rows):  # noqa: ANN001, ANN002, ANN202
        folder = tmp_path / f"r{len(list(tmp_path.iterdir()))}"
        _write(folder, name, header, *rows)
        with pytest.raises(ConfigError) as err:
            read_recording(folder)
        return str(err.value).replace(str(folder), "DIR")

    stages = COLUMNS["stages"]
    assert refused("stages.csv", stages, ("0", "a", "start", "x1", "h", "p", "s", "gpu")) == (
        "DIR/stages.csv row 2: frame_id 'x1' is not an integer")
    assert refused("stages.csv", stages, ("0", "a", "start", "1", "h", "p", "s", "gpu"),
                   ("0", "a", "end", "1.5", "h", "p", "s", "gpu")) == "DIR/stages.csv row 3: frame_id '1.5' is not an integer"
    assert refused("odom.csv", COLUMNS["odom"], ("0", "a", "1", "two", "0")) == "DIR/odom.csv row 2: y_m 'two' is not a number"
    assert refused("odom.csv", ("t", "device", "speed_mps", "y_m"), ("0", "a", "1", "2")) == (
        "DIR/odom.csv: no column x_m (docs/recordings.md lists the layout)")
    assert refused("odom.csv", ("device", "y_m")) == (
        "DIR/odom.csv: no column t, x_m, speed_mps (docs/recordings.md lists the layout)")
    assert refused("odom.csv", COLUMNS["odom"], ("1", "a", "0", "0", "0"), ("2", "b", "0", "0", "0"),
                   ("1.5", "b", "0", "0", "0")) == (
        "DIR/odom.csv: b: time goes backwards at t = 1.500000 s (row 4, after 2.000000 s)")
    # each device's time is its own; equal times are fine
    folder = tmp_path / "ok"
    _write(folder, "odom.csv", COLUMNS["odom"], ("2", "a", "0", "0", "0"), ("1", "b", "0", "0", "0"), ("2", "a", "0", "0", "0"))
    assert read_recording(folder).data["odom"]["t"] == [2.0, 1.0, 2.0]


def test_what_is_read_as_which_format(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(read, "_read_ros", lambda p: seen.append(("ros", p)) or "ros")
    monkeypatch.setattr(read, "_read_table_folder", lambda p: seen.append(("table", p)) or "table")
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("x")
    (bag / "odom.csv").write_text("x")
    (tmp_path / "plain.mcap").write_bytes(b"x")
    (tmp_path / "csv").mkdir()
    (tmp_path / "csv" / "stages.csv").write_text("x")
    (tmp_path / "pq").mkdir()
    (tmp_path / "pq" / "odom.parquet").write_text("x")
    (tmp_path / "dir.mcap").mkdir()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "battery.csv").write_text("x")  # a table, but neither odom nor stages
    (tmp_path / "other" / "metadata.yaml").mkdir()  # not a file
    assert read_recording(bag) == "ros" and read_recording(str(tmp_path / "plain.mcap")) == "ros"
    assert read_recording(tmp_path / "csv") == "table" and read_recording(tmp_path / "pq") == "table"
    assert seen == [("ros", bag), ("ros", tmp_path / "plain.mcap"), ("table", tmp_path / "csv"),
                    ("table", tmp_path / "pq")]
    for path in (tmp_path / "dir.mcap", tmp_path / "other", tmp_path / "csv" / "stages.csv"):
        with pytest.raises(ConfigError) as err:
            read_recording(path)
        assert str(err.value) == f"{path}: not a recording (give {FORMATS})"
    with pytest.raises(ConfigError) as err:
        read_recording(tmp_path / "gone.mcap")
    assert str(err.value) == f"{tmp_path / 'gone.mcap'}: no such file or folder"
    assert FORMATS == "a rosbag2 folder (metadata.yaml), an .mcap file, or a folder of the CSV / Parquet layout"


def test_an_empty_file_has_no_columns_and_parquet_without_pyarrow_says_so(tmp_path, monkeypatch):
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "odom.csv").write_text("")
    with pytest.raises(ConfigError) as err:
        read_recording(rec)
    assert str(err.value) == f"{rec / 'odom.csv'}: no column t, device, x_m, y_m, speed_mps (docs/recordings.md lists the layout)"
    pq = tmp_path / "pq"
    pq.mkdir()
    (pq / "stages.parquet").write_bytes(b"PAR1")
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)  # as if pyarrow were not installed
    with pytest.raises(ConfigError) as err:
        read_recording(pq)
    assert str(err.value) == f"{pq / 'stages.parquet'}: reading Parquet needs pyarrow (pip install pyarrow)"


def test_each_topic_keeps_its_own_time_and_is_named_when_it_goes_back():
    odom = lambda ns: NS(header=_header(ns), pose=NS(pose=NS(position=NS(x=0.0, y=0.0))),  # noqa: E731
                         twist=NS(twist=NS(linear=NS(x=0.0, y=0.0))))
    battery = lambda ns: NS(header=_header(ns), percentage=0.5, voltage=24.0, current=-1.0)  # noqa: E731
    diag = lambda ns, dev: NS(header=_header(ns), status=[NS(name=f"{dev}/compute", values=_kv(**COMPUTE))])  # noqa: E731
    body = {"event": "start", "frame_id": 1, "host": "a", "pipeline": "p", "stage": "s", "processor": "gpu"}
    stage = NS(data=json.dumps(body))
    for kind, make in (("odom", lambda ns, dev: odom(ns)), ("battery", lambda ns, dev: battery(ns)),
                       ("diagnostics", diag), ("stage_events", lambda ns, dev: stage)):
        msgtype = MSGTYPES[kind]
        # Xa's messages stamped before a's: each topic's time is its own
        out = _decode((f"/a/{kind}", msgtype, make(2_000_000_000, "a"), 2_000_000_000),
                      (f"/Xa/{kind}", msgtype, make(1_000_000_000, "Xa"), 1_000_000_000))
        table = {"odom": "odom", "battery": "battery", "diagnostics": "diagnostics", "stage_events": "stages"}[kind]
        assert out.data[table]["device"] == ["a", "Xa"] and out.data[table]["t"] == [0.0, -1.0], kind
        assert _refused((f"/Xa/{kind}", msgtype, make(2_000_000_000, "Xa"), 2_000_000_000),
                        (f"/Xa/{kind}", msgtype, make(1_500_000_000, "Xa"), 1_500_000_000)) == (
            f"rec: /Xa/{kind}: time goes backwards at t = -0.500000 s (after 0.000000 s)"), kind


def test_a_ros_recording_names_its_file_and_needs_rosbags(tmp_path, monkeypatch):
    pytest.importorskip("rosbags")
    pytest.importorskip("mcap")
    from cohortsim.recordings import export

    t = Tables()
    t.add("odom", t=0.0, device="a", x_m=0.0, y_m=0.0, speed_mps=0.0)
    t.add("odom", t=1.25, device="a", x_m=1.0, y_m=0.0, speed_mps=0.8)
    path = tmp_path / "r.mcap"
    export.write_mcap(t, path)
    got = read_recording(path)
    assert got.source == str(path) and got.data["odom"]["t"] == [0.0, 1.25]
    # logged in the other order: the second message's stamp is before the first's
    made = export.messages

    def swapped(tables, ts):  # noqa: ANN001, ANN202
        (t0, *a), (t1, *b) = made(tables, ts)
        return [(t0, *b), (t1, *a)]

    monkeypatch.setattr(export, "messages", swapped)
    back = tmp_path / "back.mcap"
    export.write_mcap(t, back)
    with pytest.raises(ConfigError) as err:
        read_recording(back)
    assert str(err.value) == f"{back}: /a/odom: time goes backwards at t = -1.250000 s (after 0.000000 s)"
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)  # as if the ros extra were not installed
    with pytest.raises(ConfigError) as err:
        read_recording(path)
    assert str(err.value) == "reading ROS 2 recordings needs the `ros` extra: pip install 'cohortsim[ros]'"


def test_a_bag_without_message_definitions_is_read_with_the_humble_types(tmp_path):
    """Bags recorded before rosbag2 stored the message definitions (Humble's, say) carry only the
    type names: the standard types of ROS 2 Humble decode them."""
    pytest.importorskip("rosbags")
    import sqlite3

    from cohortsim.recordings.export import write_bag

    t = Tables()
    t.add("odom", t=0.0, device="a", x_m=1.0, y_m=2.0, speed_mps=0.0)
    t.add("battery", t=0.5, device="a", soc=0.5, voltage_v=24.0, current_a=-1.0)
    write_bag(t, tmp_path / "bag", "sqlite3")
    (db,) = (tmp_path / "bag").glob("*.db3")
    with sqlite3.connect(db) as con:
        con.execute("DELETE FROM message_definitions")
    con.close()
    got = read_recording(tmp_path / "bag").data
    assert got["odom"]["x_m"] == [1.0] and got["battery"]["soc"] == [0.5] and got["battery"]["t"] == [0.5]


def test_topics_of_other_types_are_left_out_of_a_ros_recording(tmp_path, monkeypatch):
    pytest.importorskip("rosbags")
    pytest.importorskip("mcap")
    from cohortsim.recordings import export

    made = export.messages

    def with_cmd_vel(tables, ts):  # noqa: ANN001, ANN202 - and a velocity command nobody reads
        v = ts.types["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0)
        twist = ts.types["geometry_msgs/msg/Twist"](linear=v, angular=v)
        return [*made(tables, ts), (0.5, "/a/cmd_vel", "geometry_msgs/msg/Twist", twist)]

    monkeypatch.setattr(export, "messages", with_cmd_vel)
    t = Tables()
    t.add("odom", t=0.0, device="a", x_m=1.0, y_m=2.0, speed_mps=0.0)
    export.write_mcap(t, tmp_path / "r.mcap")
    got = read_recording(tmp_path / "r.mcap")
    assert got.data["odom"]["x_m"] == [1.0] and got.devices() == ["a"]


def test_a_row_missing_a_column_is_refused_whole():
    """``Tables.add`` names the first missing column and appends nothing, so the table's columns
    keep one length (it used to append the columns before the missing one)."""
    t = Tables()
    t.add("odom", t=0.0, device="a", x_m=0.0, y_m=0.0, speed_mps=0.0)
    with pytest.raises(KeyError, match="speed_mps"):
        t.add("odom", t=1.0, device="a", x_m=1.0, y_m=0.0)
    assert {c: len(v) for c, v in t.data["odom"].items()} == {c: 1 for c in COLUMNS["odom"]}
