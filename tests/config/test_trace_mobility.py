"""The ``trace`` mobility kind: read from a CSV file or a recording's odometry, shifted to start
at t = 0, and refused in one line when it cannot be followed."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.config.errors import ConfigError

SPOT = "fleet.spot.mobility"


def _with_trace(tmp_path, text: str, **extra):  # noqa: ANN001, ANN202
    (tmp_path / "walk.csv").write_text(text)
    sc = cs.load_scenario("spot-patrol-trace")
    return cs.with_changes(sc, {SPOT: {"kind": "trace", "file": str(tmp_path / "walk.csv"), **extra}})


def test_a_trace_is_read_shifted_to_zero_and_its_path_made_absolute(tmp_path):
    sc = _with_trace(tmp_path, "t,x_m,y_m\n100,10,10\n110,20,10\n")
    m = sc.fleet[2].mobility
    assert m._samples == [(0.0, 10.0, 10.0), (10.0, 20.0, 10.0)]
    assert m.file == str((tmp_path / "walk.csv").resolve())
    # a device column is filtered on the member's id (or on `device`)
    sc = _with_trace(tmp_path, "t,device,x_m,y_m\n0,spot,10,10\n0,husky,1,1\n5,spot,12,10\n5,husky,2,2\n")
    assert sc.fleet[2].mobility._samples == [(0.0, 10.0, 10.0), (5.0, 12.0, 10.0)]


@pytest.mark.parametrize("text, needle", [
    ("t,x_m,y_m\n0,10,10\n", "the trace has 1 samples; at least 2 are needed"),
    ("t,x_m,y_m\n0,10,10\n5,12,10\n5,14,10\n", "time must increase: sample 2 at t = 5 s follows t = 5 s"),
    ("t,x_m,y_m\n0,10,10\n50,120,10\n", "sample 1 at t = 50 s, (120, 10), is outside the area 100 x 20 m"),
    ("t,x_m,y_m\n0,10,10\n1,20,10\n", "10 m/s between t = 0 and 1 s exceeds the profile's max_speed_mps 1.6"),
    ("t,x_m,y_m\n0,30,10\n20,40,10\n", "the trace starts at (30, 10), not at position_m [10.0, 10.0] (set position_m to it)"),
    ("time,x,y\n0,10,10\n", "no column t, x_m, y_m (a trace has t, x_m, y_m)"),
    ("t,x_m,y_m\n0,ten,10\n", "row 2: t, x_m and y_m must be numbers"),
])
def test_a_trace_that_cannot_be_followed_is_refused_naming_why(tmp_path, text, needle):
    with pytest.raises(ConfigError) as err:
        _with_trace(tmp_path, text)
    assert len(err.value.problems) == 1
    problem = err.value.problems[0]
    assert problem.startswith("fleet.spot.mobility.file: ") and problem.endswith(needle), problem


def test_a_missing_trace_file_is_named(tmp_path):
    sc = cs.load_scenario("spot-patrol-trace")
    with pytest.raises(ConfigError, match=r"fleet.spot.mobility.file: .*nope.csv not found"):
        cs.with_changes(sc, {SPOT: {"kind": "trace", "file": str(tmp_path / "nope.csv")}})
