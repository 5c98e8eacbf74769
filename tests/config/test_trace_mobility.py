"""The ``trace`` mobility kind: read from a CSV file or a recording's odometry, shifted to start
at t = 0, and refused in one line when it cannot be followed."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.core.errors import ConfigError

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


def _problems(samples, start=(0.0, 0.0), max_speed=1.0):  # noqa: ANN001, ANN202
    from cohortsim.config.trace import trace_problems

    return trace_problems(samples, "at", list(start), 10.0, 20.0, max_speed)


def test_a_trace_on_the_limits_is_accepted():
    """The area's edges, the profile's top speed and a start half a metre off are all allowed."""
    assert _problems([(0.0, 0.0, 0.0), (10.0, 10.0, 0.0), (30.0, 10.0, 20.0), (52.0, 0.0, 20.0)],
                     max_speed=1.0) == []
    assert _problems([(5.0, 3.0, 4.0), (6.0, 3.0, 5.0)], start=(3.0, 4.5)) == []  # 1.0 m/s, 0.5 m off


@pytest.mark.parametrize("samples, start, problem", [
    ([(10.0, 0.0, 0.0), (11.0, 0.0, 10.0)], (0.0, 0.0),  # straight up: the y step counts
     "at: 10 m/s between t = 10 and 11 s exceeds the profile's max_speed_mps 1"),
    ([(0.0, 0.0, 0.0), (2.0, 3.0, 0.0)], (0.0, 0.0),
     "at: 1.5 m/s between t = 0 and 2 s exceeds the profile's max_speed_mps 1"),
    ([(0.0, 1.0, 1.0), (0.0, 1.0, 1.0)], (1.0, 1.0),
     "at: time must increase: sample 1 at t = 0 s follows t = 0 s"),
    ([(0.0, 2.0, 5.0), (4.0, 2.0, 1.0)], (2.0, 6.0),  # off in y only
     "at: the trace starts at (2, 5), not at position_m [2.0, 6.0] (set position_m to it)"),
    ([(0.0, 2.0, 5.0), (4.0, 2.0, 1.0)], (1.0, 5.0),  # off in x only
     "at: the trace starts at (2, 5), not at position_m [1.0, 5.0] (set position_m to it)"),
])
def test_each_limit_of_a_trace_is_checked_on_both_axes(samples, start, problem):
    assert _problems(samples, start) == [problem]


def test_a_trace_is_read_from_a_recordings_odometry(tmp_path):
    """A recording folder in the CSV layout: the member's own odometry rows, in order; a CSV
    trace must be named .csv (any other file is taken for a recording)."""
    from cohortsim.config.trace import read_trace

    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "odom.csv").write_text("t,device,x_m,y_m,speed_mps\n0,spot,10,10,0\n0,husky,1,2,0\n"
                                  "2.5,spot,11,10.5,0.4\n2.5,husky,1,3,0.4\n")
    assert read_trace(rec, "spot") == [(0.0, 10.0, 10.0), (2.5, 11.0, 10.5)]
    assert read_trace(rec, "husky") == [(0.0, 1.0, 2.0), (2.5, 1.0, 3.0)]
    (tmp_path / "walk.txt").write_text("t,x_m,y_m\n0,10,10\n1,11,10\n")
    with pytest.raises(ConfigError, match="walk.txt: not a recording"):
        read_trace(tmp_path / "walk.txt", "spot")
