"""The round trip: a run with known parameters, exported, then calibrated from the export. The
fits recover the parameters, and the calibrated profile reproduces the run's success.

Tolerances (the issue's, and ours where it states none): service means within 3 %, path-loss
exponent within 0.1, shadowing sigma within 20 %, idle and peak power within 5 %; battery
capacity and the RTT's base, knee and slope within 1 %; success within 3 points over 3 seeds.
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip("rosbags")
pytest.importorskip("scipy")

import cohortsim as cs  # noqa: E402
from cohortsim.calibration.fit_profile import calibrate  # noqa: E402
from cohortsim.config.loading import load_device, with_changes  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.formats.read import read_recording  # noqa: E402
from tests.clirun import run_cli  # noqa: E402
from tests.recordings.make_data import MCAP, SCENARIO, fresh_tables  # noqa: E402
from tests.recordings.test_export import same_tables  # noqa: E402

SC = cs.load_scenario(SCENARIO)
TRUTH = load_device("stage/jackal")


@pytest.fixture(scope="module")
def recording():
    return read_recording(MCAP)


@pytest.fixture(scope="module")
def fitted(recording):
    return calibrate([recording], "jackal", TRUTH, SC.network, name="jackal-fitted")


def test_the_stored_recording_is_what_the_export_makes_today(recording):
    """tests/data/recording/roundtrip.mcap is a fresh export of the scenario's run (else
    python -m tests.recordings.make_data)."""
    assert same_tables(fresh_tables(), recording) == []


def test_the_fits_recover_the_parameters(fitted):
    by = {f.what: f for f in fitted.fits}
    services = [w for w in by if w.startswith("service")]
    assert len(services) == 6  # every stage Jackal ran on its GPU
    for what in services:
        stage = what.split()[1]
        truth = TRUTH.stages[stage].gpu
        assert by[what]["mean_s"].value == pytest.approx(truth.mean_s, rel=0.03), what
        assert by[what]["cv"].value == pytest.approx(truth.cv, rel=0.15), what
        assert by[what]["mean_s"].covers(truth.mean_s) or by[what].n < 300, what
    p = TRUTH.power
    for proc in ("cpu", "gpu"):
        for kind in ("idle", "peak"):
            key = f"{proc}_{kind}_w"
            assert by[f"power {proc}"][key].value == pytest.approx(getattr(p, key), rel=0.05)
    net = SC.network
    loss = by["path loss"]
    assert abs(loss["exponent"].value - net.path_loss.exponent) < 0.1
    assert loss["exponent"].covers(net.path_loss.exponent)
    assert loss["sigma_db"].value == pytest.approx(net.shadowing.sigma_db, rel=0.2)
    assert loss["reference_loss_db"].value == pytest.approx(net.path_loss.reference_loss_db, abs=1.0)
    assert by["battery"]["capacity_wh"].value == pytest.approx(TRUTH.battery.capacity_wh, rel=0.01)
    for name, truth in (("base_s", net.rtt.base_s), ("knee_dbm", net.rtt.knee_dbm),
                        ("slope_s_per_db", net.rtt.slope_s_per_db)):
        assert by["rtt"][name].value == pytest.approx(truth, rel=0.01), name
    # motion is told from the platform because Jackal pauses; the radio's ~1 W lands in the base
    assert by["power platform"]["motion_w_per_mps"].value == pytest.approx(p.motion_w_per_mps, rel=0.05)
    assert p.platform_base_w < by["power platform"]["platform_base_w"].value < p.platform_base_w + 2.0
    assert fitted.warnings == [] and fitted.kept == []
    assert fitted.profile.name == "jackal-fitted"


def test_a_scenario_with_the_fitted_profile_reproduces_the_success(fitted, tmp_path):
    path = tmp_path / "jackal-fitted.yaml"
    import yaml

    path.write_text(yaml.safe_dump(fitted.profile.model_dump(mode="json")))
    changes = {"fleet.jackal.profile": str(path), "network": fitted.network.model_dump(mode="json")}
    calibrated = with_changes(SC, changes)
    for seed in (0, 1, 2):
        orig = cs.run(SC, "auction", seed=seed).success("jackal")
        again = cs.run(calibrated, "auction", seed=seed).success("jackal")
        assert abs(100 * (again - orig)) < 3.0, (seed, orig, again)


def test_calibrate_writes_the_profile_and_its_report_and_nothing_on_error(tmp_path):
    out = tmp_path / "my-jackal.yaml"
    p = run_cli("calibrate", str(MCAP), "--profile", "stage/jackal", "--device", "jackal", "--scenario", str(SCENARIO),
                "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == (f"fitted 12 models to jackal: wrote {out} and {tmp_path / 'my-jackal.calibration'}/ "
                                "(report.md, calibration.json, network.yaml, figures)")
    prof = load_device(str(out))
    assert prof.name == "my-jackal" and prof.battery.capacity_wh == pytest.approx(270.0, rel=0.01)
    folder = tmp_path / "my-jackal.calibration"
    assert {f.name for f in folder.iterdir()} == {
        ".cohortsim", "report.md", "calibration.json", "network.yaml", "fit-service.png", "fit-power-cpu.png",
        "fit-power-gpu.png", "fit-platform.png", "fit-battery.png", "fit-path-loss.png", "fit-rtt.png"}
    doc = json.loads((folder / "calibration.json").read_text())
    row = next(r for r in doc["fits"] if r["field"] == "network.path_loss.exponent")
    assert row["base"] == 2.7 and row["low"] < row["value"] < row["high"] and row["n"] > 2900
    report = (folder / "report.md").read_text()
    assert "| path loss | `network.path_loss.exponent` | 2.69" in report
    net = cs.with_changes(SC, {"network": __import__("yaml").safe_load((folder / "network.yaml").read_text())["network"]})
    assert net.network.shadowing.sigma_db == pytest.approx(3.0, rel=0.2)
    # two devices recorded and none chosen: refused, and nothing is written
    bad = tmp_path / "bad.yaml"
    p = run_cli("calibrate", str(MCAP), "--profile", "stage/jackal", "--out", str(bad))
    assert p.returncode == 2 and p.stderr.strip() == (
        "error: --device: the recordings hold husky, jackal; say which to fit")
    assert not bad.exists() and not (tmp_path / "bad.calibration").exists()
    p = run_cli("calibrate", str(MCAP), "--profile", "stage/jackal", "--device", "jackal", "--keep", "motors",
                "--out", str(bad))
    assert p.returncode == 2 and "--keep 'motors': must be one of service, power, platform, battery, radio" in p.stderr


@pytest.mark.slow  # 17 s of calibrations: in make test-slow, which CI runs
def test_calibrate_never_replaces_what_it_did_not_write_without_force(tmp_path):
    args = ("calibrate", str(MCAP), "--profile", "stage/jackal", "--device", "jackal", "--scenario", str(SCENARIO))
    important = tmp_path / "important"
    important.mkdir()
    (important / "thesis.tex").write_text("years of work")
    out = tmp_path / "my-jackal.yaml"
    p = run_cli(*args, "--out", str(out), "--report-dir", str(important))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: --report-dir {important} exists, is not empty and was not written by `cohortsim "
        "calibrate`; choose another folder or pass --force to replace it (and everything in it)")
    assert (important / "thesis.tex").read_text() == "years of work" and not out.exists()
    mine = tmp_path / "mine.yaml"
    mine.write_text("name: my own profile\n")
    p = run_cli(*args, "--out", str(mine))
    assert p.returncode == 2 and "--out " + str(mine) + " exists and was not written by" in p.stderr
    assert mine.read_text() == "name: my own profile\n" and not (tmp_path / "mine.calibration").exists()
    p = run_cli(*args, "--out", str(out), "--report-dir", str(important), "--force")
    assert p.returncode == 0 and not (important / "thesis.tex").exists()  # asked for, in so many words
    # what calibrate wrote it replaces: a rerun is an update
    before = (important / "report.md").read_text()
    p = run_cli(*args, "--out", str(out), "--report-dir", str(important))
    assert p.returncode == 0, p.stderr
    assert (important / "report.md").read_text() == before and (important / ".cohortsim").is_file()


def test_what_a_recording_cannot_tell_is_refused_naming_it(recording):
    """Husky sat still beside the access point with an idle GPU most of the time: its link
    never changes distance much, and the calibration says what it cannot fit."""
    husky = load_device("stage/husky")
    with pytest.raises(ConfigError) as err:
        calibrate([recording], "rover", husky, SC.network, name="x")
    assert str(err.value).endswith("no records of device 'rover' (it has husky, jackal; choose one with --device)")
    # Husky never moved: motion is kept, said so; its RSSI spans too little for a knee
    with pytest.raises(ConfigError, match=r"rtt: the RTT does not rise as the RSSI falls \(RSSI -\d+\.\d to -\d+\.\d dBm\): "
                       r"the knee is below every sample; .* \(--keep PART keeps the base profile's"):
        calibrate([recording], "husky", husky, SC.network, name="x")
    cal = calibrate([recording], "husky", husky, SC.network, name="x", keep=("radio",))
    assert "motion_w_per_mps: the device never moved, kept from the base profile" in cal.kept
    assert "radio: kept from the base profile (--keep)" in cal.kept
    assert cal.profile.power.motion_w_per_mps == husky.power.motion_w_per_mps
    few = [k for k in cal.kept if "samples < 30" in k]
    assert few and all(k.startswith("service ") for k in few)


def test_a_run_driven_by_its_own_recorded_odometry_is_the_same_run():
    """Jackal's waypoints replaced by the odometry of its export (a trace at 0.1 s): the same
    success to the last frame and the same energy to 1e-9, so the trace kind moves a robot
    exactly where the recording says it went."""
    traced = with_changes(SC, {"fleet.jackal.mobility": {"kind": "trace", "file": str(MCAP)}})
    assert len(traced.fleet[0].mobility._samples) == 3001
    a, b = cs.run(SC, "auction", seed=0), cs.run(traced, "auction", seed=0)
    assert b.success("jackal") == a.success("jackal")
    assert b.devices["jackal"]["total_energy_wh"] == pytest.approx(a.devices["jackal"]["total_energy_wh"], rel=1e-9)


def test_empirical_service_times_are_the_measured_samples(recording):
    cal = calibrate([recording], "jackal", TRUTH, SC.network, name="j", empirical=True, keep=("radio",))
    from cohortsim.calibration.fit_profile import service_samples

    measured = service_samples(recording, "jackal")
    dist = cal.profile.stages["sam_encoder"].gpu
    assert dist.kind == "empirical" and dist.samples_s == measured[("sam_encoder", "gpu")]
    assert len(dist.samples_s) == next(f.n for f in cal.fits if f.what == "service sam_encoder on the gpu")


def test_a_callback_profile_keeps_its_service_times_and_says_why(recording):
    """A recorded stage time is a whole callback; fitting it as the kernel time of a profile that
    runs stages as callbacks would count the CPU phases twice, so that part is kept (the bundled
    profiles are callback profiles; the round trip's own recording is of the stage model's)."""
    base = load_device("jackal")
    assert base.compute.callbacks
    cal = calibrate([recording], "jackal", base, SC.network, name="j")
    assert not any(f.what.startswith("service") for f in cal.fits)
    assert cal.kept == ["service: kept from the base profile (jackal runs stages as ROS 2 callbacks, and a "
                        "recorded stage time is a whole callback, which this fit does not split into phases)"]
    assert cal.profile.stages == base.stages
