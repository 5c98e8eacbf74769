"""The parts of ``calibrate`` on tables made by hand: how stage events pair into service times,
and the lines that name a missing topic or device."""

from __future__ import annotations

import re

import pytest

pytest.importorskip("scipy")

from cohortsim.calibration.fit_profile import PARTS, _rows, service_samples  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.formats.tables import Tables  # noqa: E402


def _stage(t: Tables, time: float, event: str, frame: int, stage: str = "enc", proc: str = "gpu",
           device: str = "a", host: str = "a", pipeline: str = "p") -> None:
    t.add("stages", t=time, device=device, event=event, frame_id=frame, host=host, pipeline=pipeline, stage=stage,
          processor=proc)


@pytest.fixture
def hand_fit(monkeypatch):  # noqa: ANN001, ANN201
    """``calibrate``, the base profile (stage/husky) and a network (fault-sprint's), with the
    bootstrap cut to 10 resamples: these tests look at where each fit lands, not its intervals."""
    import cohortsim as cs
    from cohortsim.calibration import fits
    from cohortsim.calibration.fit_profile import calibrate
    from cohortsim.config.loading import load_device

    monkeypatch.setattr(fits, "BOOTSTRAP", 10)
    return calibrate, load_device("stage/husky"), cs.load_scenario("fault-sprint").network


def test_starts_and_ends_pair_by_frame_host_pipeline_and_stage_in_order():
    t = Tables(source="rec")
    _stage(t, 0.0, "start", 1)
    _stage(t, 0.5, "start", 2)
    _stage(t, 0.75, "end", 2)  # frame 2 ends first
    _stage(t, 1.0, "end", 1)
    _stage(t, 1.0, "start", 1)  # frame 1's stage again (a rerun after a failure): a second pair
    _stage(t, 1.5, "end", 1)
    _stage(t, 2.0, "end", 3)  # an end with no start: left out
    _stage(t, 2.0, "start", 4)  # a start with no end: left out
    _stage(t, 2.0, "start", 1, host="b")  # another host's frame 1
    _stage(t, 2.25, "end", 1, host="b")
    _stage(t, 2.0, "start", 1, pipeline="q")
    _stage(t, 2.5, "end", 1, pipeline="q")
    _stage(t, 3.0, "start", 1, stage="dec", proc="cpu")
    _stage(t, 3.125, "end", 1, stage="dec", proc="cpu")
    _stage(t, 0.0, "start", 9, device="b")  # another executor's
    _stage(t, 9.0, "end", 9, device="b")
    assert service_samples(t, "a") == {("enc", "gpu"): [0.25, 1.0, 0.5, 0.25, 0.5], ("dec", "cpu"): [0.125]}
    assert service_samples(t, "b") == {("enc", "gpu"): [9.0]}
    assert service_samples(t, "c") == {}


def test_a_missing_topic_names_the_part_to_keep():
    a, b = Tables(source="one.mcap"), Tables(source="two.mcap")
    a.add("odom", t=0.0, device="x", x_m=0.0, y_m=0.0, speed_mps=0.0)
    with pytest.raises(ConfigError) as err:
        _rows([a], "battery", "x", "battery", "battery")
    assert str(err.value) == ("one.mcap: no /x/battery messages for x (needed for the battery fit; --keep battery "
                              "keeps the base profile's)")
    with pytest.raises(ConfigError) as err:
        _rows([a, b], "diagnostics", "x", "diagnostics", "power")
    assert str(err.value) == ("2 recordings: no /x/diagnostics messages for x (needed for the power fit; --keep "
                              "power keeps the base profile's)")
    assert _rows([a, b], "battery", "x", "battery", "battery", required=False) == []
    b.add("odom", t=1.0, device="x", x_m=1.0, y_m=0.0, speed_mps=1.0)
    b.add("odom", t=1.0, device="y", x_m=1.0, y_m=0.0, speed_mps=1.0)
    assert _rows([a, b], "odom", "x", "odom", "platform") == [
        {"t": [0.0], "device": ["x"], "x_m": [0.0], "y_m": [0.0], "speed_mps": [0.0]},
        {"t": [1.0], "device": ["x"], "x_m": [1.0], "y_m": [0.0], "speed_mps": [1.0]}]
    assert PARTS == ("service", "power", "platform", "battery", "radio")


