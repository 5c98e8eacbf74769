"""``with_changes`` (what ``--set`` and sweeps use) and device-profile validation: each path step
and each refusal, with its exact message."""

from __future__ import annotations

import pytest
import yaml

from cohortsim.config.loading import (
    load_device,
    load_scenario,
    resolve_profiles,
    resolve_scenario_path,
    validate_device,
    validate_scenario,
    with_changes,
)
from cohortsim.core.errors import ConfigError
from tests.paths import ROOT


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper-3robots")


def test_paths_address_fields_ids_names_and_indices(paper):
    sc = with_changes(paper, {"fleet.jackal.battery.capacity_wh": 50.0,  # created: battery was null
                              "fleet.spot.pipelines.clip.fps": 2.5,
                              "fleet.0.initial_soc": 0.5, "fleet.-1.position_m": [1.0, 2.0],
                              "duration_s": 12.0})
    by_id = {m.id: m for m in sc.fleet}
    assert by_id["jackal"].battery.capacity_wh == 50.0
    assert next(p for p in by_id["spot"].pipelines if p.name == "clip").fps == 2.5
    assert sc.fleet[0].initial_soc == 0.5 and sc.fleet[-1].position_m == [1.0, 2.0]
    assert sc.duration_s == 12.0
    assert paper.duration_s != 12.0 and paper.fleet[0].initial_soc == 1.0  # the original is untouched
    assert sc.base_dir == paper.base_dir
    # a list element set as a whole, by index
    sc = with_changes(paper, {"fleet.husky.position_m.1": 9.0})
    assert sc.fleet[0].position_m[1] == 9.0


@pytest.mark.parametrize("path,value,message", [
    ("nope.x", 1, "nope: unknown key"),  # as validation says it of a last step
    ("netwrk.path_loss.exponent", 4.0, "netwrk: unknown key; did you mean 'network'?"),
    ("fleet.rover.initial_soc", 1, "fleet.rover: no element with id or name 'rover' (known: husky, jackal, spot)"),
    ("fleet.jackall.initial_soc", 1,
     "fleet.jackall: no element with id or name 'jackall' (known: husky, jackal, spot); did you mean 'jackal'?"),
    ("fleet.3.initial_soc", 1, "fleet.3: index out of range"),
    ("fleet.-4.initial_soc", 1, "fleet.-4: index out of range"),
    ("duration_s.x.y", 1, "duration_s.x: cannot descend into a float"),
    ("fleet.husky.position_m.2", 1.0, "fleet.husky.position_m.2: index out of range"),
    # a list of lists has no ids or names to offer
    ("fleet.jackal.mobility.points_m.foo.x", 1, "fleet.jackal.mobility.points_m.foo: no element with id or name 'foo'"),
    ("area.depth_m", 1, "area.depth_m: unknown key; did you mean 'width_m'?"),
    ("fleet.husky.initial_soc", 2, "fleet.husky.initial_soc: must be <= 1 (got 2)"),
])
def test_bad_paths_and_values_are_refused_by_name(paper, path, value, message):
    with pytest.raises(ConfigError) as info:
        with_changes(paper, {path: value})
    assert info.value.problems == [message]


def test_device_profiles_are_validated_with_their_stage_names():
    jackal = yaml.safe_load((ROOT / "devices" / "jackal.yaml").read_text())
    assert validate_device(jackal, source="j.yaml").name == "jackal"
    with pytest.raises(ConfigError) as info:
        validate_device([1], source="j.yaml")
    assert str(info.value) == "j.yaml: (top level): expected a mapping of device fields"
    bad = dict(jackal, stages={**jackal["stages"], "teleport": jackal["stages"]["clip_text"]})
    with pytest.raises(ConfigError) as info:
        validate_device(bad, source="j.yaml")
    assert len(info.value.problems) == 1
    assert info.value.problems[0].startswith("stages.teleport: unknown stage (known: clip_text, clip_vision, ")
    assert info.value.source == "j.yaml"
    broken = dict(jackal, battery={**jackal["battery"], "capacity_wh": -1})
    with pytest.raises(ConfigError) as info:
        validate_device(broken, source="j.yaml")
    assert info.value.problems == ["battery.capacity_wh: must be > 0 (got -1)"]
    assert str(info.value).startswith("j.yaml: ")


def test_an_id_that_looks_like_a_number_is_an_id_and_the_first_index_from_the_end_is_valid(paper):
    data = paper.model_dump(mode="python")
    data["fleet"][1]["id"] = "X0"
    data["faults"] = {"scheduled": [], "random": []}
    data["constraints"] = {}
    sc = with_changes(validate_scenario(data, base_dir=paper.base_dir), {
        "fleet.X0.initial_soc": 0.25, "fleet.-3.initial_soc": 0.75})
    assert [m.initial_soc for m in sc.fleet] == [0.75, 0.25, 1.0]


def test_battery_overrides_apply_over_the_profile_and_keep_its_other_fields():
    sc = load_scenario("jackal-battery-dies")
    profiles = resolve_profiles(sc, sc.base_dir)
    own = load_device("jackal", sc.base_dir).battery
    assert profiles["jackal"].battery.capacity_wh == 25.0 != own.capacity_wh
    assert profiles["jackal"].battery.model_dump(exclude={"capacity_wh"}) == own.model_dump(
        exclude={"capacity_wh"})
    assert profiles["husky"] == load_device("husky", sc.base_dir)


def test_a_yml_path_is_a_file_and_an_unknown_name_lists_the_bundled(tmp_path):
    with pytest.raises(ConfigError) as info:
        resolve_scenario_path(tmp_path / "absent.yml")
    assert info.value.problems == [f"file not found: {tmp_path / 'absent.yml'}"]
    with pytest.raises(ConfigError) as info:
        resolve_scenario_path("paper-5robots")
    (line,) = info.value.problems
    assert line.startswith("unknown scenario 'paper-5robots': not a file and not bundled (bundled: ")
    assert "(bundled: paper-3robots, paper-3robots-stage, paper-4devices, " in line
    assert line.endswith(", spot-out-of-range, spot-patrol-trace); did you mean 'paper-3robots'?")


def test_bundled_data_is_read_from_the_wheel_when_installed_else_from_the_checkout(tmp_path, monkeypatch):
    from importlib import resources

    from cohortsim.config import loading

    assert loading.data_dir("devices") == ROOT / "devices"
    (tmp_path / "_data" / "devices").mkdir(parents=True)
    monkeypatch.setattr(resources, "files", lambda pkg: tmp_path if pkg == "cohortsim" else None)
    assert loading.data_dir("devices") == tmp_path / "_data" / "devices"
    assert loading.data_dir("scenarios") == ROOT / "scenarios"  # not in this wheel: the checkout's


@pytest.mark.parametrize("word", ["true", "false", "yes", "no", "on", "off", "True", "OFF"])
def test_a_flag_value_taken_for_the_scenario_says_flags_take_none(word):
    with pytest.raises(ConfigError) as info:
        resolve_scenario_path(word)
    assert info.value.problems == [f"unknown scenario {word!r}: flags such as --json take no value "
                                   f"(write --json, not --json {word})"]


def test_an_unknown_scenario_far_from_any_name_gets_no_hint():
    with pytest.raises(ConfigError) as info:
        resolve_scenario_path("zzzzzz")
    assert info.value.problems[0].endswith(", spot-out-of-range, spot-patrol-trace)")
