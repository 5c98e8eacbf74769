"""``cross_check`` check by check: the checks that span fields, each with the whole list of
problems it gives (so a message that is lost, blank or reworded fails), and each limit with a
scenario just inside it (so a limit drawn one step too tight fails too).

They call ``validate_scenario`` on the bundled paper scenario with one change; the command
line's side of the same errors (exit 2, the file named, nothing written) is test_bad_input.py's.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest
import yaml

from cohortsim.config.loading import bundled_scenarios, validate_scenario
from cohortsim.core.errors import ConfigError


def _paper() -> dict[str, Any]:
    # The JSON round trip undoes the YAML aliases: the three hosts share one pipelines list.
    return json.loads(json.dumps(yaml.safe_load(bundled_scenarios()["paper-3robots"].read_text())))


def _problems(change: Callable[[dict[str, Any]], Any]) -> list[str]:
    data = _paper()
    change(data)
    try:
        validate_scenario(data)
    except ConfigError as exc:
        return exc.problems
    return []


def _static_at(x: float, y: float) -> Callable[[dict[str, Any]], None]:
    def change(d: dict[str, Any]) -> None:
        d["fleet"][0].update(position_m=[x, y], mobility={"kind": "static"})
    return change


def _no_host(d: dict[str, Any]) -> None:
    for m in d["fleet"]:
        m.update(role="executor", pipelines=[])
    d["constraints"] = {"pipeline_miss_rate": {"clip": 0.5}}


def _random_waypoint(speed_max: float) -> Callable[[dict[str, Any]], None]:
    def change(d: dict[str, Any]) -> None:
        d["fleet"][2]["mobility"] = {"kind": "random_waypoint", "speed_min_mps": 0.5,
                                     "speed_max_mps": speed_max}
    return change


REFUSED: dict[str, tuple[Callable[[dict[str, Any]], Any], list[str]]] = {
    "a pipeline name used twice on one device": (
        lambda d: d["fleet"][0]["pipelines"][1].update(name="clip"),
        ["fleet.husky.pipelines[1].name: duplicate pipeline 'clip'"]),
    "an unknown stage, with the known ones": (
        lambda d: d["fleet"][0]["pipelines"][1]["stages"].__setitem__(1, "sam_encodr"),
        ["fleet.husky.pipelines.sam.stages[1]: unknown stage 'sam_encodr' (known: clip_text, "
         "clip_vision, clip_classify, sam_detector, sam_encoder, sam_decoder, yolo)"]),
    "an input size for a stage the pipeline does not run": (
        lambda d: d["fleet"][1]["pipelines"][0].update(input_bytes={"sam_decoder": 10}),
        ["fleet.jackal.pipelines.clip.input_bytes.sam_decoder: not a stage of this pipeline"]),
    "a position half a metre past the area's corner": (
        _static_at(60.5, 40.0), ["fleet.husky.position_m: [60.5, 40.0] is outside the area 60.0 x 40.0 m"]),
    "an access point with no position": (
        lambda d: d["network"].pop("access_point_position_m"),
        ["network.access_point_position_m: required when topology is access_point"]),
    "an access point outside the area": (
        lambda d: d["network"].update(access_point_position_m=[30.0, 41.0]),
        ["network.access_point_position_m: [30.0, 41.0] is outside the area"]),
    "random faults on an unknown device ('*' is every device)": (
        lambda d: d.update(faults={"random": [{"device": "ghost", "mtbf_s": 10, "mttr_s": 1},
                                              {"device": "*", "mtbf_s": 10, "mttr_s": 1}]}),
        ["faults.random[0].device: unknown device 'ghost'"]),
    "an energy limit for an unknown device": (
        lambda d: d["constraints"]["energy_w"].update(ghost=3.0),
        ["constraints.energy_w.ghost: unknown device 'ghost'"]),
    "a miss-rate limit for an unknown pipeline, with the scenario's": (
        lambda d: d["constraints"].update(pipeline_miss_rate={"clip": 0.5, "ghost": 0.5}),
        ["constraints.pipeline_miss_rate.ghost: no pipeline named 'ghost' (the scenario's: clip, sam)"]),
    "a success floor for a device that hosts nothing": (
        lambda d: d["constraints"].update(host_miss_rate={"husky": 0.7, "ghost": 0.5}),
        ["constraints.host_miss_rate.ghost: not a host of the fleet (its hosts: husky, jackal, spot)"]),
    "no host at all, so no pipeline either": (
        _no_host, ["constraints.pipeline_miss_rate.clip: no pipeline named 'clip' (the scenario's: none)",
                   "fleet: needs at least one host"]),
    "a waypoint speed over the profile's top speed": (
        lambda d: d["fleet"][2]["mobility"].update(speed_mps=1.7),
        ["fleet.spot.mobility: speed 1.7 m/s exceeds the profile's max_speed_mps 1.6"]),
    "a random-waypoint top speed over the profile's": (
        _random_waypoint(1.7), ["fleet.spot.mobility: speed 1.7 m/s exceeds the profile's max_speed_mps 1.6"]),
    "an executor that runs pipelines": (  # every problem is named, the floor of a non-host too
        lambda d: d["fleet"][1].update(role="executor"),
        ["fleet.jackal.pipelines: an executor-only device runs no pipelines",
         "constraints.host_miss_rate.jackal: not a host of the fleet (its hosts: husky, spot)"]),
    "a host with no pipeline": (
        lambda d: d["fleet"][1].update(pipelines=[]),
        ["fleet.jackal.pipelines: a host needs at least one pipeline"]),
}

ACCEPTED: dict[str, Callable[[dict[str, Any]], Any]] = {
    "an input size for a stage of the pipeline": (
        lambda d: d["fleet"][1]["pipelines"][0].update(input_bytes={"clip_vision": 10})),
    "a position on the area's far corner": _static_at(60.0, 40.0),
    "no access point position in ad-hoc Wi-Fi": (
        lambda d: (d["network"].pop("access_point_position_m"), d["network"].update(topology="ad_hoc"))),
    "a waypoint speed at the profile's top speed": (
        lambda d: d["fleet"][2]["mobility"].update(speed_mps=1.6)),
    "a random-waypoint top speed at the profile's": _random_waypoint(1.6),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_a_cross_field_problem_is_refused_in_its_own_words(case: str) -> None:
    change, expected = REFUSED[case]
    assert _problems(change) == expected


@pytest.mark.parametrize("case", list(ACCEPTED))
def test_a_scenario_on_the_limit_is_accepted(case: str) -> None:
    assert _problems(ACCEPTED[case]) == []


def test_a_scenario_error_names_its_file_and_a_member_is_found_by_id() -> None:
    with pytest.raises(ConfigError) as info:
        validate_scenario(None, source="mine.yaml")
    assert str(info.value) == "mine.yaml: (top level): expected a mapping of scenario fields"
    sc = validate_scenario(_paper())
    assert sc.member("jackal") is sc.fleet[1]
    with pytest.raises(KeyError) as missing:
        sc.member("rover")
    assert missing.value.args == ("rover",)


def test_a_traced_member_with_an_unknown_profile_is_refused_for_the_profile_only(tmp_path) -> None:
    (tmp_path / "walk.csv").write_text("t,x_m,y_m\n0,35,12\n10,36,12\n")
    problems = _problems(lambda d: d["fleet"][2].update(
        profile="robodog", mobility={"kind": "trace", "file": str(tmp_path / "walk.csv")}))
    assert problems == ["fleet.spot.profile: unknown device profile 'robodog' (bundled: husky, jackal, "
                        "linux-laptop, spot, stage/husky, stage/jackal, stage/linux-laptop, stage/spot)"]
