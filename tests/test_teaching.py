"""The teaching scenarios run end to end, conserve frames and show what their comments promise,
claim by claim, at the default seed."""

from __future__ import annotations

import math

import pytest

import cohortsim as cs
from cohortsim.kernel.telemetry import TELEMETRY_COLUMNS
from cohortsim.kernel.trace import ListSink
from cohortsim.kernel.world import World

pytestmark = [pytest.mark.heavy, pytest.mark.slow]  # 50 s of missions: in make test-slow, which CI runs


def _conserved(s: cs.Summary) -> None:
    for host in s.hosts.values():
        for p in host["pipelines"].values():
            assert p["generated"] == p["completed"] + p["dropped"] + p["failed"] + p["in_flight"]


def test_spot_walks_out_of_range_and_back():
    sc = cs.load_scenario("spot-out-of-range")
    s = cs.run(sc, "auction", seed=0, trace=True)
    _conserved(s)
    kinds = [k for _, dev, k in s.events if dev == "spot"]
    # "a dozen of each at seed 0, more than the four round trips"
    assert 10 <= kinds.count("leave:out-of-range") <= 14 and 10 <= kinds.count("join:in-range") <= 14
    assert not any(dev != "spot" for _, dev, k in s.events if "range" in k)
    # "it can only offload while in range, so it is the lowest of the three"
    assert s.devices["spot"]["offload_share"] < min(s.devices[r]["offload_share"] for r in ("husky", "jackal"))
    lag = sc.faults.out_of_range_leave_s  # a leave is logged this long after the link dropped
    away, start = [], None
    for t, dev, kind in s.events:
        if dev == "spot" and kind == "leave:out-of-range":
            start = t - lag
        elif dev == "spot" and kind == "join:in-range":
            away.append((start, t))
    moved = [r for r in s.trace if r["outcome"] == "done" and (r["host"] == "spot") != (r["executor"] == "spot")]
    assert moved and not [r for r in moved if any(a < r["t_start"] < b for a, b in away)]
    # "reauctions: none at seed 0"
    assert sum(p["reauctions"] for h in s.hosts.values() for p in h["pipelines"].values()) == 0
    # the open field: "loses its link only once, for 4 s, and its success rises only from 11.2 % to
    # 12.1 % (10.3 % alone)"
    open_field = cs.run(cs.with_changes(sc, {"network.path_loss.exponent": 2.5}), "auction", seed=0)
    ranges = [(t, k) for t, d, k in open_field.events if "range" in k]
    assert [k for _, k in ranges] == ["leave:out-of-range", "join:in-range"] and ranges[1][0] - ranges[0][0] == 4.0
    assert round(100 * s.success("spot"), 1) == 11.2 and round(100 * open_field.success("spot"), 1) == 12.1
    assert round(100 * cs.run(sc, "local", seed=0).success("spot"), 1) == 10.3


