"""Offline data collection: D = {(o, a, m, robot_id, c, winner, reward terms, done)}."""

from __future__ import annotations

import json

import numpy as np

import cohortsim as cs
from cohortsim.metrics.summary import summarize
from cohortsim.protocol.observation import OBS_DIM
from cohortsim.protocol.registry import make_scheduler
from cohortsim.rl.dataset import (
    RecordingScheduler,
    chain_ids,
    load,
    split_by_chain,
    valid_rows,
    winner_weights,
)
from cohortsim.rl.spec import AGENT_FIELDS, LOCAL_DIM
from tests.clirun import run_cli
from tests.paths import ROOT


def test_recording_does_not_change_the_run():
    sc = cs.with_changes(cs.load_scenario("paper-3robots"), {"duration_s": 60.0})
    plain = cs.World(sc, "auction", seed=2)
    plain.run()
    rec = RecordingScheduler(make_scheduler("auction"))
    logged = cs.World(sc, rec, seed=2)
    logged.run()
    a, b = summarize(plain).to_dict(), summarize(logged).to_dict()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert len(rec.rows) == b["network"]["auctions"]


def test_collect_writes_a_dataset_whose_rows_follow_the_auction(tmp_path):
    out = tmp_path / "d.npz"
    p = run_cli("collect", "--seeds", "2", "--duration", "60", "--out", str(out))
    assert p.returncode == 0, p.stderr
    head, a = load(out)
    assert head["observation_fields"] == list(AGENT_FIELDS) and head["seeds"] == [0, 1]
    assert [s["id"] for s in head["slots"]] == ["husky", "jackal", "spot"]
    n = len(a["winner"])
    assert a["obs"].shape == (n, 3, len(AGENT_FIELDS)) and a["mask"].shape == (n, 3)
    # the logged action of every available bidder is a clipped bid; the winner is their argmin
    bids = np.where(a["mask"], a["bids"], np.inf)
    assert np.all((a["bids"][a["mask"]] >= 0) & (a["bids"][a["mask"]] <= 400))
    best = bids.min(axis=1)
    assert np.all(bids[np.arange(n), a["winner"]] == best)
    assert np.all(a["mask"][np.arange(n), a["winner"]])
    assert np.array_equal(a["c"], a["obs"][np.arange(n), a["winner"], LOCAL_DIM:OBS_DIM])
    # every resolved chain has exactly one done row, on its last decision
    chains = chain_ids(a)
    done_chains = chains[a["done"]]
    assert len(done_chains) == len(set(done_chains.tolist()))
    v = valid_rows(a)
    assert 0.9 < v.mean() <= 1.0


def test_split_by_chain_and_class_balancing():
    rng = np.random.default_rng(0)
    a = {"seed": np.repeat([0, 1], 300), "frame_id": np.tile(np.repeat(np.arange(100), 3), 2)}
    train, val = split_by_chain(a, validation=0.25, seed=3)
    chains = chain_ids(a)
    assert not set(chains[train].tolist()) & set(chains[val].tolist())
    assert abs(val.mean() - 0.25) < 0.02
    winner = rng.choice(3, size=600, p=[0.7, 0.2, 0.1])
    w = winner_weights(winner, 3)
    assert np.isclose(w.mean(), 1.0)
    per_class = [w[winner == k].sum() for k in range(3)]
    assert np.allclose(per_class, per_class[0])  # every winner class carries the same weight


def test_collect_refuses_a_scheduler_that_does_not_bid(tmp_path):
    p = run_cli("collect", "--scheduler", "local", "--out", str(tmp_path / "x.npz"))
    assert p.returncode == 2 and "does not bid" in p.stderr
    assert not (tmp_path / "x.npz").exists()


def test_collect_passes_the_schedulers_options_and_records_them(tmp_path):
    """`collect -o KEY=VALUE`, as `run` has it: here the time-sharing plugin's queue rule, whose
    dataset a policy that sees the clock learns from (docs/rl-training.md)."""
    plugins = ROOT / "examples" / "plugins"
    out = tmp_path / "turns.npz"
    p = run_cli("collect", "--scheduler", "time_sharing:TimeSharing", "-o", "max_queue=8",
                "-o", "follow_input=true", "--duration", "60", "--out", out, cwd=plugins)
    assert p.returncode == 0, p.stderr
    head, a = load(out)
    assert head["scheduler"] == "time_sharing:TimeSharing"
    assert head["scheduler_options"] == {"max_queue": 8, "follow_input": True}
    assert np.any(a["winner"] != 0)  # some CLIP vision frames went to the turn's sink
    p = run_cli("collect", "--scheduler", "time_sharing:TimeSharing", "-o", "max_queue",
                "--out", tmp_path / "bad.npz", cwd=plugins)
    assert p.returncode == 2 and "--option must be KEY=VALUE (got 'max_queue')" in p.stderr
    assert not (tmp_path / "bad.npz").exists()
