"""The files a training run keeps beside its policy: ``train_state.pt`` and the CSV logs.

``train_state.pt`` holds plain state dicts (networks, normalisers, optimisers, duals, RNG
states) and the run's place (phase, update, episode) and log. ``read_state`` refuses, in one
line each, a missing or unreadable file, another state version, and a run made with other
settings, so ``--resume`` continues only the run it was given.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import torch

from cohortsim.core.errors import ConfigError

STATE_VERSION = 3  # 3: cost critics, PID duals, the kept (best-feasible) actor
STATE_FILE = "train_state.pt"


def csv_bytes(rows: list[dict[str, Any]]) -> bytes:
    """Rows as CSV: the union of their columns in order of appearance, floats to 9 digits."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue().encode()


def state_bytes(state: dict[str, Any]) -> bytes:
    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


def read_state(out: Path, identity: dict[str, Any]) -> dict[str, Any]:
    """The training state in ``out``, checked against the settings' ``identity``."""
    path = out / STATE_FILE
    if not path.is_file():
        raise ConfigError([f"--resume: no {STATE_FILE} in {out}"])
    try:
        st = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
        raise ConfigError([f"--resume: {path} is not a training state ({exc.__class__.__name__})"]) from None
    if st.get("state_version") != STATE_VERSION:
        raise ConfigError([f"--resume: {path}: state_version {st.get('state_version')!r} is not {STATE_VERSION}"])
    if st["identity"] != identity:
        diff = sorted(k for k in set(st["identity"]) | set(identity) if st["identity"].get(k) != identity.get(k))
        raise ConfigError([f"--resume: the run in {out} was made with different settings ({', '.join(diff)})"])
    return st


def read_log(st: dict[str, Any], out: Path) -> list[dict[str, Any]]:
    """The Phase C log the state ``st`` continues: kept in the state itself (exact), or, for a
    state written before the log was kept in it, the first rows of ``out/log.csv``."""
    log_path = out / "log.csv"
    log: list[dict[str, Any]] = []
    if "log" in st:
        log = [dict(r) for r in st["log"]]
    elif log_path.is_file():
        with log_path.open(newline="") as f:
            rows = list(csv.DictReader(f))[: int(st["log_len"])]
        log = [{k: _num(v, log_path, n, k) for k, v in r.items()} for n, r in enumerate(rows, start=2)]
    if len(log) != int(st["log_len"]):
        raise ConfigError([f"--resume: {log_path} has fewer rows than the training state"])
    return log


def _num(v: str, path: Path, line: int, column: str) -> int | float:
    """A log.csv cell as the number it was; anything else means the file was edited."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError([f"--resume: {path}: line {line}, {column}: {str(v)[:20]!r} is not a number "
                           "(the log was edited; train afresh with --force)"]) from None
    return int(f) if f.is_integer() and "." not in v and "e" not in v.lower() else f
