"""A few seconds of the kernel golden (``tests.golden.SHORT``): short runs that cross a crash, a
join, a leave, a random failure and a congested channel, pinned as exactly as the full golden.
It is the kernel's main check in mutation runs, where the full golden is too long."""

from __future__ import annotations

import json

import pytest

from tests.golden import SHORT, SHORT_PATH, run_case, short_key

GOLDEN = json.loads(SHORT_PATH.read_text())


def test_the_short_golden_covers_every_case():
    assert sorted(GOLDEN) == sorted(short_key(c) for c in SHORT)


@pytest.mark.parametrize("case", SHORT, ids=lambda c: short_key(c).replace(" ", "-"))
def test_short_runs_match_the_golden(case):
    want, got = GOLDEN[short_key(case)], run_case(*case)
    assert got["counts"] == want["counts"]
    assert got["floats"].keys() == want["floats"].keys()
    # bit for bit: the simulator is pure Python and NumPy with no CPU-dependent path
    # (tests/kernel/test_cpu_independence.py), so a float that moves at all has moved for a reason
    off = {k: (got["floats"][k], v) for k, v in want["floats"].items() if got["floats"][k] != v}
    assert not off, f"floats moved: {off}"
