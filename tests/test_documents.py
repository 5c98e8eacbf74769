"""Typed outputs: every file cohortsim writes fits its published JSON Schema, and a file of
another schema version is refused in one line (exit 2)."""

from __future__ import annotations

import json

import jsonschema
import pytest

import cohortsim as cs
from cohortsim.core.errors import ConfigError
from cohortsim.experiments.gate import QosBaseline, make_baseline, validate_baseline
from cohortsim.metrics.summary import read_summary
from tests.clirun import run_cli
from tests.paths import ROOT


def _schema(kind: str) -> dict:
    out = run_cli("schema", kind)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _cli(*args: str):  # noqa: ANN202 - tests/clirun.Result
    return run_cli(*args)


def test_a_summary_fits_its_schema_and_round_trips():
    s = json.loads(cs.run("fault-storm", "auction", seed=0, duration_s=40).to_json())
    jsonschema.validate(s, _schema("summary"))
    assert read_summary(s, "x").model_dump(mode="json", exclude_none=True) == s
    s["hosts"]["husky"]["pipelines"]["clip"]["fps"] = "fast"
    with pytest.raises(ConfigError, match=r"hosts\.husky\.pipelines\.clip\.fps"):
        read_summary(s, "x")


def test_a_baseline_a_card_a_dataset_header_and_a_sweep_row_fit_their_schemas(tmp_path):
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 20.0})
    base = make_baseline(sc, {"auction": "auction"}, [0])
    jsonschema.validate(base, _schema("baseline"))
    QosBaseline.model_validate(base)
    card = json.loads((ROOT / "policies" / "cohort-paper" / "card.json").read_text())
    jsonschema.validate(card, _schema("card"))
    from cohortsim.rl.dataset import collect_run, load, save

    head, arrays = collect_run(sc, "auction", 0)
    path = tmp_path / "d.npz"
    jsonschema.validate(save(path, [(head, arrays)]), _schema("dataset"))
    assert load(path)[0]["seeds"] == [0]
    from cohortsim.experiments.sweep.runner import _execute

    row = _execute((0, {"network.bid_window_s": 0.02}, sc, "local", 0, "k"))
    jsonschema.validate(row, _schema("sweep-row"))


def test_files_of_another_schema_version_are_refused_in_one_line(tmp_path):
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 20.0})
    base = make_baseline(sc, {"auction": "auction"}, [0])
    base["schema_version"] = 2
    with pytest.raises(ConfigError, match="schema_version 2 is not 1, the version this cohortsim reads"):
        validate_baseline(base, sc, "qos.json")
    # a compare folder whose summaries come from another version: `plot` exits 2 in one line
    out = tmp_path / "cmp"
    assert _cli("compare", "paper-3robots", "--schedulers", "local", "--seeds", "1", "--duration", "10",
                "--out", str(out)).returncode == 0
    data = json.loads((out / "results.json").read_text())
    data["results"]["local"][0]["schema_version"] = 7
    (out / "results.json").write_text(json.dumps(data))
    p = _cli("plot", str(out))
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "schema_version 7 is not 2" in p.stderr
    assert "results.local[0]" in p.stderr
