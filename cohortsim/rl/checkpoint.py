"""Policy checkpoints: plain state dicts plus a JSON card, written atomically.

A policy folder holds ``actor.pt`` (and ``critic.pt`` when present) and ``card.json``: schema
version, observation spec, the profiles the policy was trained with, the scenario, phases,
updates, seed, held-out metrics and the command that made it. Loading refuses, with one line
naming the field, a card whose schema version or observation spec does not fit this cohortsim.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import torch
from pydantic import Field

from cohortsim.config.documents import Document, read_document
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.rl.networks import Critic, SharedActor
from cohortsim.rl.spec import actor_fields

CARD_SCHEMA_VERSION = 1


class PolicyCard(Document):
    """``card.json`` of a policy folder: what the policy needs to be loaded (required), and how
    it was made (written by ``cohortsim train``; optional for a policy built by hand)."""

    schema_version: Literal[1]
    observation_fields: list[str]
    hidden: int
    clock_period_s: float | None = Field(default=None, gt=0)
    """A policy that sees the clock's phase in this period (a what-if: ``rl.spec.CLOCK_FIELDS``)."""
    profiles: list[str]
    """The device profiles the policy was trained with, by slot."""
    phases: list[Literal["A", "B", "C"]] = []
    cohortsim_version: str | None = None
    scenario: str | None = None
    protocol_offer: Literal["device", "processor"] | None = None
    scenario_fingerprint: str | None = None
    slots: list[str] | None = None
    updates: int | None = None
    episodes: int | None = None
    seed: int | None = None
    settings: dict[str, Any] | None = None
    eval_seeds: list[int] | None = None
    eval_duration_s: float | None = None
    held_out: dict[str, Any] | None = None
    """Held-out metrics per phase (agreement, success, losses)."""
    command: str | None = None
    written: str | None = None
    in_progress: bool | None = None
    """True on a checkpoint written before training finished."""


def save_policy(folder: Path, actor: SharedActor, card: dict[str, Any],
                critic: Critic | None = None, extra: dict[str, bytes] | None = None) -> Path:
    """Write the policy to ``folder`` (replacing it only once everything is written).

    ``extra`` maps file names to contents written alongside (training state, logs, figures),
    so a checkpoint is swapped in as a whole or not at all."""
    folder = Path(folder)
    full = dict(card, schema_version=CARD_SCHEMA_VERSION,
                observation_fields=list(actor_fields(card.get("clock_period_s"))), hidden=actor.mu[0].out_features)
    if actor.mu[0].in_features != len(full["observation_fields"]):
        raise ValueError(f"the actor takes {actor.mu[0].in_features} fields, the card names "
                         f"{len(full['observation_fields'])}")
    PolicyCard.model_validate(full)  # a card that could not be read back is a bug: fail here
    tmp = atomic.new_folder_beside(folder)
    torch.save(actor.state_dict(), tmp / "actor.pt")
    if critic is not None:
        torch.save(critic.state_dict(), tmp / "critic.pt")
    for name, data in (extra or {}).items():
        (tmp / name).write_bytes(data)
    (tmp / "card.json").write_text(json.dumps(full, indent=2) + "\n", encoding="utf-8")
    atomic.swap_in(tmp, folder)
    return folder


def load_policy(folder: Path) -> tuple[SharedActor, dict[str, Any]]:
    """The actor and its card; ConfigError (exit 2 in the CLI) when it does not fit."""
    folder = Path(folder)
    card_path = folder / "card.json"
    if not card_path.is_file():
        raise ConfigError([f"policy {folder}: no card.json (not a cohortsim policy folder)"])
    try:
        card = json.loads(card_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ConfigError([f"{card_path}: not JSON"]) from None
    read_document(PolicyCard, card, str(card_path), what="policy card",
                  version_field="schema_version", version=CARD_SCHEMA_VERSION)
    fields = actor_fields(card.get("clock_period_s"))
    if card.get("observation_fields") != list(fields):
        raise ConfigError([f"{card_path}: observation_fields do not match this cohortsim's "
                           f"observation spec ({len(fields)} fields)"])
    actor = SharedActor(len(fields), hidden=int(card.get("hidden", 64)))
    weights = folder / "actor.pt"
    if not weights.is_file():
        raise ConfigError([f"policy {folder}: actor.pt {'is not a file' if weights.exists() else 'missing'}"])
    try:
        state = torch.load(weights, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises UnpicklingError, EOFError, RuntimeError, ...
        # (never suggest weights_only=False, as torch's own message does: that would run the file)
        raise ConfigError([f"policy {folder}: actor.pt is not a torch weights file "
                           f"({exc.__class__.__name__}{', empty' if weights.stat().st_size == 0 else ''})"]) from None
    try:
        actor.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError, AttributeError) as exc:
        raise ConfigError([f"policy {folder}: actor.pt does not fit this actor ({exc.__class__.__name__})"]) from None
    actor.eval()
    return actor, card
