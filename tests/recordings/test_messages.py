"""The export's messages field by field, from tables made by hand, and what each writer puts in
its file: the ROS 2 types, frames, stamps, diagnostics' key-values and the stage events' JSON.
Fast, and first for a mutant of ``cohortsim.recordings``."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from cohortsim.formats.read import read_recording  # noqa: E402
from cohortsim.formats.tables import Tables  # noqa: E402
from cohortsim.recordings.export import messages, write_bag, write_csv, write_mcap  # noqa: E402

TS = get_typestore(Stores.ROS2_HUMBLE)


def _tables(ap: bool = True) -> Tables:
    t = Tables(source="hand")
    if ap:
        t.add("access_point", x_m=5.0, y_m=20.0)
    t.add("odom", t=0.0, device="a", x_m=1.0, y_m=2.0, speed_mps=0.5)
    t.add("odom", t=1.25, device="a", x_m=1.5, y_m=2.0, speed_mps=0.4)
    t.add("battery", t=1.25, device="a", soc=0.5, voltage_v=24.0, current_a=-2.0)
    for time, dev, q in ((1.25, "a", 2.0), (2.0, "a", 0.0), (2.0, "b", 1.0)):
        t.add("diagnostics", t=time, device=dev, cpu_util=0.25, gpu_util=0.5, temperature_c=41.5, queue=q,
              cpu_power_w=10.0, gpu_power_w=20.0, compute_power_w=33.0)
    t.add("links", t=1.25, device="a", peer="access_point", up=True, rssi_dbm=-60.5, rtt_ms=3.0)
    t.add("links", t=2.0, device="a", peer="b", up=False, rssi_dbm=math.nan, rtt_ms=math.nan)
    t.add("links", t=3.0, device="b", peer="a", up=True, rssi_dbm=-1.0, rtt_ms=1.0)  # no diagnostics then: dropped
    t.add("stages", t=1.25, device="b", event="start", frame_id=7, host="a", pipeline="clip", stage="enc",
          processor="gpu")
    return t


def _stamp(msg) -> tuple[int, int]:  # noqa: ANN001
    return msg.header.stamp.sec, msg.header.stamp.nanosec


def test_every_record_is_its_ros_message_in_time_order():
    msgs = messages(_tables(), TS)
    # at one time: the transform, odometry, battery, diagnostics, then stage events
    assert [(t, topic) for t, topic, _, _ in msgs] == [
        (0.0, "/tf_static"), (0.0, "/a/odom"), (1.25, "/a/odom"), (1.25, "/a/battery"), (1.25, "/a/diagnostics"),
        (1.25, "/b/stage_events"), (2.0, "/a/diagnostics"), (2.0, "/b/diagnostics")]
    types = [m[2] for m in msgs]
    assert types == ["tf2_msgs/msg/TFMessage", "nav_msgs/msg/Odometry", "nav_msgs/msg/Odometry",
                     "sensor_msgs/msg/BatteryState", "diagnostic_msgs/msg/DiagnosticArray", "std_msgs/msg/String",
                     "diagnostic_msgs/msg/DiagnosticArray", "diagnostic_msgs/msg/DiagnosticArray"]
    assert [type(m[3]).__name__ for m in msgs] == [t.replace("/", "__") for t in types]
    assert messages(_tables(ap=False), TS)[0][1] == "/a/odom"  # no access point: no transform

    tf = msgs[0][3].transforms
    assert len(tf) == 1 and tf[0].child_frame_id == "access_point" and tf[0].header.frame_id == "map"
    assert _stamp(tf[0]) == (0, 0)
    tr, rot = tf[0].transform.translation, tf[0].transform.rotation
    assert (tr.x, tr.y, tr.z) == (5.0, 20.0, 0.0) and (rot.x, rot.y, rot.z, rot.w) == (0.0, 0.0, 0.0, 1.0)

    odom = msgs[2][3]
    assert _stamp(odom) == (1, 250_000_000) and odom.header.frame_id == "map" and odom.child_frame_id == "a/base_link"
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    assert (p.x, p.y, p.z) == (1.5, 2.0, 0.0) and (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    lin, ang = odom.twist.twist.linear, odom.twist.twist.angular
    assert (lin.x, lin.y, lin.z) == (0.4, 0.0, 0.0) and (ang.x, ang.y, ang.z) == (0.0, 0.0, 0.0)
    for cov in (odom.pose.covariance, odom.twist.covariance):
        assert cov.dtype == np.float64 and cov.shape == (36,) and not cov.any()

    b = msgs[3][3]
    assert _stamp(b) == (1, 250_000_000) and b.header.frame_id == "a/base_link"
    assert (b.voltage, b.current, b.percentage) == (24.0, -2.0, 0.5)
    assert all(math.isnan(v) for v in (b.temperature, b.charge, b.capacity, b.design_capacity))
    assert (b.power_supply_status, b.power_supply_health, b.power_supply_technology) == (2, 1, 2)  # discharging, good, Li-ion
    assert b.present is True and b.location == "" and b.serial_number == ""
    assert b.cell_voltage.dtype == b.cell_temperature.dtype == np.float32 and len(b.cell_voltage) == len(b.cell_temperature) == 0

    compute_values = [("cpu_util", "0.25"), ("gpu_util", "0.5"), ("temperature_c", "41.5"), ("queue", "2.0"),
                      ("cpu_power_w", "10.0"), ("gpu_power_w", "20.0"), ("compute_power_w", "33.0")]
    d = msgs[4][3]
    assert _stamp(d) == (1, 250_000_000) and d.header.frame_id == "a/base_link"
    compute, link = d.status
    assert (compute.level, compute.name, compute.message, compute.hardware_id) == (0, "a/compute", "", "a")
    assert [(kv.key, kv.value) for kv in compute.values] == compute_values
    assert (link.level, link.name, link.message, link.hardware_id) == (0, "a/link", "", "a")
    assert [(kv.key, kv.value) for kv in link.values] == [("peer", "access_point"), ("up", "true"),
                                                        ("rssi_dbm", "-60.5"), ("rtt_ms", "3.0")]
    down = msgs[6][3].status[1]
    assert (down.level, down.name, down.message, down.hardware_id) == (2, "a/link", "link down", "a")
    assert [(kv.key, kv.value) for kv in down.values] == [("peer", "b"), ("up", "false")]
    assert [s.name for s in msgs[7][3].status] == ["b/compute"]  # b's link is at another time
    assert msgs[7][3].header.frame_id == "b/base_link" and _stamp(msgs[7][3]) == (2, 0)

    assert msgs[5][3].data == ('{"t": 1.25, "event": "start", "frame_id": 7, "host": "a", "pipeline": "clip", '
                               '"stage": "enc", "processor": "gpu", "executor": "b"}')


def test_a_stamp_is_the_time_rounded_to_the_nanosecond():
    t = Tables()
    for time in (2.0000000004, 2.9999999996, 1e-9):
        t.add("odom", t=time, device="a", x_m=0.0, y_m=0.0, speed_mps=0.0)
    assert [_stamp(m[3]) for m in messages(t, TS)] == [(0, 1), (2, 0), (3, 0)]


def test_the_mcap_file_has_ros2_schemas_cdr_and_the_log_times(tmp_path):
    from mcap.reader import make_reader

    tables = _tables()
    path = tmp_path / "out" / "r.mcap"
    assert write_mcap(tables, path) == 8
    with path.open("rb") as fh:
        reader = make_reader(fh)
        header, summary = reader.get_header(), reader.get_summary()
        assert (header.profile, header.library) == ("ros2", "cohortsim")
        schemas = {s.id: s for s in summary.schemas.values()}
        assert sorted(s.name for s in schemas.values()) == [
            "diagnostic_msgs/msg/DiagnosticArray", "nav_msgs/msg/Odometry", "sensor_msgs/msg/BatteryState",
            "std_msgs/msg/String", "tf2_msgs/msg/TFMessage"]  # one per type
        for s in schemas.values():
            assert s.encoding == "ros2msg" and s.data.decode() == TS.generate_msgdef(s.name, ros_version=2)[0]
        channels = {c.id: c for c in summary.channels.values()}
        assert sorted(c.topic for c in channels.values()) == [
            "/a/battery", "/a/diagnostics", "/a/odom", "/b/diagnostics", "/b/stage_events", "/tf_static"]
        assert all(c.message_encoding == "cdr" for c in channels.values())
        assert all(schemas[c.schema_id].name == t for c in channels.values() for tp, _, t, _ in messages(tables, TS)
                   if tp == c.topic)
        fh.seek(0)
        got = [(channels[m.channel_id].topic, m.log_time, m.publish_time, bytes(m.data))
               for _, _, m in make_reader(fh).iter_messages(log_time_order=False)]
    want = [(tp, round(t * 1e9), round(t * 1e9), bytes(TS.serialize_cdr(msg, mt))) for t, tp, mt, msg in messages(tables, TS)]
    assert got == want
    assert list((tmp_path / "out").iterdir()) == [path]  # no temporary left beside it


@pytest.mark.parametrize("storage,suffix", [("sqlite3", ".db3"), ("mcap", ".mcap")])
def test_a_bag_is_one_folder_of_its_storage_that_reads_back(tmp_path, storage, suffix):
    from rosbags.rosbag2 import Reader

    tables = _tables()
    folder = tmp_path / "bag"
    assert write_bag(tables, folder, storage) == 8
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # the temporary is gone
    assert [p.suffix for p in folder.iterdir() if p.name != "metadata.yaml"] == [suffix]
    with Reader(folder) as r:
        assert r.message_count == 8
        got = [(c.topic, c.msgtype, ns) for c, ns, _ in r.messages()]
    assert got == [(tp, mt, round(t * 1e9)) for t, tp, mt, _ in messages(tables, TS)]
    back = read_recording(folder)
    assert back.data["odom"]["x_m"] == [1.0, 1.5] and back.data["access_point"] == {"x_m": [5.0], "y_m": [20.0]}
    with pytest.raises(KeyError):
        write_bag(tables, tmp_path / "other", "zip")


def test_the_csv_layout_is_one_file_per_table_cell_by_cell(tmp_path):
    folder = tmp_path / "csv"
    assert write_csv(_tables(), folder) == 11  # rows over every table
    assert sorted(p.name for p in folder.iterdir()) == [
        "access_point.csv", "battery.csv", "diagnostics.csv", "links.csv", "odom.csv", "stages.csv"]
    assert folder.stat().st_mode & 0o777 == 0o755
    assert (folder / "links.csv").read_bytes() == (
        b"t,device,peer,up,rssi_dbm,rtt_ms\r\n1.25,a,access_point,True,-60.5,3.0\r\n2.0,a,b,False,,\r\n"
        b"3.0,b,a,True,-1.0,1.0\r\n")
    assert (folder / "stages.csv").read_text() == (
        "t,device,event,frame_id,host,pipeline,stage,processor\n1.25,b,start,7,a,clip,enc,gpu\n")
    assert (folder / "access_point.csv").read_text() == "x_m,y_m\n5.0,20.0\n"
    t = Tables()
    t.add("odom", t=0.1, device="a", x_m=0.1 + 0.2, y_m=1e-20, speed_mps=math.nan)
    write_csv(t, tmp_path / "exact")
    # floats as repr: every digit kept; NaN as an empty cell
    assert (tmp_path / "exact" / "odom.csv").read_text() == "t,device,x_m,y_m,speed_mps\n0.1,a,0.30000000000000004,1e-20,\n"
    assert (tmp_path / "exact" / "battery.csv").read_text() == "t,device,soc,voltage_v,current_a\n"


def test_a_folder_that_is_not_a_whole_run_is_refused_naming_what_is_missing(tmp_path):
    from cohortsim.core.errors import ConfigError
    from cohortsim.recordings.export import NEEDED, _csv_rows, tables_from_run

    assert NEEDED == ("summary.json", "trace.csv", "telemetry.csv", "scenario.yaml")
    for i, name in enumerate(NEEDED):
        folder = tmp_path / f"run{i}"
        folder.mkdir()
        for other in NEEDED[:i]:
            (folder / other).write_text("")
        with pytest.raises(ConfigError) as err:
            tables_from_run(folder)
        assert str(err.value) == f"{folder}: no {name} (give a folder written by `cohortsim run --out`)"
    path = tmp_path / "telemetry.csv"
    path.write_text("t,device,soc\n0,a,1\n")
    with pytest.raises(ConfigError) as err:
        _csv_rows(path, ("t", "device", "present", "alive", "soc"))
    assert str(err.value) == (f"{path}: no column present, alive (written by an older cohortsim; run it again "
                              "with this one)")
    assert _csv_rows(path, ("t", "soc")) == [{"t": "0", "device": "a", "soc": "1"}]
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ConfigError) as err:
        _csv_rows(tmp_path / "empty.csv", ("t",))
    assert str(err.value).endswith("empty.csv: no column t (written by an older cohortsim; run it again with this one)")


TELEMETRY = ("t", "device", "present", "alive", "soc", "power_w", "temp_c", "cpu", "gpu", "queue", "rssi_dbm",
             "rtt_ms", "x_m", "y_m", "total_energy_wh")


def _run_folder(tmp_path, topology: str = "access_point"):  # noqa: ANN001, ANN202
    """A run folder by hand: husky on its battery (with a 3 W payload), laptop on mains."""
    import yaml

    from cohortsim.config.loading import bundled_devices, bundled_scenarios

    folder = tmp_path / "run"
    folder.mkdir(parents=True)
    husky = yaml.safe_load(bundled_devices()["husky"].read_text())
    husky["power"]["payload_base_w"] = 3.0
    (folder / "hk.yaml").write_text(yaml.safe_dump(husky))
    sc = yaml.safe_load(bundled_scenarios()["fault-sprint"].read_text())
    fleet = {d["id"]: d for d in sc["fleet"]}
    fleet["husky"]["profile"] = "hk.yaml"
    sc["fleet"] = [fleet["husky"], fleet["laptop"]]
    for d in sc["fleet"]:
        d.pop("join_at_s", None), d.pop("leave_at_s", None), d.pop("crash_at_s", None)
    sc.pop("faults", None)
    sc["network"]["topology"] = topology
    if topology == "access_point":
        sc["network"]["access_point_position_m"] = [5.0, 20.0]
    (folder / "scenario.yaml").write_text(yaml.safe_dump(sc))
    (folder / "summary.json").write_text("{}")
    rows = [  # t, device, present, alive, soc, power_w, temp, cpu, gpu, queue, rssi, rtt, x, y, energy
        (0, "husky", True, True, 1.0, 100.0, 25.0, 0.5, 0.25, 1, -50.0, 4.0, 0.0, 0.0, 0.0),
        (0, "laptop", True, True, 1.0, 60.0, 30.0, 0.0, 1.0, 0, -55.5, 6.0, 1.0, 1.0, 0.0),
        (1, "husky", True, True, 0.99, 90.0, 26.0, 1.0, 0.0, 2, -80.0, 1e4, 3.0, 4.0, 0.05),  # link down
        (2, "husky", True, False, 0.98, 10.0, 26.0, 0.0, 0.0, 0, -200.0, 1e4, 3.0, 4.0, 0.1),  # crashed
        (2, "laptop", False, False, 1.0, 0.0, 30.0, 0.0, 0.0, 0, -200.0, 1e4, 9.0, 9.0, 0.0),  # out of the fleet
        (2, "husky", True, True, 0.98, 40.0, 26.0, 0.0, 0.0, 0, -60.0, 5.0, 3.0, 4.0, 0.1),  # the same t again
        (4, "laptop", True, True, 1.0, 60.0, 30.0, 0.0, 0.0, 0, -57.0, 7.0, 9.0, 13.0, 0.0),
    ]
    (folder / "telemetry.csv").write_text("\n".join([",".join(TELEMETRY), *(",".join(map(str, r)) for r in rows)]) + "\n")
    trace = ("frame_id", "host", "pipeline", "stage", "executor", "t_start", "t_end", "outcome", "processor")
    (folder / "trace.csv").write_text("\n".join([",".join(trace), "3,husky,clip,clip_text,laptop,1.5,1.75,done,gpu",
                                                 "4,husky,clip,clip_text,husky,0.5,0.75,lost,gpu",
                                                 "2,husky,sam,sam_encoder,husky,0.25,2.5,done,cpu"]) + "\n")
    return folder


def test_a_run_folder_becomes_the_topics_a_robot_publishes(tmp_path):
    from cohortsim.recordings.export import tables_from_run

    got = tables_from_run(_run_folder(tmp_path))
    d = got.data
    assert got.source == str(tmp_path / "run") and d["access_point"] == {"x_m": [5.0], "y_m": [20.0]}
    assert d["odom"] == {"t": [0.0, 0.0, 1.0, 2.0, 2.0, 4.0], "device": ["husky", "laptop", "husky", "husky", "husky", "laptop"],
                         "x_m": [0.0, 1.0, 3.0, 3.0, 3.0, 9.0], "y_m": [0.0, 1.0, 4.0, 4.0, 4.0, 13.0],
                         # 5 m in 1 s; then still; the laptop from its last row (out of the fleet at 9, 9): 4 m in 2 s
                         "speed_mps": [0.0, 0.0, 5.0, 0.0, 0.0, 2.0]}
    # the battery: the mean power of each interval from the energy counter (0.05 Wh in 1 s: 180 W), the
    # sampled power at the first row and at a repeated time; the laptop is on mains
    assert d["battery"]["device"] == ["husky"] * 4 and d["battery"]["soc"] == [1.0, 0.99, 0.98, 0.98]
    assert d["battery"]["voltage_v"] == [24.0] * 4
    assert d["battery"]["current_a"] == pytest.approx([-100 / 24, -180 / 24, -180 / 24, -40 / 24], rel=1e-12)
    # diagnostics while the compute is up: the rails by the profile's power model, plus the payload
    diag = d["diagnostics"]
    assert diag["t"] == [0.0, 0.0, 1.0, 2.0, 4.0] and diag["device"] == ["husky", "laptop", "husky", "husky", "laptop"]
    assert diag["cpu_power_w"] == [10 + 105 * 0.5, 5.0, 115.0, 10.0, 5.0]
    assert diag["gpu_power_w"] == [17 + 333 * 0.25, 130.0, 17.0, 17.0, 5.0]
    assert diag["compute_power_w"] == [62.5 + 100.25 + 3, 135.0, 135.0, 30.0, 10.0]
    assert diag["cpu_util"] == [0.5, 0.0, 1.0, 0.0, 0.0] and diag["gpu_util"] == [0.25, 1.0, 0.0, 0.0, 0.0]
    assert diag["temperature_c"] == [25.0, 30.0, 26.0, 26.0, 30.0] and diag["queue"] == [1.0, 0.0, 2.0, 0.0, 0.0]
    links = d["links"]
    assert links["peer"] == ["access_point"] * 5 and links["up"] == [True, True, False, True, True]
    assert links["rssi_dbm"][:2] == [-50.0, -55.5] and links["rtt_ms"][:2] == [4.0, 6.0]
    assert math.isnan(links["rssi_dbm"][2]) and math.isnan(links["rtt_ms"][2])  # an RTT of 1e4 ms: down
    assert links["rssi_dbm"][3:] == [-60.0, -57.0] and links["rtt_ms"][3:] == [5.0, 7.0]
    s = d["stages"]  # done stages only, a start and an end each, in time order
    assert list(zip(s["t"], s["device"], s["event"], s["frame_id"], strict=True)) == [
        (0.25, "husky", "start", 2), (1.5, "laptop", "start", 3), (1.75, "laptop", "end", 3), (2.5, "husky", "end", 2)]
    assert s["host"] == ["husky"] * 4 and s["pipeline"] == ["sam", "clip", "clip", "sam"]
    assert s["stage"] == ["sam_encoder", "clip_text", "clip_text", "sam_encoder"] and s["processor"] == ["cpu", "gpu", "gpu", "cpu"]
    mesh = tables_from_run(_run_folder(tmp_path / "mesh", topology="ad_hoc")).data
    assert mesh["access_point"] == {"x_m": [], "y_m": []} and set(mesh["links"]["peer"]) == {"nearest_peer"}


def test_without_the_ros_extra_the_writers_say_what_to_install(tmp_path, monkeypatch):
    import sys

    from cohortsim.core.errors import ConfigError

    monkeypatch.setitem(sys.modules, "mcap.writer", None)  # rosbags there, mcap not
    with pytest.raises(ConfigError) as err:
        write_mcap(_tables(), tmp_path / "r.mcap")
    assert str(err.value) == "MCAP export needs the `ros` extra: pip install 'cohortsim[ros]'"
    monkeypatch.setitem(sys.modules, "rosbags.typesys", None)
    for write in (lambda: write_mcap(_tables(), tmp_path / "r.mcap"), lambda: write_bag(_tables(), tmp_path / "bag")):
        with pytest.raises(ConfigError) as err:
            write()
        assert str(err.value) == "ROS 2 recordings need the `ros` extra: pip install 'cohortsim[ros]'"
    assert sorted(tmp_path.iterdir()) == []  # nothing written


def test_a_bag_is_stored_as_mcap_unless_told(tmp_path):
    write_bag(_tables(), tmp_path / "bag")
    assert sorted(p.suffix for p in (tmp_path / "bag").iterdir()) == [".mcap", ".yaml"]


def test_a_bad_scenario_in_a_run_folder_is_named_by_its_file(tmp_path):
    import yaml

    from cohortsim.core.errors import ConfigError
    from cohortsim.recordings.export import tables_from_run

    folder = _run_folder(tmp_path)
    sc = yaml.safe_load((folder / "scenario.yaml").read_text())
    sc["area"]["width_m"] = 0
    (folder / "scenario.yaml").write_text(yaml.safe_dump(sc))
    with pytest.raises(ConfigError) as err:
        tables_from_run(folder)
    assert str(err.value) == f"{folder / 'scenario.yaml'}: area.width_m: must be > 0 (got 0)"
