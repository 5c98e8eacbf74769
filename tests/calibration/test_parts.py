"""The parts of ``calibrate`` on tables made by hand: how stage events pair into service times,
and the lines that name a missing topic or device."""

from __future__ import annotations

import pytest

pytest.importorskip("scipy")

from cohortsim.calibration.fit_profile import PARTS, _rows, service_samples  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402
from cohortsim.formats.tables import Tables  # noqa: E402


def _stage(t: Tables, time: float, event: str, frame: int, stage: str = "enc", proc: str = "gpu",
           device: str = "a", host: str = "a", pipeline: str = "p") -> None:
    t.add("stages", t=time, device=device, event=event, frame_id=frame, host=host, pipeline=pipeline, stage=stage,
          processor=proc)


def test_starts_and_ends_pair_by_frame_host_pipeline_and_stage_in_order():
    t = Tables(source="rec")
    _stage(t, 0.0, "start", 1)
    _stage(t, 0.5, "start", 2)
    _stage(t, 0.75, "end", 2)  # frame 2 ends first
    _stage(t, 1.0, "end", 1)
    _stage(t, 1.0, "start", 1)  # frame 1's stage again (a rerun after a failure): a second pair
    _stage(t, 1.5, "end", 1)
    _stage(t, 2.0, "end", 3)  # an end with no start: left out
    _stage(t, 2.0, "start", 4)  # a start with no end: left out
    _stage(t, 2.0, "start", 1, host="b")  # another host's frame 1
    _stage(t, 2.25, "end", 1, host="b")
    _stage(t, 2.0, "start", 1, pipeline="q")
    _stage(t, 2.5, "end", 1, pipeline="q")
    _stage(t, 3.0, "start", 1, stage="dec", proc="cpu")
    _stage(t, 3.125, "end", 1, stage="dec", proc="cpu")
    _stage(t, 0.0, "start", 9, device="b")  # another executor's
    _stage(t, 9.0, "end", 9, device="b")
    assert service_samples(t, "a") == {("enc", "gpu"): [0.25, 1.0, 0.5, 0.25, 0.5], ("dec", "cpu"): [0.125]}
    assert service_samples(t, "b") == {("enc", "gpu"): [9.0]}
    assert service_samples(t, "c") == {}


def test_a_missing_topic_names_the_part_to_keep():
    a, b = Tables(source="one.mcap"), Tables(source="two.mcap")
    a.add("odom", t=0.0, device="x", x_m=0.0, y_m=0.0, speed_mps=0.0)
    with pytest.raises(ConfigError) as err:
        _rows([a], "battery", "x", "battery", "battery")
    assert str(err.value) == ("one.mcap: no /x/battery messages for x (needed for the battery fit; --keep battery "
                              "keeps the base profile's)")
    with pytest.raises(ConfigError) as err:
        _rows([a, b], "diagnostics", "x", "diagnostics", "power")
    assert str(err.value) == ("2 recordings: no /x/diagnostics messages for x (needed for the power fit; --keep "
                              "power keeps the base profile's)")
    assert _rows([a, b], "battery", "x", "battery", "battery", required=False) == []
    b.add("odom", t=1.0, device="x", x_m=1.0, y_m=0.0, speed_mps=1.0)
    b.add("odom", t=1.0, device="y", x_m=1.0, y_m=0.0, speed_mps=1.0)
    assert _rows([a, b], "odom", "x", "odom", "platform") == [
        {"t": [0.0], "device": ["x"], "x_m": [0.0], "y_m": [0.0], "speed_mps": [0.0]},
        {"t": [1.0], "device": ["x"], "x_m": [1.0], "y_m": [0.0], "speed_mps": [1.0]}]
    assert PARTS == ("service", "power", "platform", "battery", "radio")
