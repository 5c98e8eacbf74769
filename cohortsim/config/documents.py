"""The files cohortsim writes and reads back (summaries, QoS baselines, policy cards, dataset
headers, sweep rows) as pydantic models: one typed definition per file, its JSON Schema
(``cohortsim schema NAME``), and one reader that refuses, in one line, a file of another
schema version or a malformed one."""

from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from cohortsim.core.errors import ConfigError, format_validation_error


class Document(BaseModel):
    """Base of every output document: unknown keys are an error, so a typo cannot pass."""

    model_config = ConfigDict(extra="forbid")


D = TypeVar("D", bound=BaseModel)


def read_document(model: type[D], data: Any, source: str, *, what: str, version_field: str,
                  version: int) -> D:
    """``data`` as a ``model``. ConfigError (exit 2 in the CLI) when it is not a mapping, is of
    another schema version, or does not fit the model (one line per problem, with its path)."""
    if not isinstance(data, dict):
        raise ConfigError([f"{source}: not a {what} (expected a JSON object)"])
    got = data.get(version_field)
    if got != version:
        raise ConfigError([f"{source}: {version_field} {got!r} is not {version}, the version this "
                           f"cohortsim reads: a {what} written by another version"])
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, data), source=source) from None
