"""The teaching scenarios run end to end, conserve frames and show what their comments promise."""

from __future__ import annotations

import cohortsim as cs


def _conserved(s: cs.Summary) -> None:
    for host in s.hosts.values():
        for p in host["pipelines"].values():
            assert p["generated"] == p["completed"] + p["dropped"] + p["failed"] + p["in_flight"]


def test_spot_walks_out_of_range_and_back():
    s = cs.run("spot-out-of-range", "auction", seed=0)
    _conserved(s)
    kinds = [k for _, dev, k in s.events if dev == "spot"]
    assert kinds.count("leave:out-of-range") >= 3 and kinds.count("join:in-range") >= 3
    assert not any(dev != "spot" for _, dev, k in s.events if "range" in k)


def test_jackal_battery_dies_and_laptop_joins():
    s = cs.run("jackal-battery-dies", "auction", seed=0)
    _conserved(s)
    ev = {(dev, k): t for t, dev, k in s.events}
    assert 900 < ev[("jackal", "fail:battery")] < 1800  # about minute 20
    assert ev[("laptop", "join")] == 1800.0
    assert s.devices["jackal"]["final_soc"] < 0.0501
    assert s.devices["laptop"]["stages_run"] > 0


def test_congested_channel_makes_offloading_stop_paying():
    busy = cs.run("congested-channel", "auction", seed=0)
    clear = cs.run("paper-3robots", "auction", seed=0, duration_s=600)
    _conserved(busy)
    # only the tiny CLIP tensors still travel: bytes moved collapse, and so does offloading
    assert busy.network["bytes_moved"] < 0.02 * clear.network["bytes_moved"]
    for robot in ("husky", "jackal", "spot"):
        assert busy.devices[robot]["offload_share"] < clear.devices[robot]["offload_share"]
    # Spot, which leans most on its peers, loses the most
    assert clear.success("spot") - busy.success("spot") > 0.05