def test_spot_loses_its_link_about_51_m_from_the_access_point():
    """"RSSI falls below the MCS0 sensitivity ... at about 51 m": where its telemetry (once a
    second) first reports no link on each walk out; shadowing (3 dB) spreads it a few metres."""
    sc = cs.load_scenario("spot-out-of-range")
    tele = ListSink(TELEMETRY_COLUMNS)
    World(sc, "local", 0, telemetry=tele).run()
    ax, ay = sc.network.access_point_position_m
    col = {c: i for i, c in enumerate(TELEMETRY_COLUMNS)}
    rows = [r for r in tele.rows if r[col["device"]] == "spot"]
    drops = [math.hypot(r[col["x_m"]] - ax, r[col["y_m"]] - ay) for prev, r in zip(rows, rows[1:], strict=False)
             if prev[col["rtt_ms"]] < 1e4 <= r[col["rtt_ms"]]]
    assert len(drops) >= 4
    assert 10 ** ((20 + 2 - 46.68 + 76) / 30) == pytest.approx(51.4, abs=0.1)  # the comment's formula
    assert 46.0 < sorted(drops)[len(drops) // 2] < 60.0  # 54.6 m at seed 0


def test_jackal_battery_dies_and_laptop_joins():
    s = cs.run("jackal-battery-dies", "auction", seed=0, trace=True)
    _conserved(s)
    ev = {(dev, k): t for t, dev, k in s.events}
    cutoff = ev[("jackal", "fail:battery")]
    assert 900 < cutoff < 1800  # "after roughly 20 minutes"
    assert ev[("laptop", "join")] == 1800.0  # "join for laptop at 1800 s"
    # "the 0.05 cutoff": cut off within 1 ms of the crossing, at its draw of about 64 W
    assert s.devices["jackal"]["final_soc"] == pytest.approx(0.05, abs=1e-6)
    assert s.devices["laptop"]["stages_run"] > 0
    # "Its own frames in flight fail (7 at seed 0)"; "at seed 0 it holds none [for others] at
    # that instant, since its stages for others last milliseconds"
    assert sum(p["failed"] for p in s.hosts["jackal"]["pipelines"].values()) == 7
    assert [r for r in s.trace if r["outcome"] == "lost"] == []
    assert sum(p["reauctions"] for h in s.hosts.values() for p in h["pipelines"].values()) == 0
    theirs = [r for r in s.trace if r["executor"] == "jackal" and r["host"] != "jackal"]
    assert max(r["t_end"] for r in theirs) < cutoff and sum(cutoff - 60 < r["t_start"] for r in theirs) > 50
    # the laptop "starts winning offloaded stages" from its join on
    assert min(r["t_start"] for r in s.trace if r["executor"] == "laptop") >= 1800.0


def _pct(s: cs.Summary) -> list[float]:
    return [round(100 * s.success(r), 1) for r in ("husky", "jackal", "spot")]


def test_congested_channel_makes_offloading_stop_paying():
    sc = cs.load_scenario("congested-channel")
    busy = cs.run(sc, "auction", seed=0)
    clear = cs.run("paper-3robots", "auction", seed=0, duration_s=sc.duration_s)
    _conserved(busy)
    # "bytes_moved falls to about 1/38 of paper-3robots' and the offload shares drop (Husky's to
    # almost nothing)"
    assert 35 < clear.network["bytes_moved"] / busy.network["bytes_moved"] < 42
    for robot in ("husky", "jackal", "spot"):
        assert busy.devices[robot]["offload_share"] < clear.devices[robot]["offload_share"]
    assert busy.devices["husky"]["offload_share"] < 0.005
    # "the auction lands at the local Baseline (20.2 / 11.4 / 11.6 % against 20.9 / 12.9 / 10.5 %)"
    assert _pct(busy) == [20.2, 11.4, 11.6]
    assert _pct(cs.run(sc, "local", seed=0)) == [20.9, 12.9, 10.5]
    # "Jackal, which gains the most on a clear channel (20.2 / 15.2 / 14.0 %), loses the most here"
    assert _pct(clear) == [20.2, 15.2, 14.0]
    drops = {r: clear.success(r) - busy.success(r) for r in ("husky", "jackal", "spot")}
    assert max(drops, key=drops.get) == "jackal"
    # "--set protocol.offer=processor does not help either (20.4 / 11.1 / 10.9 %)"
    cpu = cs.run(cs.with_changes(sc, {"protocol.offer": "processor"}), "auction", seed=0)
    assert _pct(cpu) == [20.4, 11.1, 10.9]
    # "widen the channel and clear the air together: 23 times the bytes ..., every offload share
    # rises (Husky's from 0.1 % to 6 %), but success hardly moves (19.9 / 12.6 / 12.0 %); either
    # change alone moves 4 or 8 times the bytes"
    both = cs.run(cs.with_changes(sc, {"network.phy.channel_width_mhz": 80, "network.phy.efficiency": 0.6}),
                  "auction", seed=0)
    assert round(both.network["bytes_moved"] / busy.network["bytes_moved"]) == 23
    assert _pct(both) == [19.9, 12.6, 12.0]
    assert all(both.devices[r]["offload_share"] > busy.devices[r]["offload_share"] for r in ("husky", "jackal", "spot"))
    assert round(100 * busy.devices["husky"]["offload_share"], 1) == 0.1
    assert round(100 * both.devices["husky"]["offload_share"]) == 6
    for change, ratio in (({"network.phy.efficiency": 0.6}, 4), ({"network.phy.channel_width_mhz": 80}, 8)):
        one = cs.run(cs.with_changes(sc, change), "auction", seed=0)
        assert round(one.network["bytes_moved"] / busy.network["bytes_moved"]) == ratio


def test_congested_channel_ga_moves_a_sixth_of_jackals_stages_and_scores_like_the_baseline():
    import numpy as np

    ga = cs.run("congested-channel", "ga", seed=0, trace=True)
    # "the GA moves about a sixth of Jackal's stages to Husky and Spot over a channel on air 17 %
    # of the time, and scores like the Baseline (21.4 / 13.0 / 10.5 %)"
    mine = [r for r in ga.trace if r["host"] == "jackal" and r["outcome"] == "done"]
    moved = sum(r["executor"] != "jackal" for r in mine) / len(mine)
    assert 0.14 < moved < 0.18
    assert round(100 * float(np.mean(ga.timeline["channel"]["utilisation"]))) == 17
    assert _pct(ga) == [21.4, 13.0, 10.5]


def test_spot_follows_its_patrol_trace_out_of_range_and_back():
    s = cs.run("spot-patrol-trace", "auction", seed=0, trace=True)
    _conserved(s)
    # "out of range at 52 s, back at 58 s, out at 63 s, back at 69 s; then out from 75 s to
    # 172 s ..., and flapping once more at the first stop on the way home (184-200 s)"
    radio = [(round(t), k) for t, d, k in s.events if d == "spot"]
    assert radio[:6] == [(52, "leave:out-of-range"), (58, "join:in-range"), (63, "leave:out-of-range"),
                         (69, "join:in-range"), (75, "leave:out-of-range"), (172, "join:in-range")]
    assert all(184 <= t <= 200 for t, _ in radio[6:]) and radio[-1][1] == "join:in-range"
    # "while Spot is out of range (75-172 s) none of its stages runs elsewhere and none of the
    # others' runs on Spot"
    done = [r for r in s.trace if r["outcome"] == "done" and 76.0 < r["t_start"] < 172.0]
    assert not [r for r in done if (r["host"] == "spot") != (r["executor"] == "spot")]
    assert any(r["host"] == "spot" for r in done)  # Spot kept working, on its own
    # "the auction gains little here ...: 23 / 12 / 10 % success against 20 / 14 / 11 % under
    # the local Baseline"
    assert [round(100 * s.success(r)) for r in ("husky", "jackal", "spot")] == [23, 12, 10]
    local = cs.run("spot-patrol-trace", "local", seed=0)
    assert [round(100 * local.success(r)) for r in ("husky", "jackal", "spot")] == [20, 14, 11]