def _recording(n: int = 60):  # noqa: ANN202 - (Tables, the arrays behind them)
    """One device "d" by hand: 30 clip_text runs on the GPU and 5 sam_encoder runs on the CPU,
    rails linear in utilisation with a 3 W payload, a platform of 50 W + 20 W per m/s, a 100 Wh
    pack, a link to the access point at (0, 0) whose RSSI falls with distance and whose RTT has
    a knee at -60 dBm."""
    import numpy as np

    i = np.arange(n, dtype=float)
    wig = np.sin(i * 1.7)
    t = Tables(source="hand.mcap")
    t.data["access_point"] = {"x_m": [0.0], "y_m": [0.0]}
    z = np.tile([-1.0, 1.0], 15)
    service = np.exp(np.log(0.05) + 0.2 * z + 0.01 * np.sin(np.arange(30)))
    for k, s in enumerate(service):
        _stage(t, 10.0 * k, "start", k, stage="clip_text", device="d", host="d")
        _stage(t, 10.0 * k + s, "end", k, stage="clip_text", device="d", host="d")
    for k in range(5):
        _stage(t, 10.0 * k, "start", 100 + k, stage="sam_encoder", proc="cpu", device="d", host="d")
        _stage(t, 10.0 * k + 0.2, "end", 100 + k, stage="sam_encoder", proc="cpu", device="d", host="d")
    cpu_u, gpu_u = (i % 5) / 4, (i % 7) / 6
    cpu_w = 10.0 + 100.0 * cpu_u + wig
    gpu_w = 17.0 + 300.0 * gpu_u - wig
    compute = cpu_w + gpu_w + 3.0
    speed = (i % 3) / 2
    platform = 50.0 + 20.0 * speed + 0.5 * np.cos(i * 2.3)
    watts = platform + compute
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (watts[1:] + watts[:-1]))])
    soc = 0.9 - energy / (100.0 * 3600.0)
    dist = 2.0 + i
    rssi = 22.0 - 40.0 - 30.0 * np.log10(dist) - 2.0 * wig
    rtt_ms = 1000 * (0.004 + 0.002 * np.maximum(0.0, -60.0 - rssi))
    for k in range(n):
        t.add("odom", t=i[k], device="d", x_m=dist[k], y_m=0.0, speed_mps=speed[k])
        t.add("diagnostics", t=i[k], device="d", cpu_util=cpu_u[k], gpu_util=gpu_u[k], temperature_c=30.0, queue=0.0,
              cpu_power_w=cpu_w[k], gpu_power_w=gpu_w[k], compute_power_w=compute[k])
        t.add("battery", t=i[k], device="d", soc=soc[k], voltage_v=24.0, current_a=-watts[k] / 24.0)
        t.add("links", t=i[k], device="d", peer="access_point", up=True, rssi_dbm=rssi[k], rtt_ms=rtt_ms[k])
    arrays = dict(service=service, cpu_u=cpu_u, gpu_u=gpu_u, cpu_w=cpu_w, gpu_w=gpu_w, speed=speed,
                  platform=platform, t=i, soc=soc, watts=watts, dist=dist, rssi=rssi, rtt=rtt_ms / 1000)
    return t, arrays


