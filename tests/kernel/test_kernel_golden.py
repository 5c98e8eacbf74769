"""Every bundled scenario gives the results recorded in ``tests/data/kernel-golden.json``.

The golden was recorded before the hot path was rewritten; a kernel change that moves a count
or an energy fails here. See ``tests/golden.py`` for what is pinned and how to re-record.
"""

from __future__ import annotations

import json

import pytest

from tests.golden import PATH, cases, key, run_case

GOLDEN = json.loads(PATH.read_text())


def test_the_golden_covers_every_case():
    assert sorted(GOLDEN) == sorted(key(*c) for c in cases())


@pytest.mark.parametrize("case", cases(), ids=lambda c: key(*c).replace(" ", "-"))
def test_results_match_the_golden(case):
    want, got = GOLDEN[key(*case)], run_case(*case)
    assert got["counts"] == want["counts"]
    assert got["floats"].keys() == want["floats"].keys()
    # bit for bit: the simulator is pure Python and NumPy with no CPU-dependent path
    # (tests/kernel/test_cpu_independence.py), so a float that moves at all has moved for a reason
    off = {k: (got["floats"][k], v) for k, v in want["floats"].items() if got["floats"][k] != v}
    assert not off, f"floats moved: {off}"
