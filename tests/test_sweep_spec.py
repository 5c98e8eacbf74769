"""A sweep file, read and expanded: random integer and float draws, the seed list, a base
given as a file beside the sweep, the plugins rule, and each refusal naming the sweep file."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from cohortsim.core.errors import ConfigError
from cohortsim.experiments.sweep.spec import SweepSpec, load_sweep, parameter_values, points
from tests.paths import ROOT


def _spec(**over) -> SweepSpec:
    data = {"name": "s", "base": "fault-sprint", "schedulers": ["local"], "seeds": 2,
            "parameters": [{"path": "network.path_loss.exponent", "values": [3.0, 3.5]}]}
    return SweepSpec.model_validate(data | over)


def test_integer_draws_cover_both_ends_of_their_range_from_the_sweep_seed():
    spec = _spec(seed=4, parameters=[
        {"path": "fleet.husky.pipelines.clip.fps", "random": {"low": 1, "high": 2, "count": 40, "integer": True}},
        {"path": "network.path_loss.exponent", "random": {"low": 2.5, "high": 3.5, "count": 3, "decimals": 2}}])
    ints, floats = parameter_values(spec)
    assert set(ints) == {1, 2} and all(type(v) is int for v in ints)  # high is included, nothing above
    assert ints == [int(v) for v in np.random.default_rng([4, 0]).integers(1, 3, size=40)]
    assert floats == [round(float(v), 2) for v in np.random.default_rng([4, 1]).uniform(2.5, 3.5, size=3)]
    assert all(2.5 <= v <= 3.5 for v in floats)
    assert parameter_values(spec) == [ints, floats]  # the same seed, the same draws
    assert len(points(spec)) == 40 * 3 and points(spec)[1] == {
        "fleet.husky.pipelines.clip.fps": ints[0], "network.path_loss.exponent": floats[1]}


def test_seeds_are_a_count_or_a_list():
    assert _spec(seeds=3).seed_list() == [0, 1, 2]
    assert _spec(seeds=[7, 5]).seed_list() == [7, 5]


def _write(tmp_path: Path, data: object, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_sweep_file_that_is_not_a_mapping_or_has_a_bad_field_is_refused_naming_the_file(tmp_path):
    path = _write(tmp_path, ["not", "a", "mapping"])
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    assert info.value.problems == ["(top level): expected a mapping of sweep fields"]
    assert info.value.source == str(path)
    bad = _write(tmp_path, {"name": "s", "base": "fault-sprint", "schedulers": ["local"], "seeds": 2,
                            "parameters": []}, "bad.yaml")
    with pytest.raises(ConfigError) as info:
        load_sweep(bad)
    assert info.value.source == str(bad)
    assert info.value.problems == ["parameters: must have at least 1 item (got [])"]


def test_a_base_file_beside_the_sweep_is_read_and_a_plugin_is_refused_unless_allowed(tmp_path):
    shutil.copy(ROOT / "scenarios" / "stress" / "fault-sprint.yaml", tmp_path / "mine.yml")
    data = {"name": "s", "base": "mine.yml", "schedulers": ["local", "plug:Sched"], "seeds": 1,
            "duration_s": 7.0, "parameters": [{"path": "network.path_loss.exponent", "values": [3.0]}]}
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    assert info.value.source == str(path)
    assert info.value.problems == ["schedulers[1]: 'plug:Sched' is a plugin (module:Class) named in a file; "
                                   "cohortsim imports it, and so runs its code, only with --allow-plugins"]
    spec, sc, resolved = load_sweep(path, plugins="form")  # validate checks the form only
    assert sc.duration_s == 7.0 and sc.name == "fault-sprint" and spec.schedulers[1] == "plug:Sched"
    assert [pt for pt, _ in resolved] == [{"network.path_loss.exponent": 3.0}]
    with pytest.raises(ConfigError) as info:
        load_sweep(path, plugins="import")  # asked: imported, and there is no such module
    assert info.value.problems[0].startswith("schedulers[1]: ") and "plug" in info.value.problems[0]


def test_an_unknown_key_gets_the_closest_fields_name_and_a_yaml_base_beside_the_sweep_is_read(tmp_path):
    data = {"name": "s", "base": "fault-sprint", "schedulers": ["local"], "seeds": 1,
            "paramters": [{"path": "network.path_loss.exponent", "values": [3.0]}]}
    with pytest.raises(ConfigError) as info:
        load_sweep(_write(tmp_path, data))
    assert info.value.problems == ["parameters: required field is missing",
                                   "paramters: unknown key; did you mean 'parameters'?"]
    bad_value = {**data, "parameters": [{"path": "network.path_loss.exponent", "values": []}]}
    bad_value.pop("paramters")
    with pytest.raises(ConfigError) as info:
        load_sweep(_write(tmp_path, bad_value))
    assert info.value.problems == ["parameters[0].values: must have at least 1 item (got [])"]
    shutil.copy(ROOT / "scenarios" / "stress" / "fault-sprint.yaml", tmp_path / "mine.yaml")
    (tmp_path / "elsewhere").mkdir()
    spec, sc, _ = load_sweep(_write(tmp_path / "elsewhere", {**bad_value, "base": "../mine.yaml",
                                                             "parameters": data["paramters"]}))
    assert sc.name == "fault-sprint" and spec.base == "../mine.yaml"


def test_a_bad_point_is_named_by_every_parameters_value(tmp_path):
    data = {"name": "s", "base": "fault-sprint", "schedulers": ["local"], "seeds": 1,
            "parameters": [{"path": "network.path_loss.exponent", "values": [3.0]},
                           {"path": "fleet.jackal.battery.capacity_wh", "values": [-5.0]}]}
    with pytest.raises(ConfigError) as info:
        load_sweep(_write(tmp_path, data))
    assert info.value.problems[0].startswith(
        "parameters (network.path_loss.exponent=3.0, fleet.jackal.battery.capacity_wh=-5.0): "
        "fleet.jackal.battery.capacity_wh: must be > 0")