def test_calibrate_puts_each_fit_where_it_belongs_in_the_profile_and_network(hand_fit):
    import numpy as np

    from cohortsim.calibration import fits

    calibrate, base, net = hand_fit
    tables, a = _recording()
    cal = calibrate([tables], "d", base, net, name="d-fitted")
    p = cal.profile
    assert cal.device == "d" and p.name == "d-fitted"
    assert p.description == "Calibrated from recordings of d, starting from the husky profile."
    assert [f.what for f in cal.fits] == ["service clip_text on the gpu", "power cpu", "power gpu", "power platform",
                                          "battery", "rtt", "path loss"]
    assert cal.kept == ["service sam_encoder on the cpu: 5 samples < 30, kept from the base profile"]
    assert p.stages["sam_encoder"].cpu == base.stages["sam_encoder"].cpu and p.stages["yolo"] == base.stages["yolo"]
    lg = fits.lognormal(a["service"], "s")
    got = p.stages["clip_text"].gpu
    assert got.kind == "lognormal" and got.mean_s == pytest.approx(lg["mean_s"].value, rel=1e-9)
    assert got.cv == pytest.approx(lg["cv"].value, rel=1e-9)
    cpu, gpu = fits.power(a["cpu_u"], a["cpu_w"], "cpu"), fits.power(a["gpu_u"], a["gpu_w"], "gpu")
    pw = p.power
    assert (pw.cpu_idle_w, pw.cpu_peak_w) == pytest.approx((cpu["cpu_idle_w"].value, cpu["cpu_peak_w"].value), rel=1e-9)
    assert (pw.gpu_idle_w, pw.gpu_peak_w) == pytest.approx((gpu["gpu_idle_w"].value, gpu["gpu_peak_w"].value), rel=1e-9)
    assert pw.payload_base_w == pytest.approx(3.0, rel=1e-9)
    plat = fits.platform(a["speed"], a["platform"])
    assert (pw.platform_base_w, pw.motion_w_per_mps) == pytest.approx(
        (plat["platform_base_w"].value, plat["motion_w_per_mps"].value), rel=1e-9)
    bat = fits.battery(a["t"], a["soc"], a["watts"], np.zeros(60, dtype=int))
    assert p.battery.capacity_wh == pytest.approx(bat["capacity_wh"].value, rel=1e-9) and p.battery.capacity_wh == pytest.approx(100.0, rel=1e-6)
    rt = fits.rtt(a["rssi"], a["rtt"])
    n2 = cal.network
    assert (n2.rtt.base_s, n2.rtt.knee_dbm, n2.rtt.slope_s_per_db) == pytest.approx(
        (rt["base_s"].value, rt["knee_dbm"].value, rt["slope_s_per_db"].value), rel=1e-9)
    k = min(base.radio.tx_power_dbm + base.radio.antenna_gain_dbi, net.access_point_tx_power_dbm) + base.radio.antenna_gain_dbi
    pl = fits.path_loss(a["dist"], a["rssi"], k, net.path_loss.reference_distance_m)
    assert (n2.path_loss.exponent, n2.path_loss.reference_loss_db, n2.shadowing.sigma_db) == pytest.approx(
        (pl["exponent"].value, pl["reference_loss_db"].value, pl["sigma_db"].value), rel=1e-9)
    assert n2.path_loss.exponent == pytest.approx(3.0, abs=0.2)
    assert n2.topology == net.topology and n2.path_loss.reference_distance_m == net.path_loss.reference_distance_m
    emp = calibrate([tables], "d", base, net, name="e", empirical=True, keep=("power", "platform", "battery", "radio"))
    assert emp.profile.stages["clip_text"].gpu.kind == "empirical"
    assert emp.profile.stages["clip_text"].gpu.samples_s == pytest.approx(list(a["service"]), rel=1e-12)
    assert emp.kept[:4] == [f"{part}: kept from the base profile (--keep)" for part in ("power", "platform", "battery", "radio")]
    assert emp.profile.power == base.power and emp.profile.battery == base.battery and emp.network == net


