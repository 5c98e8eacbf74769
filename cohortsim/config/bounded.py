"""YAML and data files read within bounds: a small file cannot make a reader hang.

- only regular files are read (a FIFO or a device would block for ever), up to ``MAX_BYTES``;
- a document whose aliases expand to more than ``MAX_NODES`` nodes is refused (a 400-byte
  "billion laughs" file expands to 10^9: PyYAML shares the aliased objects, but validating or
  printing them walks every copy);
- a key given twice in one mapping is an error, not a silent "the last one wins".
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from cohortsim.core.errors import ConfigError

MAX_BYTES = 8 * 1024 * 1024
"""The largest YAML or JSON input read (8 MiB: a fleet of thousands of devices is far smaller)."""
MAX_NODES = 200_000
"""The most nodes a YAML document may hold once its aliases are expanded."""


def read_text(path: Path, limit: int = MAX_BYTES) -> str:
    """The UTF-8 text of the regular file ``path`` (at most ``limit`` bytes), or a one-line
    ConfigError that names the file."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except (OSError, ValueError) as exc:  # no permission, a NUL in the name, ...
        raise ConfigError([f"cannot read {path}: {getattr(exc, 'strerror', None) or type(exc).__name__}"]) from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError([f"cannot read {path}: Is a directory"])
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError([f"cannot read {path}: not a regular file"])
    if info.st_size > limit:
        raise ConfigError([f"cannot read {path}: {info.st_size / 2**20:.1f} MiB, more than the "
                           f"{limit / 2**20:.0f} MiB an input file may have"])
    try:
        with open(path, "rb") as fh:
            data = fh.read()  # a regular file ends (a FIFO or /dev/zero was refused above)
    except OSError as exc:
        raise ConfigError([f"cannot read {path}: {exc.strerror or type(exc).__name__}"]) from None
    if len(data) > limit:  # it grew after the stat
        raise ConfigError([f"cannot read {path}: more than the {limit / 2**20:.0f} MiB an input file may have"])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError([f"cannot read {path}: not UTF-8 text"]) from None


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing duplicate keys and documents that expand too far."""

    def compose_document(self) -> Node | None:
        node = super().compose_document()
        if node is not None:
            _check_expansion(node)
        return node

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, Node] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class reports it
                break
            if first is not None:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}, first given at line {first.start_mark.line + 1}",
                    key_node.start_mark)
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: Node) -> None:
    """Refuse a node graph whose tree (aliases expanded) has more than MAX_NODES nodes. Each
    node's expanded size is computed once, so the check costs the graph's size, not the tree's."""
    size: dict[int, int] = {}
    open_: set[int] = set()  # nodes whose children are being sized: meeting one again is a cycle
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        if id(node) in size:
            continue
        if isinstance(node, SequenceNode):
            children = list(node.value)
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            size[id(node)] = 1
            continue
        if not children_done:
            if id(node) in open_:
                raise yaml.composer.ComposerError(None, None, "an alias refers to a node that holds it: "
                                                  "a recursive document", node.start_mark)
            open_.add(id(node))
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in size)
            continue
        open_.discard(id(node))
        total = 1 + sum(size[id(c)] for c in children)
        if total > MAX_NODES:
            mark = node.start_mark
            raise yaml.composer.ComposerError(
                None, None, f"the aliases expand to more than {MAX_NODES:,} values", mark)
        size[id(node)] = total


def load_yaml(text: str) -> Any:
    """``yaml.safe_load`` within the bounds above (raises ``yaml.YAMLError``)."""
    return yaml.load(text, Loader=_BoundedLoader)  # noqa: S506 - a SafeLoader subclass
