"""Every bundled scenario gives the results recorded in ``tests/data/kernel-golden.json``.

The golden was recorded before the hot path was rewritten; a kernel change that moves a count
or an energy fails here. See ``tests/golden.py`` for what is pinned and how to re-record.
"""

from __future__ import annotations

import json

import pytest

from tests.golden import DURATION_S, PATH, cases, key, run_case

GOLDEN = json.loads(PATH.read_text())
LONG_S = 900.0  # the cases this long or longer run in `make test-slow`; the short golden covers their events


def _marked(case: tuple[str, str, int]):  # noqa: ANN202 - a pytest.param
    slow = DURATION_S[case[0]] >= LONG_S
    return pytest.param(case, marks=pytest.mark.slow if slow else (), id=key(*case).replace(" ", "-"))


def test_the_golden_covers_every_case():
    assert sorted(GOLDEN) == sorted(key(*c) for c in cases())


@pytest.mark.parametrize("case", [_marked(c) for c in cases()])
def test_results_match_the_golden(case):
    want, got = GOLDEN[key(*case)], run_case(*case)
    assert got["counts"] == want["counts"]
    assert got["floats"].keys() == want["floats"].keys()
    # bit for bit: the simulator is pure Python and NumPy with no CPU-dependent path
    # (tests/kernel/test_cpu_independence.py), so a float that moves at all has moved for a reason
    off = {k: (got["floats"][k], v) for k, v in want["floats"].items() if got["floats"][k] != v}
    assert not off, f"floats moved: {off}"