def test_the_service_fit_refuses_stage_events_it_cannot_use(hand_fit):
    calibrate, base, net = hand_fit

    def refused(edit):  # noqa: ANN001, ANN202
        tables, _ = _recording()
        edit(tables)
        with pytest.raises(ConfigError) as err:
            calibrate([tables], "d", base, net, name="x", keep=("power", "platform", "battery", "radio"))
        return str(err.value)

    def only_starts(t):  # noqa: ANN001, ANN202
        s = t.data["stages"]
        keep = [i for i, e in enumerate(s["event"]) if e == "start"]
        for c in s:
            s[c] = [s[c][i] for i in keep]

    assert refused(only_starts) == ("hand.mcap: no stage events with an end for d on /d/stage_events (needed for the "
                                    "service fits; --keep service keeps the base profile's)")
    assert refused(lambda t: (_stage(t, 500.0, "start", 1, stage="warp", device="d", host="d"),
                              _stage(t, 500.5, "end", 1, stage="warp", device="d", host="d"))) == (
        "/d/stage_events: stage 'warp' is not in the base profile (give a --profile that has it)")
    assert refused(lambda t: (_stage(t, 500.0, "start", 1, stage="yolo", proc="npu", device="d", host="d"),
                              _stage(t, 500.5, "end", 1, stage="yolo", proc="npu", device="d", host="d"))) == (
        "/d/stage_events: processor 'npu' of stage 'yolo' must be gpu or cpu")

    def few(t):  # noqa: ANN001, ANN202 - clip_text's runs cut to 6: no stage has 30
        s = t.data["stages"]
        keep = [i for i, st in enumerate(s["stage"]) if st != "clip_text" or s["frame_id"][i] < 6]
        for c in s:
            s[c] = [s[c][i] for i in keep]

    assert refused(few) == "/d/stage_events: no stage of d has 30 samples (the most: 6)"
    # a stage with too few samples before one with enough (in name order) does not stop the fits
    tables, _ = _recording()
    for k in range(3):
        _stage(tables, 900.0 + k, "start", 200 + k, stage="clip_classify", device="d", host="d")
        _stage(tables, 900.5 + k, "end", 200 + k, stage="clip_classify", device="d", host="d")
    cal = calibrate([tables], "d", base, net, name="x", keep=("power", "platform", "battery", "radio"))
    assert [f.what for f in cal.fits] == ["service clip_text on the gpu"]
    assert cal.kept[4:] == ["service clip_classify on the gpu: 3 samples < 30, kept from the base profile",
                            "service sam_encoder on the cpu: 5 samples < 30, kept from the base profile"]


def test_what_calibrate_keeps_clamps_and_refuses_on_a_recording_made_by_hand(hand_fit):
    import numpy as np

    calibrate, base, net = hand_fit
    only = ("service", "platform", "battery", "radio")

    with pytest.raises(ConfigError) as err:
        calibrate([_recording()[0]], "zz", base, net, name="x")
    assert str(err.value) == "hand.mcap: no records of device 'zz' (it has d; choose one with --device)"
    with pytest.raises(ConfigError) as err:
        calibrate([Tables(source="empty.mcap")], "zz", base, net, name="x")
    assert str(err.value) == "empty.mcap: no records of device 'zz' (it has none; choose one with --device)"

    # a fit that cannot be made names the --keep that avoids it
    tables, _ = _recording()
    tables.data["diagnostics"]["gpu_util"] = [0.0] * 60
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "d", base, net, name="x", keep=("service", "platform", "battery", "radio"))
    assert str(err.value) == ("power gpu: gpu_util never varies (0 in all 60 samples), so the fit cannot separate its "
                              "terms (--keep PART keeps the base profile's; parts: service, power, platform, battery, radio)")

    # rails fitted below 0 or falling with load, and a negative payload, are held at what a profile allows
    tables, a = _recording()
    d = tables.data["diagnostics"]
    u = np.array(d["cpu_util"])
    d["cpu_power_w"] = list(-5.0 + 100.0 * u + 0.01 * np.sin(np.arange(60)))
    d["gpu_power_w"] = list(50.0 - 40.0 * np.array(d["gpu_util"]) + 0.01 * np.cos(np.arange(60)))
    d["compute_power_w"] = list(np.array(d["cpu_power_w"]) + np.array(d["gpu_power_w"]) - 2.0)
    cal = calibrate([tables], "d", base, net, name="x", keep=only)
    pw = cal.profile.power
    assert pw.cpu_idle_w == 0.0 and pw.cpu_peak_w == pytest.approx(95.0, abs=0.1)
    assert pw.gpu_idle_w == pytest.approx(50.0, abs=0.1) and pw.gpu_peak_w == pw.gpu_idle_w and pw.payload_base_w == 0.0

    no_gpu = base.model_copy(update={"compute": base.compute.model_copy(update={"gpu_slots": 0})})
    cal = calibrate([_recording()[0]], "d", no_gpu, net, name="x", keep=only)
    assert [f.what for f in cal.fits] == ["power cpu"] and cal.kept[-1] == "power gpu: the base profile has no GPU"
    assert (cal.profile.power.gpu_idle_w, cal.profile.power.gpu_peak_w) == (base.power.gpu_idle_w, base.power.gpu_peak_w)
    assert cal.profile.power.payload_base_w == pytest.approx(3.0, rel=1e-9)  # the module less both rails

    # no battery messages: the platform and the pack are kept, and said so
    tables, _ = _recording()
    tables.data["battery"] = {c: [] for c in tables.data["battery"]}
    cal = calibrate([tables], "d", base, net, name="x", keep=("service", "power", "radio", "battery"))
    assert cal.kept[-1] == "platform: no battery messages to fit it from, kept from the base profile"
    mains = base.model_copy(update={"battery": base.battery.model_copy(update={"mains_powered": True})})
    cal = calibrate([_recording()[0]], "d", mains, net, name="x", keep=("service", "power", "platform", "radio"))
    assert cal.kept[-1] == "battery: mains-powered in the base profile, nothing to fit" and not cal.fits

    # the radio: a link that is never up, and links to a peer (no access point's position to measure from)
    tables, _ = _recording()
    tables.data["links"]["up"] = [False] * 60
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "d", base, net, name="x", keep=("service", "power", "platform", "battery"))
    assert str(err.value).startswith("/d/diagnostics: the link of d is never up (--keep PART keeps")
    tables, _ = _recording()
    tables.data["links"]["peer"] = ["e"] * 60
    cal = calibrate([tables], "d", base, net, name="x", keep=("service", "power", "platform", "battery"))
    assert [f.what for f in cal.fits] == ["rtt"] and cal.kept[-1] == (
        "path loss: needs links to an access point whose position is on /tf_static; kept from the network settings")
    assert cal.network.path_loss == net.path_loss and cal.network.shadowing == net.shadowing
    tables, _ = _recording()
    tables.data["access_point"] = {"x_m": [], "y_m": []}
    cal = calibrate([tables], "d", base, net, name="x", keep=("service", "power", "platform", "battery"))
    assert [f.what for f in cal.fits] == ["rtt"]


