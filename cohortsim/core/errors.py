"""Configuration errors: one line per problem, each naming its YAML path."""

from __future__ import annotations

import difflib
import re
import reprlib
import typing
from collections.abc import Iterable, Sequence
from typing import Any

from pydantic import BaseModel, ValidationError

# Characters that ``str.splitlines`` breaks on: escaped so that one problem stays one line.
_LINE_BREAKS = {c: repr(chr(c))[1:-1] for c in
                (0x0A, 0x0B, 0x0C, 0x0D, 0x1C, 0x1D, 0x1E, 0x85, 0x2028, 0x2029)}


def one_line(text: str) -> str:
    """``text`` with line breaks escaped (``\\n``), so it prints as a single line."""
    return str(text).translate(_LINE_BREAKS)


class ConfigError(Exception):
    """Raised for any bad input; ``problems`` holds ``"path: message"`` lines."""

    def __init__(self, problems: Sequence[str], source: str | None = None) -> None:
        self.problems = [one_line(p) for p in problems]
        self.source = one_line(source) if source else source
        prefix = f"{self.source}: " if self.source else ""
        super().__init__("\n".join(prefix + p for p in self.problems))

    def __reduce__(self) -> tuple[type, tuple[list[str], str | None]]:
        # rebuilt from its parts: the default would pass the joined message back as
        # ``problems`` (one problem per character) when a worker process sends it here
        return type(self), (self.problems, self.source)


# Tags pydantic adds to the location of an error inside a discriminated union (mobility kinds,
# service-time distributions) or a wrapped validator; they are not YAML keys.
_TAGS = frozenset({"lognormal", "exponential", "deterministic", "empirical", "static",
                   "waypoints", "random_waypoint"})
_WRAPPERS = frozenset({"function-after", "function-before", "function-wrap", "function-plain"})
_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_NO_DATA = object()


def _key(part: object, first: bool) -> str:
    text = str(part)
    if _PLAIN_KEY.match(text):
        return text if first else "." + text
    return f"[{text!r}]"  # odd keys (spaces, dots, line breaks) stay unambiguous


def join_key(path: str, key: object) -> str:
    """``path.key``, or ``path['odd key']`` for a key that is not a plain word."""
    return path + _key(key, not path)


def member(items: Sequence[Any], i: int, first: bool = False) -> str:
    """A list element as a path step: ``.jackal`` for an element with a unique plain ``id``
    (or ``name``), the same step ``--set`` and sweeps take; ``[i]`` otherwise."""
    item = items[i]
    for field in ("id", "name"):
        label = item.get(field) if isinstance(item, dict) else getattr(item, field, None)
        if isinstance(label, str) and _PLAIN_KEY.match(label) and not label.lstrip("-").isdigit():
            same = sum(1 for x in items if (x.get(field) if isinstance(x, dict) else getattr(x, field, None)) == label)
            if same == 1:
                return label if first else "." + label
            break
    return f"[{i}]"


def format_loc(loc: Iterable[object], data: Any = _NO_DATA) -> str:
    """Render a pydantic location tuple as a YAML path: ``fleet.jackal.battery.capacity_wh``
    (``fleet[2].battery.capacity_wh`` without the data, or for a member without a unique id).

    With ``data`` (the validated input) the path is resolved against it, so a union tag is only
    dropped where it really is the tag of the mapping (a key literally named ``waypoints`` is
    kept) and integer mapping keys are told apart from list indices.
    """
    out = ""
    node, known, tag_skipped = data, data is not _NO_DATA, False
    for part in loc:
        if part == "[key]":  # pydantic's marker for an error in a mapping's key
            continue
        if known and isinstance(node, dict):
            if (not tag_skipped and part in _TAGS and node.get("kind") == part) or (
                    part in _WRAPPERS and part not in node):
                tag_skipped = True
                continue
            out += _key(part, not out)
            if part in node:
                node, tag_skipped = node[part], False
            else:
                known = False
            continue
        if known and isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            out += member(node, part, not out)
            node, tag_skipped = node[part], False
            continue
        # no data below here (pydantic names only elements that exist, so True would read the same)
        known = False
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAGS or part in _WRAPPERS:
            continue
        else:
            out += _key(part, not out)
    return out or "(top level)"


