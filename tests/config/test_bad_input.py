"""Bad input through the real command line: exit 2, one ``error:`` line per problem naming its
YAML path, no traceback, and nothing written under ``--out``."""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.clirun import Result, run_cli
from tests.paths import ROOT

BUNDLED = ROOT / "scenarios" / "paper" / "paper-3robots.yaml"
JACKAL = ROOT / "devices" / "jackal.yaml"

# ``python -m cohortsim`` needs cohortsim/__main__.py; the CLI package always has one.
MODULE = "cohortsim" if importlib.util.find_spec("cohortsim.__main__") else "cohortsim.cli"


def cli(*args: str | Path, cwd: Path = ROOT) -> Result:
    """The command line in-process (tests/clirun.py): same entry point, no start-up cost."""
    return run_cli(*args, cwd=cwd)


def assert_bad(res: Result, *needles: str, located: bool = True) -> list[str]:
    """Exit 2, no traceback, every stderr line an ``error:`` line, each needle on one line.

    ``located``: each line also reads ``error: <where>: <what>`` (YAML problems name a path).
    """
    shown = f"rc={res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    assert res.returncode == 2, shown
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout, shown
    lines = res.stderr.rstrip("\n").splitlines()
    assert lines, shown
    for line in lines:
        assert line.startswith("error: "), shown
        assert not located or ": " in line[len("error: "):], shown
    assert res.stdout == "", shown
    for needle in needles:
        assert any(needle in line for line in lines), f"{needle!r} not on any line\n{shown}"
    return lines


def paper() -> dict[str, Any]:
    """The bundled scenario as plain data; the JSON round trip undoes YAML aliases (the three
    hosts share one ``pipelines`` list in the file), so a mutation hits one device only."""
    return json.loads(json.dumps(yaml.safe_load(BUNDLED.read_text())))