def test_the_radio_fit_takes_each_recording_whose_link_was_up(hand_fit):
    calibrate, base, net = hand_fit
    others = ("service", "power", "platform", "battery")
    down, _ = _recording()
    down.data["links"]["up"] = [False] * 60
    cal = calibrate([down, _recording()[0]], "d", base, net, name="x", keep=others)  # the first's link never up
    assert [f.what for f in cal.fits] == ["rtt", "path loss"] and cal.fits[0].n == 60
    none, _ = _recording()
    none.data["links"] = {c: [] for c in none.data["links"]}
    with pytest.raises(ConfigError) as err:
        calibrate([none], "d", base, net, name="x", keep=others)
    assert str(err.value) == ("hand.mcap: no /d/diagnostics messages for d (needed for the radio fit; --keep radio "
                              "keeps the base profile's)")


def test_the_path_loss_needs_every_recording_to_reach_the_access_point_and_its_odometry(hand_fit):
    calibrate, base, net = hand_fit
    others = ("service", "power", "platform", "battery")
    peer, _ = _recording()
    peer.data["links"]["peer"] = ["e"] * 60
    cal = calibrate([peer, _recording()[0]], "d", base, net, name="x", keep=others)  # one recording to a peer
    assert [f.what for f in cal.fits] == ["rtt"] and cal.kept[-1].startswith("path loss: needs links to an access point")
    blind, _ = _recording()
    blind.data["odom"] = {c: [] for c in blind.data["odom"]}
    for recs in ([blind], [peer, blind]):  # links to the access point but no odometry to measure the distance
        with pytest.raises(ConfigError) as err:
            calibrate(recs, "d", base, net, name="x", keep=others)
        assert str(err.value) == ("hand.mcap: no /d/odom messages for d (needed for the radio fit; --keep radio keeps "
                                  "the base profile's)")


