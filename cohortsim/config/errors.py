"""Configuration errors: one line per problem, each naming its YAML path."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from pydantic import ValidationError


class ConfigError(Exception):
    """Raised for any bad input; ``problems`` holds ``"path: message"`` lines."""

    def __init__(self, problems: Sequence[str], source: str | None = None) -> None:
        self.problems = list(problems)
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__("\n".join(prefix + p for p in self.problems))


def format_loc(loc: Iterable[object]) -> str:
    """Render a pydantic location tuple as a YAML path: ``fleet[2].battery.capacity_wh``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = str(part)
            # pydantic adds the tag of a discriminated union to the path; it is not a YAML key.
            if text in {"lognormal", "exponential", "deterministic", "empirical", "static",
                        "waypoints", "random_waypoint", "function-after", "function-before"}:
                continue
            out += ("." if out else "") + text
    return out or "(top level)"


_MESSAGES = {
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "less_than_equal": "must be <= {le}",
    "extra_forbidden": "unknown key",
    "missing": "required field is missing",
    "too_short": "must have at least {min_length} item(s)",
    "too_long": "must have at most {max_length} item(s)",
}


def format_validation_error(exc: ValidationError) -> list[str]:
    """Turn a pydantic ``ValidationError`` into one ``path: message`` line per problem."""
    lines = []
    for err in exc.errors():
        template = _MESSAGES.get(err["type"])
        ctx = err.get("ctx") or {}
        if template is not None:
            try:
                msg = template.format(**ctx)
            except (KeyError, IndexError):
                msg = err["msg"]
        else:
            msg = err["msg"]
            if msg.startswith("Value error, "):
                msg = msg[len("Value error, "):]
            msg = msg[:1].lower() + msg[1:]
        if err["type"] not in ("missing", "extra_forbidden") and "input" in err:
            shown = repr(err["input"])
            if len(shown) <= 40:
                msg += f" (got {shown})"
        lines.append(f"{format_loc(err['loc'])}: {msg}")
    return lines