def write(tmp_path: Path, data: Any, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _set(*path: str | int, value: Any) -> Callable[[dict], None]:
    def mutate(d: dict) -> None:
        node: Any = d
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value
    return mutate


def _add_fault(d: dict) -> None:
    d["faults"] = {"scheduled": [{"at_s": 10.0, "kind": "fail", "device": "ghost"}]}


SCENARIO_CASES: dict[str, tuple[Callable[[dict], None], list[str]]] = {
    "unknown top-level key": (_set("bogus", value=1), [": bogus: unknown key"]),
    "unknown nested key": (_set("fleet", 1, "mobility", "sped", value=1.0),
                           ["fleet.jackal.mobility.sped: unknown key"]),
    "wrong type": (_set("fleet", 0, "pipelines", 0, "fps", value="fast"),
                   ["fleet.husky.pipelines.clip.fps: must be a number (got 'fast')"]),
    "zero fps": (_set("fleet", 0, "pipelines", 0, "fps", value=0),
                 ["fleet.husky.pipelines.clip.fps: must be > 0"]),
    "negative fps": (_set("fleet", 0, "pipelines", 0, "fps", value=-4.0),
                     ["fleet.husky.pipelines.clip.fps: must be > 0 (got -4.0)"]),
    "unknown device profile": (_set("fleet", 1, "profile", value="roomba"),
                               ["fleet.jackal.profile: unknown device profile 'roomba'", "bundled: husky"]),
    "unknown stage": (_set("fleet", 0, "pipelines", 1, "stages", 1, value="sam_encodr"),
                      ["fleet.husky.pipelines.sam.stages[1]: unknown stage 'sam_encodr'"]),
    "empty fleet": (_set("fleet", value=[]), ["fleet: must have at least 1 item"]),
    "duplicate device id": (_set("fleet", 2, "id", value="husky"),
                            ["fleet[2].id: duplicate device id 'husky'"]),
    "fault names an unknown device": (_add_fault, ["faults.scheduled[0].device: unknown device 'ghost'"]),
    "waypoint outside the area": (_set("fleet", 1, "mobility", "points_m", 1, value=[100.0, 20.0]),
                                  ["fleet.jackal.mobility.points_m[1]: waypoint [100.0, 20.0] is outside the area"]),
    "zero battery capacity": (_set("fleet", 2, "battery", value={"capacity_wh": 0}),
                              ["fleet.spot.battery.capacity_wh: must be > 0"]),
    "unknown mobility kind": (_set("fleet", 0, "mobility", "kind", value="teleport"),
                              ["fleet.husky.mobility.kind: unknown kind 'teleport'"]),
    "infinite duration": (_set("duration_s", value=float("inf")), [": duration_s: must be a finite number"]),
    "string for a number": (_set("seed", value="3"), [": seed: must be an integer (got '3')"]),
}


@pytest.mark.parametrize("case", list(SCENARIO_CASES))
def test_bad_scenario_validate(tmp_path: Path, case: str) -> None:
    mutate, needles = SCENARIO_CASES[case]
    data = paper()
    mutate(data)
    path = write(tmp_path, data)
    lines = assert_bad(cli("validate", path), *needles)
    assert all(str(path) in line for line in lines)  # every line names the file


@pytest.mark.parametrize("case", ["wrong type", "zero fps", "unknown stage", "empty fleet",
                                  "fault names an unknown device", "zero battery capacity"])
def test_bad_scenario_run_writes_nothing(tmp_path: Path, case: str) -> None:
    mutate, needles = SCENARIO_CASES[case]
    data = paper()
    mutate(data)
    path = write(tmp_path, data)
    before = sorted(tmp_path.iterdir())
    out = tmp_path / "out"
    assert_bad(cli("run", path, "--duration", "1", "--out", out), *needles)
    assert not out.exists()
    assert sorted(tmp_path.iterdir()) == before  # no temporary folder left beside it


def test_one_line_per_problem(tmp_path: Path) -> None:
    data = paper()
    for m in data["fleet"]:
        m["battery"] = {"capacity_wh": -1}
    data["fleet"][0]["pipelines"][0]["fps"] = 0
    lines = assert_bad(cli("validate", write(tmp_path, data)),
                       "fleet.husky.battery.capacity_wh: must be > 0",
                       "fleet.jackal.battery.capacity_wh: must be > 0",
                       "fleet.spot.battery.capacity_wh: must be > 0",
                       "fleet.husky.pipelines.clip.fps: must be > 0")
    assert len(lines) == 4


def test_malformed_yaml(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nfleet: [husky, jackal\nduration_s: 10\n")
    for args in (("validate", path), ("run", path, "--duration", "1", "--out", tmp_path / "out")):
        lines = assert_bad(cli(*args), "malformed YAML", "line 2, column 8")
        assert len(lines) == 1 and str(path) in lines[0]
    assert not (tmp_path / "out").exists()


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nosuch.yaml"
    assert_bad(cli("validate", path), f"file not found: {path}")
    assert_bad(cli("run", path, "--duration", "1", "--out", tmp_path / "out"), f"file not found: {path}")
    assert_bad(cli("validate", "nosuch-scenario"), "unknown scenario 'nosuch-scenario'")
    assert not (tmp_path / "out").exists()


def test_bad_device_profile_validated_directly(tmp_path: Path) -> None:
    profile = yaml.safe_load(JACKAL.read_text())
    profile["power"]["radio_tx_w"] = -2.0
    profile["battery"]["capacity_wh"] = 0
    path = write(tmp_path, profile, "bad-jackal.yaml")
    lines = assert_bad(cli("validate", path), "power.radio_tx_w: must be >= 0 (got -2.0)",
                       "battery.capacity_wh: must be > 0 (got 0)")
    assert len(lines) == 2


def test_bad_device_profile_referenced_by_a_scenario(tmp_path: Path) -> None:
    profile = yaml.safe_load(JACKAL.read_text())
    profile["power"]["radio_tx_w"] = -2.0
    write(tmp_path, profile, "bad-jackal.yaml")
    data = paper()
    data["fleet"][1]["profile"] = "bad-jackal.yaml"  # relative to the scenario's folder
    path = write(tmp_path, data)
    assert_bad(cli("validate", path),
               "fleet.jackal.profile: ", "bad-jackal.yaml: power.radio_tx_w: must be >= 0")


FLAG_CASES: dict[str, tuple[list[str], list[str]]] = {
    "unknown option": (["run", "--bogus"], ["No such option: --bogus"]),
    "negative seed": (["run", "--seed", "-1"], ["'--seed'"]),
    "non-integer seed": (["run", "--seed", "abc"], ["'--seed'"]),
    "zero duration": (["run", "--duration", "0"], ["--duration must be a finite number > 0 (got 0)"]),
    "infinite duration": (["run", "--duration", "inf"], ["--duration must be a finite number > 0"]),
    "unknown scheduler": (["run", "-s", "nosuch", "--duration", "1"], ["unknown scheduler 'nosuch'"]),
    "misspelt scheduler": (["run", "-s", "aucton", "--duration", "1"],
                           ["unknown scheduler 'aucton'", "did you mean 'auction'?"]),
    "unknown schema": (["schema", "nosuch"], ["KIND must be one of scenario, device, summary, baseline, card, dataset, sweep-row (got 'nosuch')"]),
    "validate without a file": (["validate"], ["Missing argument"]),
}


@pytest.mark.parametrize("case", list(FLAG_CASES))
def test_bad_flags(tmp_path: Path, case: str) -> None:
    args, needles = FLAG_CASES[case]
    out = tmp_path / "out"
    if args[0] == "run":
        args = [*args, "--out", str(out)]
    lines = assert_bad(cli(*args), *needles, located=False)
    assert len(lines) == 1
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


EXACT_CASES: dict[str, tuple[list[str], str]] = {
    # the README's example, word for word
    "unknown --set key": (["run", "--set", "network.nope=1"], "error: --set: network.nope: unknown key"),
    "unknown --set key on the way": (["run", "--set", "network.nope.deeper=1"],
                                     "error: --set: network.nope: unknown key"),
    "misspelt --set key on the way": (["run", "--set", "network.path_los.exponent=4"],
                                      "error: --set: network.path_los: unknown key; did you mean 'path_loss'?"),
    "misspelt device id": (["run", "--set", "fleet.jackall.battery.capacity_wh=5"],
                           "error: --set: fleet.jackall: no element with id or name 'jackall' "
                           "(known: husky, jackal, spot); did you mean 'jackal'?"),
    "unknown device id": (["run", "--set", "fleet.rover.initial_soc=0.5"],
                          "error: --set: fleet.rover: no element with id or name 'rover' (known: husky, jackal, spot)"),
    "misspelt pipeline name": (["run", "--set", "fleet.spot.pipelines.slam.fps=5"],
                               "error: --set: fleet.spot.pipelines.slam: no element with id or name 'slam' "
                               "(known: clip, sam); did you mean 'sam'?"),
    "unknown auction option": (["compare", "--schedulers", "local,auction", "-o", "auction.nope=1"],
                               "error: scheduler 'auction': unknown option 'nope' "
                               "(its options: energy_weight, offload_penalty_s)"),
    "misspelt auction option": (["run", "-s", "auction", "-o", "energy_weigth=1"],
                                "error: scheduler 'auction': unknown option 'energy_weigth' (its options: "
                                "energy_weight, offload_penalty_s); did you mean 'energy_weight'?"),
    "unknown rl option": (["compare", "--schedulers", "auction,rl", "-o", "rl.nope=1"],
                          "error: scheduler 'rl': unknown option 'nope' (its options: policy, sample)"),
    "option of a scheduler without options": (["compare", "--schedulers", "local,auction", "-o", "local.nope=1"],
                                              "error: scheduler 'local' takes no options (got nope)"),
    "unknown ga option": (["run", "-s", "ga", "-o", "populaton=8"],
                          "error: scheduler 'ga': populaton: unknown key (its options: population, generations, "
                          "tournament, crossover_rate, mutation_rate, elite, interval_s, horizon_s, "
                          "slots_per_pipeline, miss_weight, energy_weight); did you mean 'population'?"),
}


@pytest.mark.parametrize("case", list(EXACT_CASES))
def test_bad_paths_and_options_are_named_in_one_exact_line(tmp_path: Path, case: str) -> None:
    args, message = EXACT_CASES[case]
    out = tmp_path / "out"
    res = cli(*args, "--duration", "5", "--out", out)
    assert_bad(res, message, located=False)
    assert res.stderr == message + "\n"
    assert not out.exists()


def test_out_is_an_existing_file(tmp_path: Path) -> None:
    out = tmp_path / "taken"
    out.write_text("keep me")
    assert_bad(cli("run", "--duration", "1", "--out", out), "exists and is not a folder")
    assert out.read_text() == "keep me"


def test_good_inputs_validate() -> None:
    for target, expect in ((BUNDLED, "ok: scenario 'paper-3robots'"), ("paper-3robots", "ok: scenario"),
                           (JACKAL, "ok: device profile 'jackal'")):
        res = cli("validate", target)
        assert res.returncode == 0, res.stderr
        assert expect in res.stdout
        assert res.stderr == ""


def test_good_run_writes_its_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = cli("run", BUNDLED, "--duration", "1", "--json", "--out", out)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["sim_time_s"] == 1.0
    # --json prints the summary and nothing else; the folder is the same as without it
    assert {".cohortsim", "scenario.yaml", "summary.json", "telemetry.csv", "trace.csv", "command.txt",
            "timeline.png"} <= {p.name for p in out.iterdir()}
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_copy_is_not_shared() -> None:
    # The helper relies on this: mutating one host's pipelines must not touch the others.
    data = paper()
    data["fleet"][0]["pipelines"][0]["fps"] = 99
    assert data["fleet"][1]["pipelines"][0]["fps"] != 99
    assert paper()["fleet"][0]["pipelines"][0]["fps"] != 99  # nor the next copy
