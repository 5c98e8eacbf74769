"""The Python API and the README's what-if script."""

from __future__ import annotations

import json
import re

import pytest

import cohortsim as cs
from tests.paths import ROOT

README = ROOT / "README.md"


def test_readme_what_if_script_runs():
    text = README.read_text()
    block = re.search(r"```python\n(# what-if.*?)```", text, re.S)
    assert block, "README lost its what-if script"
    ns: dict = {}
    exec(compile(block.group(1), "README-what-if", "exec"), ns)  # noqa: S102 - our own README
    assert set(ns["results"]) == {"nominal", "half battery"}
    for s in ns["results"].values():
        assert isinstance(s, cs.Summary)


def test_with_changes_validates_again_and_leaves_the_original_alone():
    sc = cs.load_scenario("paper-3robots")
    half = cs.with_changes(sc, {"fleet.jackal.battery.capacity_wh": 135.0})
    assert half.member("jackal").battery.capacity_wh == 135.0
    assert sc.member("jackal").battery is None
    with pytest.raises(cs.ConfigError, match=r"fleet\.jackal\.battery\.capacity_wh: must be > 0"):
        cs.with_changes(sc, {"fleet.jackal.battery.capacity_wh": 0})
    with pytest.raises(cs.ConfigError, match="fleet.nosuch: no element"):
        cs.with_changes(sc, {"fleet.nosuch.initial_soc": 0.5})


def test_out_dir_holds_every_output(tmp_path):
    out = tmp_path / "run1"
    s = cs.run("paper-3robots", "auction", seed=0, duration_s=20, out_dir=out)
    names = sorted(p.name for p in out.iterdir())
    # the same folder as `cohortsim run --out`: one writer for both
    assert names == [".cohortsim", ".cohortsim.lock", "channel.png", "channel.svg", "command.txt",
                     "fleet-map.png", "fleet-map.svg", "latency-breakdown.png", "latency-breakdown.svg",
                     "latency-over-time.png", "latency-over-time.svg", "scenario.yaml", "summary.json", "telemetry.csv", "timeline.png", "timeline.svg",
                     "trace.csv"]
    doc = json.loads((out / "summary.json").read_text())
    assert doc["stages_executed"] == s.stages_executed
    rows = (out / "trace.csv").read_text().splitlines()
    assert rows[0].startswith("frame_id,host,pipeline,stage,executor,t_request,t_start,t_end")
    assert len(rows) - 1 >= s.stages_executed
    reloaded = cs.load_scenario(out / "scenario.yaml")
    assert reloaded.duration_s == 20


def test_summary_json_has_the_documented_keys():
    d = cs.run("paper-3robots", "local", duration_s=10).to_dict()
    for key in ("scenario", "scheduler", "seed", "sim_time_s", "wall_time_s", "stages_executed",
                "hosts", "devices", "network"):
        assert key in d
    pipe = d["hosts"]["husky"]["pipelines"]["clip"]
    for key in ("generated", "completed", "dropped", "failed", "deadline_misses", "success_rate",
                "fps", "latency_p50_s", "latency_p95_s", "latency_p99_s"):
        assert key in pipe
    dev = d["devices"]["husky"]
    for key in ("cpu_util", "gpu_util", "offload_share", "energy_wh", "soc_drop_pct",
                "mean_power_w", "failed"):
        assert key in dev
    assert set(d["network"]) >= {"bytes_moved", "control_messages"}


def test_a_run_folders_scenario_reads_back_from_the_folder_whatever_its_profile_paths(tmp_path):
    """A scenario naming a profile file relative to itself: the run folder's scenario.yaml names
    it absolutely, so it loads from there (recordings export reads it back)."""
    import shutil

    import yaml

    src = tmp_path / "mine"
    src.mkdir()
    shutil.copy(ROOT / "devices" / "jackal.yaml", src / "my-jackal.yaml")
    data = yaml.safe_load((ROOT / "scenarios" / "teaching" / "jackal-battery-dies.yaml").read_text())
    for m in data["fleet"]:
        if m["id"] == "jackal":
            m["profile"] = "my-jackal.yaml"
    (src / "s.yaml").write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    cs.run(str(src / "s.yaml"), "local", duration_s=5, out_dir=out)
    stored = yaml.safe_load((out / "scenario.yaml").read_text())
    jackal = next(m for m in stored["fleet"] if m["id"] == "jackal")
    assert jackal["profile"] == str((src / "my-jackal.yaml").resolve())
    again = cs.load_scenario(out / "scenario.yaml")  # from the run folder, not beside the profile
    assert cs.run(again, "local", duration_s=5).devices["jackal"]["profile"] == "jackal"


def test_the_api_refuses_a_folder_of_yours_and_writes_the_cli_s_comparison_folder(tmp_path):
    """The library owns its output folders: what the CLI writes, the API writes, with the same
    refusal of a folder cohortsim did not make."""
    from cohortsim.core.errors import ConfigError
    from cohortsim.experiments.compare import compare

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    with pytest.raises(ConfigError, match="not empty and was not written by cohortsim as a run folder"):
        cs.run("fault-sprint", "local", duration_s=5, out_dir=mine)
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]
    sc = cs.with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 5.0})
    out = tmp_path / "cmp"
    result = compare(sc, ["local", "auction"], [0], jobs=1, out_dir=out, sets=["duration_s=5"])
    names = {p.name for p in out.iterdir()}
    assert {"results.json", "scenario.yaml", "command.txt", "runs", "success.png", "energy.svg"} <= names
    stored = json.loads((out / "results.json").read_text())
    assert stored == json.loads(json.dumps(result.to_dict())) and stored["set"] == ["duration_s=5"]
    assert cs.load_scenario(out / "scenario.yaml").duration_s == 5.0
    with pytest.raises(ConfigError, match="as a comparison folder"):
        compare(sc, ["local"], [0], jobs=1, out_dir=mine)