def _num(value: object) -> str:
    """A bound as written in YAML: ``0`` rather than ``0.0``."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _items(n: object) -> str:
    return f"{n} item" if n == 1 else f"{n} items"


def _chars(n: object) -> str:
    return f"{n} character" if n == 1 else f"{n} characters"


_MESSAGES = {
    "greater_than": lambda c: f"must be > {_num(c['gt'])}",
    "greater_than_equal": lambda c: f"must be >= {_num(c['ge'])}",
    "less_than": lambda c: f"must be < {_num(c['lt'])}",
    "less_than_equal": lambda c: f"must be <= {_num(c['le'])}",
    "finite_number": lambda c: "must be a finite number",
    "extra_forbidden": lambda c: "unknown key",
    "missing": lambda c: "required field is missing",
    "too_short": lambda c: f"must have at least {_items(c['min_length'])}",
    "too_long": lambda c: f"must have at most {_items(c['max_length'])}",
    "string_too_short": lambda c: ("must not be empty" if c["min_length"] == 1
                                   else f"must have at least {_chars(c['min_length'])}"),
    "string_too_long": lambda c: f"must have at most {_chars(c['max_length'])}",
    "string_pattern_mismatch": lambda c: f"must match the pattern {c['pattern']!r}",
    "literal_error": lambda c: f"must be {c['expected']}",
    "float_type": lambda c: "must be a number",
    "float_parsing": lambda c: "must be a number",
    "int_type": lambda c: "must be an integer",
    "int_parsing": lambda c: "must be an integer",
    "int_from_float": lambda c: "must be an integer",
    "bool_type": lambda c: "must be true or false",
    "bool_parsing": lambda c: "must be true or false",
    "string_type": lambda c: "must be a string",
    "list_type": lambda c: "must be a list",
    "dict_type": lambda c: "must be a mapping",
    "model_type": lambda c: "must be a mapping",
    "model_attributes_type": lambda c: "must be a mapping",
    "invalid_key": lambda c: "keys must be strings",
    "recursion_loop": lambda c: "refers to itself (recursive YAML alias)",
}


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The models an annotation can hold: through Optional, unions, lists, mappings, Annotated."""
    out, stack = [], [annotation]
    while stack:
        t = stack.pop()
        if isinstance(t, type) and issubclass(t, BaseModel):
            out.append(t)
        else:
            stack.extend(typing.get_args(t))
    return out


def fields_at(model: type[BaseModel], loc: Sequence[object]) -> list[str]:
    """The field names allowed at ``loc`` (a pydantic location, without its last step) under
    ``model``: what an unknown key there is compared against for a "did you mean"."""
    models = [model]
    for part in loc:
        if isinstance(part, int) or part in _TAGS or part in _WRAPPERS or part == "[key]":
            continue  # list indices, union tags and wrappers stay with the same models
        nxt = []
        for m in models:
            f = m.model_fields.get(part) if isinstance(part, str) else None
            if f is not None:
                nxt.extend(_models_in(f.annotation))
        if not nxt:
            return []
        models = nxt
    return sorted({f.alias or n for m in models for n, f in m.model_fields.items()})


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """``; did you mean 'closest'?`` for the known word closest to ``word``, or "" when none is
    close: the hint every "unknown ..." message ends with."""
    close = difflib.get_close_matches(word, list(known), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _did_you_mean(loc: Sequence[object], model: type[BaseModel] | None) -> str:
    key = loc[-1] if loc else None
    if model is None or not isinstance(key, str):
        return ""
    return did_you_mean(key, fields_at(model, loc[:-1]))


def _discriminator(ctx: dict) -> str:
    return str(ctx.get("discriminator", "kind")).strip("'\"")


_INPUT_NOT_SHOWN = frozenset({
    "missing", "extra_forbidden",  # there is no input, or the key is the input
    "recursion_loop",  # the input contains itself
    "union_tag_invalid", "union_tag_not_found",  # the message names the tag; the input is a mapping
})
"""Kinds of problem whose message does not end with ``(got <input>)``."""


def _short_repr() -> reprlib.Repr:
    """A repr that stops early: only inputs that print in 40 characters are shown at all."""
    r = reprlib.Repr()
    r.maxlevel, r.maxdict, r.maxlist, r.maxtuple, r.maxset = 3, 4, 4, 4, 4
    r.maxstring = r.maxother = r.maxlong = 41
    return r


_SHORT = _short_repr()


def format_validation_error(exc: ValidationError, data: Any = _NO_DATA,
                            model: type[BaseModel] | None = None) -> list[str]:
    """Turn a pydantic ``ValidationError`` into one ``path: message`` line per problem.

    ``data`` is the input that was validated; passing it makes the paths exact. With ``model``
    (the class validated against) an unknown key gets the closest field name as a hint.
    """
    lines = []
    for err in exc.errors():
        kind = err["type"]
        ctx = err.get("ctx") or {}
        loc = format_loc(err["loc"], data)
        show_input = kind not in _INPUT_NOT_SHOWN
        if kind == "union_tag_invalid":
            loc = f"{loc}.{_discriminator(ctx)}" if loc != "(top level)" else _discriminator(ctx)
            given = err.get("input")
            tag = given[_discriminator(ctx)] if isinstance(given, dict) and _discriminator(ctx) in given else ctx.get("tag")
            shown = repr(tag)
            shown = shown if len(shown) <= 40 else shown[:37] + "..."
            msg = f"unknown {_discriminator(ctx)} {shown} (expected one of {ctx.get('expected_tags')})"
        elif kind == "union_tag_not_found":
            loc = f"{loc}.{_discriminator(ctx)}" if loc != "(top level)" else _discriminator(ctx)
            msg = "required field is missing"
        elif kind in _MESSAGES:
            try:
                msg = _MESSAGES[kind](ctx)
            except (KeyError, IndexError, TypeError):
                msg = err["msg"]
            if kind == "extra_forbidden":
                msg += _did_you_mean(err["loc"], model)
        else:
            msg = err["msg"]
            if msg.startswith("Value error, "):
                msg = msg[len("Value error, "):]
                # a model check: the input is the whole mapping (a None here would be as false)
                show_input = False
            msg = msg[:1].lower() + msg[1:]
        if "[key]" in err["loc"]:
            msg = "key " + msg
        if show_input and "input" in err:
            shown = _SHORT.repr(err["input"])  # bounded: a huge (or alias-shared) input costs nothing
            if len(shown) <= 40 and "..." not in shown:
                msg += f" (got {shown})"
        lines.append(f"{loc}: {msg}")
    return lines
