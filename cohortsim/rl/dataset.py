"""Offline data collection for the RL trainer (paper section IV-A, "Data collection").

A :class:`RecordingScheduler` wraps a bid-based scheduler (the auction) and logs every stage
decision as D = {(o_t^i, a_t^i, m_t, robot_id, c_t, winner, reward terms, done)}: the
observation and bid of every device slot, the availability mask, the winner, the stage
context, and, once the stage and the frame finish, the stage's timings and the chain's outcome.
Rows are in the fleet's decision order; once attached to its world (``attach``) each row also
carries the team reward's terms (``rl.reward``) of the interval up to the next decision:
successes, misses (drops included) and compute energy per device slot. Behaviour cloning reads
a frame's chain (``frame_id``); the value fit of Phase B reads the stream.

Files are ``.npz`` with a JSON ``header`` entry (observation spec, slots, scenario, seed,
scheduler, cohortsim version). Preprocessing (``split_by_chain``, ``winner_weights``,
``valid_rows``) follows the paper: filtering, a train/validation split by chain, class
balancing of winners.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from cohortsim.config.documents import Document, read_document
from cohortsim.config.fingerprint import fingerprint
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.core.version import __version__
from cohortsim.kernel.world import World
from cohortsim.protocol.auction import BID_MAX, clip_bid, winner_index
from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.observation import C_FIELDS, OBS_DIM, BidderView
from cohortsim.protocol.registry import make_scheduler
from cohortsim.protocol.request import StageRequest
from cohortsim.rl.reward import TeamReward
from cohortsim.rl.spec import AGENT_DIM, AGENT_FIELDS, LOCAL_DIM, agent_vector

DATASET_VERSION = 2
STAGE_COLUMNS = ("t_end", "queue_wait_s", "service_s", "transfer_s", "deadline_met")


class RecordingScheduler(Scheduler):
    """Delegates every decision to ``inner`` (which must implement ``bids``) and logs it."""

    name = "recording"

    def __init__(self, inner: Scheduler) -> None:
        self.inner = inner
        self.name = inner.name  # the run is still the inner scheduler's run
        self.rows: list[dict[str, Any]] = []
        self._open: dict[tuple[int, int], int] = {}  # (frame, stage) -> last decision row
        self._chains: dict[int, list[int]] = {}
        self.reward: TeamReward | None = None

    def attach(self, world: Any) -> None:
        """Record the team reward's terms of ``world`` (call once the world is built)."""
        self.reward = TeamReward(world)

    def _credit(self) -> None:
        if self.reward is not None and self.rows:
            ok, miss, per_dev, _, _ = self.reward.drain()
            self.rows[-1].update(successes=ok, misses=miss, energy_j=np.array(per_dev))

    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        self.inner.start(ctx)
        self.slots = len(ctx.fleet)

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]) -> int:
        self._credit()
        bids = list(self.inner.bids(request, bidders))
        win = winner_index(bids)
        n = self.slots
        obs = np.zeros((n, AGENT_DIM), dtype=np.float32)
        act = np.full(n, np.nan, dtype=np.float32)
        mask = np.zeros(n, dtype=bool)
        for b, bid in zip(bidders, bids, strict=True):
            i = b.device.index
            agent_vector(b, obs[i])
            act[i] = clip_bid(bid)
            mask[i] = True
        row = {"obs": obs, "bids": act, "mask": mask, "winner": bidders[win].device.index,
               "host": request.host.index, "frame_id": request.frame_id,
               "stage_index": request.stage_index, "chain_length": request.chain_length,
               "c": obs[bidders[win].device.index, LOCAL_DIM:OBS_DIM].copy(),
               "time_s": request.now}
        k = len(self.rows)
        self.rows.append(row)
        self._open[(request.frame_id, request.stage_index)] = k
        self._chains.setdefault(request.frame_id, []).append(k)
        return win

    def on_stage_done(self, record: dict[str, Any]) -> None:
        k = self._open.pop((record["frame_id"], record["stage_index"]), None)
        if k is not None:
            self.rows[k].update({c: record[c] for c in STAGE_COLUMNS})

    def on_frame_done(self, outcome: dict[str, Any]) -> None:
        rows = self._chains.pop(outcome["frame_id"], None)
        if not rows:
            return
        for k in rows:
            self.rows[k]["success"] = bool(outcome["success"])
            self.rows[k]["outcome"] = outcome["outcome"]
        self.rows[rows[-1]]["done"] = True

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as column arrays (rows of chains that never finished are kept, done=False).
        Call it once the run is over: the last row's reward terms are taken then."""
        self._credit()
        r = self.rows
        def col(key: str, default: Any, dtype: Any) -> np.ndarray:
            return np.array([x.get(key, default) for x in r], dtype=dtype)
        if not r:
            n = self.slots
            return {"obs": np.zeros((0, n, AGENT_DIM), np.float32), "bids": np.zeros((0, n), np.float32),
                    "mask": np.zeros((0, n), bool)}
        return {
            "obs": np.stack([x["obs"] for x in r]), "bids": np.stack([x["bids"] for x in r]),
            "mask": np.stack([x["mask"] for x in r]), "c": np.stack([x["c"] for x in r]),
            "winner": col("winner", -1, np.int16), "host": col("host", -1, np.int16),
            "frame_id": col("frame_id", -1, np.int64), "stage_index": col("stage_index", -1, np.int16),
            "chain_length": col("chain_length", 0, np.int16), "time_s": col("time_s", 0.0, np.float64),
            "t_end": col("t_end", np.nan, np.float64), "queue_wait_s": col("queue_wait_s", np.nan, np.float64),
            "service_s": col("service_s", np.nan, np.float64), "transfer_s": col("transfer_s", np.nan, np.float64),
            "deadline_met": col("deadline_met", False, bool), "success": col("success", False, bool),
            "done": col("done", False, bool),
            "successes": col("successes", 0, np.float64), "misses": col("misses", 0, np.float64),
            "energy_j": np.stack([x.get("energy_j", np.zeros(self.slots)) for x in r]),
        }


