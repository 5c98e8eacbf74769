"""The metric catalogue is complete, the docs list it, and its users agree with it."""

from __future__ import annotations

import json
import re

import cohortsim as cs
from cohortsim.experiments.gate import GATED
from cohortsim.experiments.sweep.rows import flatten
from cohortsim.metrics.catalogue import BY_KEY, CATALOGUE, for_column, metric, sweep_metrics
from tests.clirun import run_cli
from tests.paths import ROOT

OUTPUTS = (ROOT / "docs" / "outputs.md").read_text()
NOT_METRICS = {"profile", "role", "placement", "policy_profile", "pipelines"}


def test_every_number_in_a_summary_is_in_the_catalogue_and_back():
    s = cs.run("fault-storm", "auction", seed=0, duration_s=60).to_dict()
    seen = set()
    for h in s["hosts"].values():
        seen |= {("host", k) for k in h if k not in NOT_METRICS}
        for p in h["pipelines"].values():
            seen |= {("pipeline", k) for k in p}
    for d in s["devices"].values():
        seen |= {("device", k) for k in d if k not in NOT_METRICS}
    seen |= {("network", k) for k in s["network"]}
    assert seen == set(BY_KEY)
    assert len(BY_KEY) == len(CATALOGUE)  # no entry twice


def test_the_outputs_page_lists_every_metric_and_the_cli_prints_it():
    block = OUTPUTS[OUTPUTS.index("# The summary JSON"):OUTPUTS.index("Definitions:")]
    listed = set(re.findall(r'"(\w+)":', block))
    assert {m.name for m in CATALOGUE} <= listed
    out = run_cli("metrics", "--json").stdout
    assert [(m["level"], m["name"]) for m in json.loads(out)] == [(m.level, m.name) for m in CATALOGUE]


def test_sweep_columns_and_the_gate_use_catalogue_metrics():
    s = cs.run("paper-3robots", "local", seed=0, duration_s=20).to_dict()
    row = flatten(s)
    for column in row:
        if column not in ("sim_time_s", "stages_executed"):
            assert for_column(column) is not None, column
    assert [k.split(".")[-1] for k in row if k.startswith("husky.clip.")] == list(sweep_metrics("pipeline"))
    # the gate's directions are the catalogue's: success up is good, the rest down
    assert {m: g.higher_is_better for m, g in GATED.items()} == {
        "success_rate": True, "latency_p95_s": False, "energy_wh": False, "soc_drop_pct": False}
    assert metric("device", "energy_wh").unit == "Wh"


def test_an_unknown_metric_is_named_with_its_level():
    import pytest

    from cohortsim.metrics.catalogue import metric

    with pytest.raises(KeyError) as info:
        metric("host", "joy")
    assert info.value.args == ("no host metric 'joy' in the catalogue",)
