"""The teaching scenarios run end to end, conserve frames and show what their comments promise,
claim by claim, at the default seed."""

from __future__ import annotations

import math

import pytest

import cohortsim as cs
from cohortsim.kernel.telemetry import TELEMETRY_COLUMNS
from cohortsim.kernel.trace import ListSink
from cohortsim.kernel.world import World

pytestmark = pytest.mark.heavy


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
    # the open field: "loses its link only once, for 4 s, and its success rises 14.6 -> 20.0 %"
    open_field = cs.run(cs.with_changes(sc, {"network.path_loss.exponent": 2.5}), "auction", seed=0)
    ranges = [(t, k) for t, d, k in open_field.events if "range" in k]
    assert [k for _, k in ranges] == ["leave:out-of-range", "join:in-range"] and ranges[1][0] - ranges[0][0] == 4.0
    assert round(100 * s.success("spot"), 1) == 14.6 and round(100 * open_field.success("spot"), 1) == 20.0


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
    # "Its own frames in flight fail (6 at seed 0)"; "at seed 0 it holds none [for others] at
    # that instant, since its stages for others last milliseconds"
    assert sum(p["failed"] for p in s.hosts["jackal"]["pipelines"].values()) == 6
    assert [r for r in s.trace if r["outcome"] == "lost"] == []
    assert sum(p["reauctions"] for h in s.hosts.values() for p in h["pipelines"].values()) == 0
    theirs = [r for r in s.trace if r["executor"] == "jackal" and r["host"] != "jackal"]
    assert max(r["t_end"] for r in theirs) < cutoff and sum(cutoff - 60 < r["t_start"] for r in theirs) > 100
    # the laptop "starts winning offloaded stages" from its join on
    assert min(r["t_start"] for r in s.trace if r["executor"] == "laptop") >= 1800.0


def _pct(s: cs.Summary) -> list[float]:
    return [round(100 * s.success(r), 1) for r in ("husky", "jackal", "spot")]


def test_congested_channel_makes_offloading_stop_paying():
    sc = cs.load_scenario("congested-channel")
    busy = cs.run(sc, "auction", seed=0)
    clear = cs.run("paper-3robots", "auction", seed=0, duration_s=sc.duration_s)
    _conserved(busy)
    # "bytes_moved falls to about 1/280 of paper-3robots' and the offload shares drop"
    assert 250 < clear.network["bytes_moved"] / busy.network["bytes_moved"] < 310
    for robot in ("husky", "jackal", "spot"):
        assert busy.devices[robot]["offload_share"] < clear.devices[robot]["offload_share"]
    # "Spot ... loses the most success"
    drops = {r: clear.success(r) - busy.success(r) for r in ("husky", "jackal", "spot")}
    assert max(drops, key=drops.get) == "spot"
    # "the auction lands at about the local Baseline (18 / 8.5 / 8.5 % against 20 / 8 / 8 %)"
    assert _pct(busy) == [18.0, 8.5, 8.5]
    assert [round(v) for v in _pct(cs.run(sc, "local", seed=0))] == [20, 8, 8]
    # "With --set protocol.offer=processor ...: 98 / 92 / 80 %"
    cpu = cs.run(cs.with_changes(sc, {"protocol.offer": "processor"}), "auction", seed=0)
    assert [round(v) for v in _pct(cpu)] == [98, 92, 80]
    # "widen the channel and clear the air together: 114 times the bytes ..., every offload share
    # rises (Husky's doubles) ... (23 / 20 / 19 %)"; "either change alone moves 20 or 41 times"
    both = cs.run(cs.with_changes(sc, {"network.phy.channel_width_mhz": 80, "network.phy.efficiency": 0.6}),
                  "auction", seed=0)
    assert round(both.network["bytes_moved"] / busy.network["bytes_moved"]) == 114
    assert [round(v) for v in _pct(both)] == [23, 20, 19]
    assert all(both.devices[r]["offload_share"] > busy.devices[r]["offload_share"] for r in ("husky", "jackal", "spot"))
    assert both.devices["husky"]["offload_share"] > 1.9 * busy.devices["husky"]["offload_share"]
    for change, ratio in (({"network.phy.efficiency": 0.6}, 20), ({"network.phy.channel_width_mhz": 80}, 41)):
        one = cs.run(cs.with_changes(sc, change), "auction", seed=0)
        assert round(one.network["bytes_moved"] / busy.network["bytes_moved"]) == ratio


@pytest.mark.torch
def test_congested_channel_ga_and_rl_score_otherwise_and_the_channel_shows_why():
    import numpy as np

    sc = cs.load_scenario("congested-channel")
    ga = cs.run(sc, "ga", seed=0, trace=True)
    # "the GA moves about a tenth of Jackal's stages to Husky and Spot over a channel on air 58 %
    # of the time: ... (14 / 30 / 11 %)"
    mine = [r for r in ga.trace if r["host"] == "jackal" and r["outcome"] == "done"]
    moved = sum(r["executor"] != "jackal" for r in mine) / len(mine)
    assert 0.08 < moved < 0.12
    assert round(100 * float(np.mean(ga.timeline["channel"]["utilisation"]))) == 58
    assert [round(v) for v in _pct(ga)] == [14, 30, 11]
    # "the RL policy sends Husky's and Spot's SAM stages to Jackal. The channel is then on air 94 %
    # or more of every bin, with more airtime queued than the 1.8 s budget in most bins ... (64 / 2 / 48 %)"
    rl = cs.run(sc, "rl", seed=0, trace=True)
    sam_out = [r["executor"] for r in rl.trace if r["host"] in ("husky", "spot") and r["pipeline"] == "sam"
               and r["outcome"] == "done" and r["executor"] != r["host"]]
    assert sam_out.count("jackal") > 0.9 * len(sam_out) > 0
    ch = rl.timeline["channel"]
    assert round(100 * min(ch["utilisation"])) == 94
    assert np.mean(np.array(ch["queued_airtime_mean_s"]) > 1.8) > 0.5
    assert [round(v) for v in _pct(rl)] == [64, 2, 48]
    # "... so those SAM frames miss; but ... CLIP ... meets its goal"
    for robot in ("husky", "spot"):
        pipes = rl.hosts[robot]["pipelines"]
        assert pipes["sam"]["success_rate"] < 0.1 < 0.6 < pipes["clip"]["success_rate"]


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
    # "Husky and Jackal ... 44 and 43 % success against 20 and 9 % under the local Baseline;
    # Spot reaches 13 % against 8 %"
    assert [round(100 * s.success(r)) for r in ("husky", "jackal", "spot")] == [44, 43, 13]
    local = cs.run("spot-patrol-trace", "local", seed=0)
    assert [round(100 * local.success(r)) for r in ("husky", "jackal", "spot")] == [20, 9, 8]
