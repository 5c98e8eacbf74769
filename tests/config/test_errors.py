"""The exact one-line message for each kind of bad scenario input: the path in YAML terms, the
rule broken, and the value given when it is short enough to show."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from typing import Any

import pytest
import yaml

from cohortsim.config.loading import bundled_scenarios, load_scenario, validate_scenario
from cohortsim.core.errors import ConfigError, format_loc, join_key, one_line

BASE: dict[str, Any] = json.loads(json.dumps(yaml.safe_load(bundled_scenarios()["paper-3robots"].read_text())))

Edit = Callable[[dict[str, Any]], object]


def _phy(**kw: Any) -> Edit:
    return lambda d: d["network"].setdefault("phy", {}).update(kw)


def _first(**kw: Any) -> Edit:
    return lambda d: d["fleet"][0].update(kw)


def _pipeline(**kw: Any) -> Edit:
    return lambda d: d["fleet"][0]["pipelines"][0].update(kw)


CASES: dict[str, tuple[Edit, list[str]]] = {
    "missing": (lambda d: d["fleet"][0].pop("role"), ["fleet.husky.role: required field is missing"]),
    "missing at the top": (lambda d: d.pop("fleet"), ["fleet: required field is missing"]),
    "unknown key": (lambda d: d["area"].update(depth_m=3), ["area.depth_m: unknown key; did you mean 'width_m'?"]),
    "odd key": (lambda d: d["area"].update({"my key": 3}), ["area['my key']: unknown key"]),
    "line break in a key": (lambda d: d["area"].update({"a\nb": 1}), ["area['a\\nb']: unknown key"]),
    "gt": (lambda d: d["area"].update(width_m=0), ["area.width_m: must be > 0 (got 0)"]),
    "gt, a float": (lambda d: d["area"].update(width_m=-2.5), ["area.width_m: must be > 0 (got -2.5)"]),
    "ge": (lambda d: d["network"].update(link_refresh_s=-1), ["network.link_refresh_s: must be >= 0 (got -1)"]),
    "le": (_first(initial_soc=1.5), ["fleet.husky.initial_soc: must be <= 1 (got 1.5)"]),
    "lt": (_first(battery={"cutoff_soc": 1}), ["fleet.husky.battery.cutoff_soc: must be < 1 (got 1)"]),
    "le, an integer": (_phy(spatial_streams=5), ["network.phy.spatial_streams: must be <= 4 (got 5)"]),
    "too short": (_first(position_m=[1.0]), ["fleet.husky.position_m: must have at least 2 items (got [1.0])"]),
    "too long": (_first(position_m=[1.0, 2.0, 3.0]),
                 ["fleet.husky.position_m: must have at most 2 items (got [1.0, 2.0, 3.0])"]),
    "one item": (_pipeline(stages=[]), ["fleet.husky.pipelines.clip.stages: must have at least 1 item (got [])"]),
    "empty string": (_first(profile=""), ["fleet.husky.profile: must not be empty (got '')"]),
    "pattern": (_first(id="a b"), ["fleet[0].id: must match the pattern '^[A-Za-z0-9_][A-Za-z0-9_-]*$' (got 'a b')"]),
    "literal": (_first(role="boss"), ["fleet.husky.role: must be 'host' or 'executor' (got 'boss')"]),
    "integer literal": (_phy(channel_width_mhz=30), ["network.phy.channel_width_mhz: must be 20, 40 or 80 (got 30)"]),
    "number": (lambda d: d["area"].update(width_m="wide"), ["area.width_m: must be a number (got 'wide')"]),
    "number, a list": (lambda d: d["area"].update(width_m=[1]), ["area.width_m: must be a number (got [1])"]),
    "a long value is not shown": (lambda d: d["area"].update(width_m="x" * 60), ["area.width_m: must be a number"]),
    "integer": (lambda d: d["network"].update(channels="two"), ["network.channels: must be an integer (got 'two')"]),
    "integer, a fraction": (lambda d: d["network"].update(channels=1.5), ["network.channels: must be an integer (got 1.5)"]),
    "bool": (_first(mobility={"kind": "waypoints", "points_m": [[1, 1]], "speed_mps": 1, "loop": "maybe"}),
             ["fleet.husky.mobility.loop: must be true or false (got 'maybe')"]),
    "string": (_first(profile=5), ["fleet.husky.profile: must be a string (got 5)"]),
    "list": (_first(pipelines="clip"), ["fleet.husky.pipelines: must be a list (got 'clip')"]),
    "mapping": (_pipeline(input_bytes=[1]), ["fleet.husky.pipelines.clip.input_bytes: must be a mapping (got [1])"]),
    "model": (lambda d: d.update(area=5), ["area: must be a mapping (got 5)"]),
    "unknown union tag": (_first(mobility={"kind": "teleport"}),
                          ["fleet.husky.mobility.kind: unknown kind 'teleport' (expected one of 'static', "
                           "'waypoints', 'random_waypoint', 'trace')"]),
    "missing union tag": (_first(mobility={"speed_mps": 1}), ["fleet.husky.mobility.kind: required field is missing"]),
    "inside a union member": (_first(mobility={"kind": "waypoints", "points_m": [], "speed_mps": 1}),
                              ["fleet.husky.mobility.points_m: must have at least 1 item (got [])"]),
    "a key that is not a string": (_pipeline(input_bytes={5: 3}),
                                   ["fleet.husky.pipelines.clip.input_bytes.5: key must be a string (got 5)"]),
    "a mapping's value": (_pipeline(input_bytes={"clip_text": "big"}),
                          ["fleet.husky.pipelines.clip.input_bytes.clip_text: must be an integer (got 'big')"]),
    "a model check": (_first(mobility={"kind": "random_waypoint", "speed_min_mps": 2, "speed_max_mps": 1}),
                      ["fleet.husky.mobility: speed_max_mps must be >= speed_min_mps"]),
    "two problems": (lambda d: (d["area"].update(width_m=0), d["fleet"][1].pop("id")),
                     ["area.width_m: must be > 0 (got 0)", "fleet[1].id: required field is missing"]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_each_kind_of_problem_has_its_exact_message(name):
    edit, expected = CASES[name]
    data = copy.deepcopy(BASE)
    edit(data)
    with pytest.raises(ConfigError) as info:
        validate_scenario(data)
    assert info.value.problems == expected


def test_the_source_prefixes_every_line_and_line_breaks_are_escaped():
    err = ConfigError(["a.b: bad", "c: worse\nstill"], source="my\nfile.yaml")
    assert err.problems == ["a.b: bad", "c: worse\\nstill"]
    assert str(err) == "my\\nfile.yaml: a.b: bad\nmy\\nfile.yaml: c: worse\\nstill"
    assert str(ConfigError(["x: y"])) == "x: y"
    assert one_line("a\rb\u2028c") == "a\\rb\\u2028c"
    with pytest.raises(ConfigError, match="^\\(top level\\): expected a mapping of scenario fields$"):
        validate_scenario([1, 2])


def test_paths_follow_the_data():
    assert format_loc(()) == "(top level)"
    assert format_loc(("fleet", 2, "battery", "capacity_wh")) == "fleet[2].battery.capacity_wh"  # without the data: indices
    data = {"fleet": [{"mobility": {"kind": "waypoints", "points_m": []}}]}
    # the union tag pydantic puts in the location is dropped where it is the mapping's kind
    assert format_loc(("fleet", 0, "mobility", "waypoints", "points_m"), data) == "fleet[0].mobility.points_m"
    # a member with a unique plain id is named by it, as --set names it; else by its index
    ids = {"fleet": [{"id": "a"}, {"id": "b"}, {"id": "b"}, {"id": "7"}, {"name": "p q"}, {"name": "cam"}]}
    assert [format_loc(("fleet", i, "x"), ids) for i in range(6)] == [
        "fleet.a.x", "fleet[1].x", "fleet[2].x", "fleet[3].x", "fleet[4].x", "fleet.cam.x"]
    assert format_loc((0, "x"), [{"id": "a"}]) == "a.x"
    # a key literally named like a tag is kept when the data says it is a key
    keyed = {"waypoints": {"x": 1}}
    assert format_loc(("waypoints", "x"), keyed) == "waypoints.x"
    # an integer key of a mapping is a key, not an index; past the data, ints are indices
    assert format_loc(("m", 3), {"m": {3: "v"}}) == "m.3"
    assert format_loc(("m", 3, "k"), {"m": []}) == "m[3].k"
    assert format_loc(("a", "[key]", "b")) == "a.b"
    assert format_loc(("a", "function-after", "b")) == "a.b"
    assert format_loc(("odd key", 1)) == "['odd key'][1]"
    assert join_key("", "a") == "a" and join_key("a", "b") == "a.b" and join_key("a", "b c") == "a['b c']"


YAML_CASES = {
    "a tab": ("a:\n\tb: 1\n", "line 2, column 1: malformed YAML (found character '\\t' that cannot start any token)"),
    "an unclosed bracket": ("a: [1, 2\nb: 3\n",
                            "line 2, column 2: malformed YAML (expected ',' or ']', but got ':'; while parsing "
                            "a flow sequence at line 1, column 4)"),
    "a bad indent": ("a: 1\n b: 2\n", "line 2, column 3: malformed YAML (mapping values are not allowed here)"),
}


@pytest.mark.parametrize("name", list(YAML_CASES))
def test_malformed_yaml_names_its_line_column_and_context(tmp_path, name):
    text, expected = YAML_CASES[name]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.problems == [expected]
    assert str(info.value) == f"{path}: {expected}"


def test_paths_through_tags_indices_and_wrappers_with_the_data():
    # a tag first of all: the data's own kind
    assert format_loc(("waypoints", "points_m"), {"kind": "waypoints"}) == "points_m"
    # a tag right after a list index is skipped too
    assert format_loc(("l", 0, "waypoints", "x"), {"l": [{"kind": "waypoints", "x": 1}]}) == "l[0].x"
    # once a tag is skipped, the same word next is a real key
    assert format_loc(("m", "waypoints", "waypoints"), {"m": {"kind": "waypoints", "waypoints": 5}}) == "m.waypoints"
    # a wrapper marker is dropped unless the mapping really has such a key
    assert format_loc(("a", "function-after", "w"), {"a": {"w": 1}}) == "a.w"
    assert format_loc(("a", "function-after"), {"a": {"function-after": 1}}) == "a.function-after"
    # past the data: an unknown key, then an index, is rendered without resolving
    assert format_loc(("a", "zz", 0), {"a": {"b": [1]}}) == "a.zz[0]"
    assert format_loc(("l", 1), {"l": [5]}) == "l[1]"  # one past the end is not an element


def test_a_long_unknown_tag_is_cut_and_a_short_missing_parent_is_not_shown():
    data = copy.deepcopy(BASE)
    data["fleet"][0]["mobility"] = {"kind": "teleport" * 8}
    with pytest.raises(ConfigError) as info:
        validate_scenario(data)
    assert info.value.problems == [
        "fleet.husky.mobility.kind: unknown kind 'teleportteleportteleportteleporttele... (expected "
        "one of 'static', 'waypoints', 'random_waypoint', 'trace')"]
    data = copy.deepcopy(BASE)
    data["area"] = {"width_m": 5}
    with pytest.raises(ConfigError) as info:
        validate_scenario(data)
    assert info.value.problems == ["area.height_m: required field is missing"]


def test_files_that_cannot_be_read_are_refused_in_one_line(tmp_path):
    from cohortsim.config.loading import read_yaml

    def problem(path):
        with pytest.raises(ConfigError) as info:
            read_yaml(path)
        return str(info.value)

    assert problem(tmp_path / "absent.yaml") == f"file not found: {tmp_path / 'absent.yaml'}"
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: caf\xe9\n")
    assert problem(latin) == f"cannot read {latin}: not UTF-8 text"
    assert problem(tmp_path) == f"cannot read {tmp_path}: Is a directory"
    deep = tmp_path / "deep.yaml"
    deep.write_text("[" * 20_000 + "]" * 20_000)
    assert problem(deep) == f"{deep}: (top level): malformed YAML (nested too deeply)"
    fine = tmp_path / "fine.yaml"
    fine.write_text("a: [1, 2]\nb: héllo\n", encoding="utf-8")
    assert read_yaml(fine) == {"a": [1, 2], "b": "héllo"}


def test_a_yaml_error_without_a_position_is_at_the_top_level():
    from cohortsim.config.loading import _yaml_problem

    assert _yaml_problem(yaml.YAMLError("boom")) == "(top level): malformed YAML (boom)"
    assert _yaml_problem(yaml.YAMLError()) == "(top level): malformed YAML (unreadable)"


def test_an_unknown_key_gets_the_closest_field_of_its_own_level():
    def problems(change: Callable[[dict], None]) -> list[str]:
        data = copy.deepcopy(BASE)
        change(data)
        with pytest.raises(ConfigError) as info:
            validate_scenario(data)
        return info.value.problems

    assert problems(lambda d: d.update(duraton_s=5)) == ["duraton_s: unknown key; did you mean 'duration_s'?"]
    assert problems(lambda d: d["fleet"][1].update(mobility={"kind": "waypoints", "points_m": [[1, 1]],
                                                             "sped_mps": 1.0, "speed_mps": 1.0})) == [
        "fleet.jackal.mobility.sped_mps: unknown key; did you mean 'speed_mps'?"]
    # the fields of the level, not of the whole schema: 'seed' is a top-level field only
    assert problems(lambda d: d["area"].update(seed=1)) == ["area.seed: unknown key"]
    assert problems(lambda d: d["fleet"][0]["pipelines"][0].update(fpss=2)) == [
        "fleet.husky.pipelines.clip.fpss: unknown key; did you mean 'fps'?"]


def test_a_config_error_sent_from_a_worker_process_arrives_whole():
    """Pickled (as a process pool or a vector env's worker sends it), it keeps its problems
    and source; the default pickling passed the joined message back as the problem list."""
    import pickle

    err = ConfigError(["fleet[0].profile: no such device", "duration_s: must be > 0"], source="my.yaml")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is ConfigError
    assert (back.problems, back.source, str(back)) == (err.problems, "my.yaml", str(err))
