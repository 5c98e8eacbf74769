"""Fuzzing the scenario gate: a randomly damaged copy of the bundled scenario either validates
or raises ConfigError with one ``path: message`` line per problem; never anything else."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cohortsim.config.loading import bundled_scenarios, validate_scenario
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError
from tests.paths import ROOT

MODULE = "cohortsim" if importlib.util.find_spec("cohortsim.__main__") else "cohortsim.cli"

# JSON round trip: plain dicts and lists, no YAML aliases shared between the three hosts.
BASE: dict[str, Any] = json.loads(json.dumps(yaml.safe_load(bundled_scenarios()["paper-3robots"].read_text())))

TRICKY_STRINGS = ["", " ", "husky", "nosuch", "x.yaml", "../nope.yml", "a\x00.yaml", "*", "\n",
                  "fleet[0]", "1e3", "-1", "true", "null", "waypoints", "lognormal", "é\u2028ü"]

VALUES: dict[str, st.SearchStrategy[Any]] = {
    "str": st.one_of(st.sampled_from(TRICKY_STRINGS), st.text(max_size=12)),
    "int": st.integers(min_value=0, max_value=10**20),
    "float": st.floats(allow_nan=True, allow_infinity=True),
    "negative": st.one_of(st.integers(max_value=-1), st.floats(max_value=-1e-9, allow_infinity=True)),
    "none": st.none(),
    "bool": st.booleans(),
    "list": st.lists(st.one_of(st.integers(-5, 100), st.floats(-5, 100), st.text(max_size=3)), max_size=4),
    "dict": st.dictionaries(st.text(max_size=6), st.one_of(st.integers(), st.text(max_size=3)), max_size=3),
}
ANY_VALUE = st.one_of(*VALUES.values())


def _category(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, (int, float)):
        return "negative" if value < 0 else ("int" if isinstance(value, int) else "float")
    return {str: "str", list: "list", dict: "dict"}.get(type(value), "str")


def _nodes(node: Any, path: tuple = ()) -> list[tuple[tuple, Any]]:
    """Every (path, value) below the root, containers included, depth first."""
    out: list[tuple[tuple, Any]] = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        out.append(((*path, key), child))
        out.extend(_nodes(child, (*path, key)))
    return out


def _parent(root: Any, path: tuple) -> Any:
    for part in path[:-1]:
        root = root[part]
    return root


@st.composite
def mutated_scenarios(draw: st.DrawFn) -> dict[str, Any]:
    data = json.loads(json.dumps(BASE))
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        op = draw(st.sampled_from(["delete", "replace", "add"]))
        nodes = _nodes(data)
        if op == "delete" and nodes:
            path, _ = draw(st.sampled_from(nodes))
            del _parent(data, path)[path[-1]]
        elif op == "replace":
            leaves = [(p, v) for p, v in nodes if not isinstance(v, (dict, list))]
            if not leaves:
                continue
            path, old = draw(st.sampled_from(leaves))
            kind = draw(st.sampled_from([k for k in VALUES if k != _category(old)]))
            _parent(data, path)[path[-1]] = draw(VALUES[kind])
        else:  # add an unknown key to the root or any mapping below it
            mappings = [((), data)] + [(p, v) for p, v in nodes if isinstance(v, dict)]
            _, target = draw(st.sampled_from(mappings))
            key = draw(st.one_of(st.sampled_from(["bogus", "fps ", "Fleet", "kind2", "waypoints"]),
                                 st.text(min_size=1, max_size=10)))
            if key not in target:
                target[key] = draw(ANY_VALUE)
    return data


def check_problems(exc: ConfigError) -> None:
    assert exc.problems, "a ConfigError must name at least one problem"
    lines = str(exc).splitlines()
    assert len(lines) == len(exc.problems), lines  # one line per problem
    for line in lines:
        assert line.strip() and ": " in line, repr(line)
    for problem in exc.problems:
        assert problem.strip() and ": " in problem, repr(problem)
        assert not problem.startswith(": "), repr(problem)  # the path before the message


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          database=None)
@given(mutated_scenarios())
def test_mutated_scenario_validates_or_names_its_problems(data: dict[str, Any]) -> None:
    try:
        scenario = validate_scenario(data, source="x.yaml")
    except ConfigError as exc:
        check_problems(exc)
    else:
        assert isinstance(scenario, Scenario)


def test_unmutated_scenario_validates() -> None:
    assert isinstance(validate_scenario(json.loads(json.dumps(BASE)), source="x.yaml"), Scenario)


@pytest.mark.heavy
@settings(max_examples=5, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_scenarios())
def test_mutated_scenario_through_the_cli(data: dict[str, Any]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzzed.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=False))
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        res = subprocess.run([sys.executable, "-m", MODULE, "validate", str(path)], cwd=ROOT, env=env,
                             capture_output=True, text=True, timeout=120)
    shown = f"rc={res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    assert "Traceback" not in res.stdout + res.stderr, shown
    assert res.returncode in (0, 2), shown
    if res.returncode == 2:
        lines = res.stderr.rstrip("\n").splitlines()
        assert lines, shown
        for line in lines:
            assert line.startswith(f"error: {path}: "), shown
    else:
        assert res.stdout.startswith("ok: scenario"), shown