def collect_run(scenario: Any, scheduler: str, seed: int,
                options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """One recorded run of ``scheduler`` (a bid-based one, made with ``options``) on
    ``scenario``: (header, arrays)."""

    rec = RecordingScheduler(make_scheduler(scheduler, **(options or {})))
    world = World(scenario, rec, seed, base_dir=scenario.base_dir)
    rec.attach(world)
    world.run()
    return header(world, scheduler, seed, options), rec.arrays()


def header(world: Any, scheduler: str, seed: int, options: dict[str, Any] | None = None) -> dict[str, Any]:
    return {"dataset_version": DATASET_VERSION, "cohortsim_version": __version__,
            "observation_fields": list(AGENT_FIELDS), "context_fields": list(C_FIELDS),
            "slots": [{"id": d.id, "profile": d.profile.name, "role": d.role} for d in world.devices],
            "scenario": world.scenario.name, "scenario_fingerprint": fingerprint(world.scenario),
            "seed": seed, "scheduler": scheduler, "scheduler_options": dict(options or {}), "bid_max": BID_MAX,
            "protocol_offer": world.scenario.protocol.offer}


def save(path: Path, parts: list[tuple[dict[str, Any], dict[str, np.ndarray]]]) -> dict[str, Any]:
    """Concatenate per-seed logs (same slots) into one .npz with a JSON header; atomic."""
    heads = [h for h, _ in parts]
    slots = heads[0]["slots"]
    if any(h["slots"] != slots for h in heads):
        raise ValueError("every part of a dataset must have the same device slots")
    keys = parts[0][1].keys()
    data = {k: np.concatenate([a[k] for _, a in parts]) for k in keys}
    data["seed"] = np.concatenate([np.full(len(a["winner"]), h["seed"], np.int64) for h, a in parts])
    head = dict(heads[0], seeds=[h["seed"] for h in heads])
    head.pop("seed")
    DatasetHeader.model_validate(head)  # what load() will read back
    atomic.write_with(path, lambda tmp: np.savez_compressed(tmp, header=np.array(json.dumps(head)), **data),
                      suffix=".npz")
    return head


class Slot(Document):
    id: str
    profile: str
    role: Literal["host", "executor"]


class DatasetHeader(Document):
    """The JSON header of a dataset file (``cohortsim collect``): what the rows mean."""

    dataset_version: Literal[2]
    cohortsim_version: str
    observation_fields: list[str]
    context_fields: list[str]
    slots: list[Slot]
    scenario: str
    scenario_fingerprint: str
    seeds: list[int]
    scheduler: str
    scheduler_options: dict[str, Any] = {}
    """The options the scheduler was made with (``cohortsim collect -o``)."""
    bid_max: float
    protocol_offer: Literal["device", "processor"]


def load(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A dataset file: (header, arrays). ConfigError (one line) for a header of another
    dataset version or one that does not fit ``DatasetHeader``."""
    with np.load(path, allow_pickle=False) as z:
        head = json.loads(str(z["header"]))
        arrays = {k: z[k] for k in z.files if k != "header"}
    read_document(DatasetHeader, head, str(path), what="dataset", version_field="dataset_version",
                  version=DATASET_VERSION)
    return head, arrays


def for_training(file: str | None, slot_ids: list[str], scenario: Any, seeds: list[int], scratch: Path,
                 progress: Any = None) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The trainer's offline dataset: the file ``--dataset`` names, checked against this
    cohortsim's observation spec and the scenario's device slots, or, with no file, the
    auction's decisions on ``scenario`` at each of ``seeds``, saved through ``scratch`` (a
    temporary file, removed) so the arrays are exactly what a ``cohortsim collect`` file holds.
    ``progress(kind, info)`` hears of each collected seed."""
    if file:
        try:
            head, a = load(Path(file))
        except (OSError, ValueError, KeyError) as exc:
            raise ConfigError([f"--dataset: cannot read {file} ({exc})"]) from None
        if head.get("observation_fields") != list(AGENT_FIELDS):
            raise ConfigError(["--dataset: observation_fields do not match this cohortsim's spec"])
        if [x["id"] for x in head["slots"]] != slot_ids:
            raise ConfigError([f"--dataset: its device slots {[x['id'] for x in head['slots']]} "
                               f"are not the scenario's {slot_ids}"])
        return head, a
    parts = []
    for k, seed in enumerate(seeds):
        if progress is not None:
            progress("collect", {"seed": seed, "k": k, "of": len(seeds)})
        parts.append(collect_run(scenario, "auction", seed))
    save(scratch, parts)
    head, a = load(scratch)
    scratch.unlink()
    return head, a


def valid_rows(a: dict[str, np.ndarray]) -> np.ndarray:
    """Filtering: decisions whose stage finished and whose chain resolved, with >= 1 bidder."""
    finished = np.isfinite(a["t_end"])
    chains = chain_ids(a)
    resolved = np.isin(chains, chains[a["done"]])
    return finished & resolved & (a["mask"].sum(axis=1) >= 1)


def chain_ids(a: dict[str, np.ndarray]) -> np.ndarray:
    """One id per trajectory: a frame of one seed's run."""
    return a["seed"].astype(np.int64) * (1 << 32) + a["frame_id"]


def split_by_chain(a: dict[str, np.ndarray], validation: float = 0.2, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Row masks for train and validation; a chain (seed, frame) never straddles the split."""
    chains = chain_ids(a)
    uniq = np.unique(chains)
    rng = np.random.default_rng(seed)
    val = set(rng.choice(uniq, size=int(round(validation * len(uniq))), replace=False).tolist())
    in_val = np.isin(chains, np.array(sorted(val), dtype=np.int64))
    return ~in_val, in_val


def winner_weights(winner: np.ndarray, slots: int) -> np.ndarray:
    """Class balancing: weight each row by 1 / (frequency of its winner slot), mean 1."""
    counts = np.bincount(winner.astype(np.int64), minlength=slots).astype(np.float64)
    w = 1.0 / np.maximum(counts[winner.astype(np.int64)], 1.0)
    return w * (len(w) / w.sum()) if len(w) else w
