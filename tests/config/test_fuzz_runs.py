"""Bounded work for bounded input: a bundled scenario or device profile damaged at random
(extreme numbers, NaN, wrong types, YAML aliases) either fails with the project's one-line
error or runs a short simulation within a time and a memory budget; never a hang, a traceback
or a run that eats the machine."""

from __future__ import annotations

import json
import resource
import signal
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cohortsim as cs
from cohortsim.config.loading import bundled_devices, bundled_scenarios, load_scenario
from cohortsim.core.errors import ConfigError
from cohortsim.protocol.registry import SchedulerError

SCENARIO = json.loads(json.dumps(yaml.safe_load(bundled_scenarios()["fault-sprint"].read_text())))
PROFILE = json.loads(json.dumps(yaml.safe_load(bundled_devices()["jackal"].read_text())))
EXTREMES = [0, -1, 1e-9, 1e-300, 1e12, 1e300, float("nan"), float("inf"), 10**30, "1e3", True, None, [], {}]
SCALES = [1e-6, 1e-3, 0.1, 10, 1e3, 1e6]
RUN_S, BUDGET_S, BUDGET_MB = 5.0, 20.0, 600


def _leaves(node: Any, path: tuple = ()) -> list[tuple]:
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    out = []
    for k, v in items:
        out.extend(_leaves(v, (*path, k)) if isinstance(v, (dict, list)) else [(*path, k)])
    return out


def _set(root: Any, path: tuple, value: Any) -> None:
    for part in path[:-1]:
        root = root[part]
    root[path[-1]] = value


@st.composite
def damaged(draw: st.DrawFn) -> tuple[dict, dict, bool]:
    """(scenario, jackal's profile, alias the scenario's first host's pipelines)."""
    sc, prof = json.loads(json.dumps(SCENARIO)), json.loads(json.dumps(PROFILE))
    for _ in range(draw(st.integers(1, 3))):
        target = draw(st.sampled_from([sc, prof]))
        numeric = [p for p in _leaves(target) if isinstance(_get(target, p), (int, float))
                   and not isinstance(_get(target, p), bool)]
        path = draw(st.sampled_from(numeric))
        old = _get(target, path)
        # mostly a legal but extreme value (the original scaled far up or down), sometimes garbage
        k = draw(st.sampled_from(SCALES))
        scaled = int(old * k) if isinstance(old, int) and k >= 1 else old * k
        _set(target, path, draw(st.one_of(st.just(scaled), st.just(scaled), st.sampled_from(EXTREMES))))
    return sc, prof, draw(st.booleans())


def _get(root: Any, path: tuple) -> Any:
    for part in path:
        root = root[part]
    return root


def _write(tmp: Path, sc: dict, prof: dict, alias: bool) -> Path:
    prof = dict(prof, name="fuzzed-jackal")
    (tmp / "fuzzed-jackal.yaml").write_text(yaml.safe_dump(prof))
    for m in sc["fleet"]:
        if m["id"] == "jackal":
            m["profile"] = "fuzzed-jackal.yaml"
    if alias:  # every host shares the first host's pipelines through an anchor, as a user might write
        hosts = [m for m in sc["fleet"] if m.get("pipelines")]
        for m in hosts[1:]:
            m["pipelines"] = hosts[0]["pipelines"]
    text = yaml.safe_dump(sc, sort_keys=False)  # writes a shared object as an anchor and aliases
    assert not alias or "*id" in text or len([m for m in sc["fleet"] if m.get("pipelines")]) < 2
    path = tmp / "fuzzed.yaml"
    path.write_text(text)
    return path


class _Budget(Exception):
    pass


def _alarm(signum, frame):  # noqa: ANN001, ANN202
    raise _Budget


@settings(max_examples=25, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(damaged())
def test_damaged_input_runs_within_budget_or_is_one_line(tmp_path_factory, case):
    _within_budget_or_one_line(tmp_path_factory, case)


@pytest.mark.slow
@settings(max_examples=500, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(damaged())
def test_many_damaged_inputs_run_within_budget_or_are_one_line(tmp_path_factory, case):
    """The same at random seeds and 20 times the examples (`make test-slow`)."""
    _within_budget_or_one_line(tmp_path_factory, case)


def _within_budget_or_one_line(tmp_path_factory, case) -> None:  # noqa: ANN001
    sc, prof, alias = case
    tmp = tmp_path_factory.mktemp("fuzz")
    path = _write(tmp, sc, prof, alias)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, BUDGET_S)
    try:
        scenario = load_scenario(str(path))
        cs.run(cs.with_changes(scenario, {"duration_s": RUN_S}), "auction", seed=0)
    except (ConfigError, SchedulerError) as exc:
        text = str(exc)
        assert text and all(": " in line for line in text.splitlines()), text
        assert len(text) < 2000, text[:300]
    except _Budget:
        pytest.fail(f"over {BUDGET_S:g} s for {RUN_S:g} simulated seconds: {path.read_text()[:2000]}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - before
    assert grown < BUDGET_MB, f"peak memory grew {grown:.0f} MB"


def test_an_alias_bomb_on_a_typed_field_is_refused_at_once(tmp_path):
    lines = ['l0: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    lines += [f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]" for i in range(1, 9)]
    for field in ("name", "description", "fleet"):
        path = tmp_path / f"{field}.yaml"
        path.write_text("\n".join(lines) + f"\n{field}: *l8\n")
        with pytest.raises(ConfigError) as exc:
            load_scenario(str(path))
        assert str(exc.value) == (f"{path}: line 6, column 5: malformed YAML (the aliases expand to more "
                                  "than 200,000 values)")


def test_a_key_given_twice_is_an_error_not_the_last_one_wins(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text(bundled_scenarios()["fault-sprint"].read_text() + "\nduration_s: 99999\n")
    with pytest.raises(ConfigError, match=r"duplicate key 'duration_s', first given at line \d+"):
        load_scenario(str(path))


def test_a_fifo_or_a_huge_file_is_refused_without_reading_it(tmp_path):
    import os

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        load_scenario(str(fifo))
    big = tmp_path / "big.yaml"
    with big.open("wb") as fh:
        fh.truncate(9 * 1024 * 1024)
    with pytest.raises(ConfigError, match="9.0 MiB, more than the 8 MiB an input file may have"):
        load_scenario(str(big))


def test_a_recursive_document_is_refused_and_a_shared_one_is_not(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("name: &n [1, *n]\n")
    with pytest.raises(ConfigError, match=r"line 1, column 7: malformed YAML \(an alias refers to a node "
                                          r"that holds it: a recursive document\)"):
        load_scenario(str(path))
    from cohortsim.config.loading import read_yaml

    shared = tmp_path / "shared.yaml"
    shared.write_text("a: &a [1, 2]\nb: [*a, *a, *a]\n")
    assert read_yaml(shared) == {"a": [1, 2], "b": [[1, 2]] * 3}
