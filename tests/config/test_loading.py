"""Finding and reading device profiles and scenarios: bundled names, ``.yaml``/``.yml`` paths
relative to the scenario or the current folder, the profile cache (one object per file
version), and names the file system cannot hold."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from cohortsim.config import loading
from cohortsim.config.loading import load_device, read_yaml, resolve_scenario_path
from cohortsim.core.errors import ConfigError
from tests.paths import ROOT


def test_an_unknown_profile_lists_every_bundled_one() -> None:
    with pytest.raises(ConfigError) as info:
        load_device("roomba")
    assert info.value.problems == ["unknown device profile 'roomba' (bundled: husky, jackal, linux-laptop, spot, "
                                                    "stage/husky, stage/jackal, stage/linux-laptop, stage/spot)"]


def test_a_relative_path_is_read_against_the_scenario_folder_else_the_current_one(tmp_path, monkeypatch) -> None:
    (tmp_path / "mine").mkdir()
    shutil.copy(ROOT / "devices" / "jackal.yaml", tmp_path / "mine" / "bot.yml")  # .yml is a file too
    monkeypatch.chdir(tmp_path)
    from_cwd = load_device("mine/bot.yml")
    assert from_cwd.name == load_device("jackal").name
    assert load_device("bot.yml", base_dir=tmp_path / "mine") is from_cwd  # the same file, read once


def test_a_profile_file_is_read_once_per_version(tmp_path) -> None:
    path = tmp_path / "bot.yaml"
    text = (ROOT / "devices" / "jackal.yaml").read_text()
    path.write_text(text)
    first = load_device(str(path))
    assert load_device(str(path)) is first
    path.write_text(text.replace("capacity_wh: 270", "capacity_wh: 271", 1))  # one byte longer
    second = load_device(str(path))
    assert (first.battery.capacity_wh, second.battery.capacity_wh) == (270.0, 271.0)
    assert load_device(str(path)) is second


def test_two_files_of_the_same_size_and_time_are_two_profiles(tmp_path) -> None:
    """The cache tells files apart by their path too, not by their size and time alone."""
    text = (ROOT / "devices" / "jackal.yaml").read_text()
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(text.replace("capacity_wh: 270", "capacity_wh: 280", 1))
    b.write_text(text.replace("capacity_wh: 270", "capacity_wh: 290", 1))
    stamp = a.stat().st_mtime_ns
    os.utime(b, ns=(stamp, stamp))
    loading._PROFILES.clear()
    assert (load_device(str(a)).battery.capacity_wh, load_device(str(b)).battery.capacity_wh) == (280.0, 290.0)


def test_a_name_the_file_system_cannot_hold_is_an_unknown_scenario_or_an_unreadable_file() -> None:
    with pytest.raises(ConfigError) as info:
        resolve_scenario_path("a\0b")
    (line,) = info.value.problems
    assert line.startswith("unknown scenario 'a\\x00b': not a file and not bundled (bundled: paper-3robots, ")
    with pytest.raises(ConfigError) as info:  # too long for the file system to look up
        resolve_scenario_path("x" * 5000)
    assert info.value.problems[0].startswith("unknown scenario 'xxxxx") and "not a file and not bundled" in info.value.problems[0]
    with pytest.raises(ConfigError) as info:
        read_yaml(Path("a\0b.yaml"))
    assert info.value.problems == ["cannot read a\x00b.yaml: ValueError"]


def test_a_device_profile_with_a_misspelt_key_gets_the_closest_field(tmp_path) -> None:
    import yaml

    data = yaml.safe_load((ROOT / "devices" / "jackal.yaml").read_text())
    data["compute"]["gpu_slot"] = data["compute"].pop("gpu_slots")
    with pytest.raises(ConfigError) as info:
        loading.validate_device(data, source="bot.yaml")
    assert info.value.problems == ["compute.gpu_slots: required field is missing",
                                   "compute.gpu_slot: unknown key; did you mean 'gpu_slots'?"]