def test_the_power_and_platform_fits_name_the_topics_they_miss_and_a_still_device_keeps_its_motion(hand_fit):
    calibrate, base, net = hand_fit

    def refused(table, keep):  # noqa: ANN001, ANN202
        tables, _ = _recording()
        tables.data[table] = {c: [] for c in tables.data[table]}
        with pytest.raises(ConfigError) as err:
            calibrate([tables], "d", base, net, name="x", keep=keep)
        return str(err.value)

    line = "hand.mcap: no /d/{} messages for d (needed for the {} fit; --keep {} keeps the base profile's)"
    assert refused("diagnostics", ("service", "platform", "battery", "radio")) == line.format("diagnostics", "power", "power")
    assert refused("diagnostics", ("service", "power", "battery", "radio")) == line.format("diagnostics", "platform", "platform")
    assert refused("odom", ("service", "power", "battery", "radio")) == line.format("odom", "platform", "platform")
    # 30 battery samples of a device that never moved: the base is the mean, the motion is kept
    tables, a = _recording(30)
    tables.data["odom"]["speed_mps"] = [0.0] * 30
    cal = calibrate([tables], "d", base, net, name="x", keep=("service", "power", "battery", "radio"))
    assert cal.kept[-1] == "motion_w_per_mps: the device never moved, kept from the base profile"
    assert cal.profile.power.motion_w_per_mps == base.power.motion_w_per_mps
    compute = a["cpu_w"] + a["gpu_w"] + 3.0
    assert cal.profile.power.platform_base_w == pytest.approx(float((a["watts"] - compute).mean()), rel=1e-9)


def test_a_fitted_profile_or_network_that_does_not_validate_is_named_so(hand_fit):
    import numpy as np

    calibrate, base, net = hand_fit
    tables, a = _recording()
    d = tables.data["diagnostics"]
    d["cpu_power_w"] = list(10.0 + 20_000.0 * a["cpu_u"] + np.sin(a["t"] * 1.7))  # a 20 kW rail
    d["compute_power_w"] = list(np.array(d["cpu_power_w"]) + a["gpu_w"] + 3.0)
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "d", base, net, name="x", keep=("service", "platform", "battery", "radio"))
    assert str(err.value).startswith("the profile fitted for d: power.cpu_peak_w: must be <= 10000 (got 200")
    tables, a = _recording()
    tables.data["odom"]["x_m"] = list(62.0 - a["dist"])  # the signal weakens as the device comes closer
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "d", base, net, name="x", keep=("service", "power", "platform", "battery"))
    # one line naming the field, as for the profile (not pydantic's report with its links)
    assert re.fullmatch(r"the fitted network settings are not valid: path_loss\.exponent: must be > 0 \(got -2\.2\d+\)",
                        str(err.value)), str(err.value)


def test_a_callback_profile_kept_by_hand_is_kept_once():
    import cohortsim as cs
    from cohortsim.calibration.fit_profile import calibrate
    from cohortsim.config.loading import load_device

    base = load_device("husky")
    assert base.compute.callbacks
    cal = calibrate([_recording()[0]], "d", base, cs.load_scenario("fault-sprint").network, name="x", keep=PARTS)
    assert cal.kept == [f"{p}: kept from the base profile (--keep)" for p in PARTS] and not cal.fits


def test_the_platform_is_fitted_from_the_recordings_with_battery_messages_and_held_at_zero_not_one(hand_fit):
    import numpy as np

    from cohortsim.calibration import fits

    calibrate, base, net = hand_fit
    others = ("service", "power", "battery", "radio")
    empty, _ = _recording()
    empty.data["battery"] = {c: [] for c in empty.data["battery"]}
    small, a = _recording()  # a platform of 0.5 W + 0.25 W per m/s
    compute = a["cpu_w"] + a["gpu_w"] + 3.0
    platform = 0.5 + 0.25 * a["speed"] + 0.01 * np.cos(a["t"] * 2.3)
    small.data["battery"]["current_a"] = list(-(platform + compute) / 24.0)
    cal = calibrate([empty, small], "d", base, net, name="x", keep=others)  # the first has none
    ref = fits.platform(a["speed"], platform)
    assert [f.what for f in cal.fits] == ["power platform"] and cal.fits[0].n == 60
    pw = cal.profile.power
    assert (pw.platform_base_w, pw.motion_w_per_mps) == pytest.approx(
        (ref["platform_base_w"].value, ref["motion_w_per_mps"].value), rel=1e-9)
    assert pw.platform_base_w == pytest.approx(0.5, abs=0.01) and pw.motion_w_per_mps == pytest.approx(0.25, abs=0.01)
    # fitted below 0 (a platform that seems to give power back): held at 0, and so is a still one's mean
    small.data["battery"]["current_a"] = list(-(-2.0 - 0.5 * a["speed"] + compute) / 24.0)
    pw = calibrate([small], "d", base, net, name="x", keep=others).profile.power
    assert (pw.platform_base_w, pw.motion_w_per_mps) == (0.0, 0.0)
    small.data["odom"]["speed_mps"] = [0.0] * 60
    for watts, held in ((0.4, 0.4), (-0.4, 0.0)):
        small.data["battery"]["current_a"] = list(-(watts + 0.01 * np.cos(a["t"]) + compute) / 24.0)
        cal = calibrate([small], "d", base, net, name="x", keep=others)
        assert cal.kept[-1] == "motion_w_per_mps: the device never moved, kept from the base profile"
        assert cal.profile.power.platform_base_w == pytest.approx(held, abs=0.01)


def test_each_recording_of_the_battery_has_its_own_starting_charge(hand_fit):
    calibrate, base, net = hand_fit
    full, _ = _recording()
    half, a = _recording()
    half.data["battery"]["soc"] = list(a["soc"] - 0.4)  # the same drain from 0.5
    cal = calibrate([full, half], "d", base, net, name="x", keep=("service", "power", "platform", "radio"))
    assert cal.profile.battery.capacity_wh == pytest.approx(100.0, rel=1e-6) and cal.fits[0].n == 120


def test_a_callback_profile_keeps_its_service_times_and_says_why():
    import cohortsim as cs
    from cohortsim.calibration.fit_profile import calibrate
    from cohortsim.config.loading import load_device

    base = load_device("husky")  # stages as ROS 2 callbacks (a single-threaded executor)
    tables, _ = _recording()
    cal = calibrate([tables], "d", base, cs.load_scenario("fault-sprint").network, name="x",
                    keep=("power", "platform", "battery", "radio"))
    assert cal.kept[-1] == ("service: kept from the base profile (husky runs stages as ROS 2 callbacks, and a "
                            "recorded stage time is a whole callback, which this fit does not split into phases)")
    assert not cal.fits and cal.profile.stages == base.stages


def test_an_unknown_device_is_told_every_device_recorded_and_a_missing_battery_topic_its_part(hand_fit):
    calibrate, base, net = hand_fit
    tables, _ = _recording()
    _stage(tables, 0.0, "start", 1, device="e", host="e")
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "zz", base, net, name="x")
    assert str(err.value) == "hand.mcap: no records of device 'zz' (it has d, e; choose one with --device)"
    tables, _ = _recording()
    tables.data["battery"] = {c: [] for c in tables.data["battery"]}
    with pytest.raises(ConfigError) as err:
        calibrate([tables], "d", base, net, name="x", keep=("service", "power", "platform", "radio"))
    assert str(err.value) == ("hand.mcap: no /d/battery messages for d (needed for the battery fit; --keep battery "
                              "keeps the base profile's)")


def test_the_distance_is_measured_from_wherever_the_access_point_stands(hand_fit):
    calibrate, base, net = hand_fit
    others = ("service", "power", "platform", "battery")
    at_origin = calibrate([_recording()[0]], "d", base, net, name="x", keep=others).network.path_loss
    moved, _ = _recording()
    moved.data["access_point"] = {"x_m": [5.0], "y_m": [-3.0]}  # the access point and the path shifted alike
    moved.data["odom"]["x_m"] = [x + 5.0 for x in moved.data["odom"]["x_m"]]
    moved.data["odom"]["y_m"] = [y - 3.0 for y in moved.data["odom"]["y_m"]]
    got = calibrate([moved], "d", base, net, name="x", keep=others).network.path_loss
    assert (got.exponent, got.reference_loss_db) == pytest.approx((at_origin.exponent, at_origin.reference_loss_db),
                                                                  rel=1e-9)
