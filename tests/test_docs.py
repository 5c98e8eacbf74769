"""The README and the pages under docs/ stay true to the code: every relative link points at a
file that exists, every ``cohortsim`` command in a code block parses against the CLI (its
command, its options and their values), the bundled sweep shown in docs/sweeps.md is the file,
and the README stays a front door."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import typer

# typer 0.29 parses with its own copy of click: its context and errors are that copy's classes
from typer._click import Context, exceptions

from cohortsim.cli import _register, app
from tests.paths import ROOT
from tests.tutorials import blocks

PAGES = [ROOT / "README.md", ROOT / "policies" / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
SHELL_END = re.compile(r"\s(?:>|>>|\||&&|;|2>&1)\s.*$|\s#.*$")


def _name(page: Path) -> str:
    return str(page.relative_to(ROOT))


def commands(page: Path) -> list[tuple[int, list[str]]]:
    """Each ``cohortsim ...`` line of the page's code blocks, continuations joined, with the
    shell around it (a redirect, a pipe, a comment) cut off."""
    found = []
    for b in blocks(page):
        if b.lang not in ("", "sh", "bash", "console"):
            continue
        text = b.code.replace("\\\n", " ")
        for k, line in enumerate(text.splitlines()):
            line = line.strip().removeprefix("$ ")
            if not line.startswith("cohortsim "):
                continue
            found.append((b.line + k + 1, shlex.split(SHELL_END.sub("", " " + line).strip())[1:]))
    return found


def parse(args: list[str]) -> None:
    """Parse ``cohortsim ARGS`` as the CLI would, down to the subcommand's options and their
    types, without running anything."""
    _register()  # the commands register on import, as main() does
    root = typer.main.get_command(app)
    if not args or args[0].startswith("-"):  # the root's own options (--version, --help)
        try:
            root.make_context("cohortsim", list(args), resilient_parsing=False)
        except typer.Exit:
            pass
        return
    parent = Context(root, info_name="cohortsim")
    sub = root.get_command(parent, args[0])
    if sub is None:
        raise exceptions.UsageError(f"no command {args[0]!r}")
    try:
        sub.make_context(args[0], list(args[1:]), parent=parent)
    except typer.Exit:  # --help parses, prints and exits 0
        pass


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_every_relative_link_resolves(page: Path):
    broken = []
    for target in LINK.findall(page.read_text(encoding="utf-8")):
        if "://" in target or target.startswith("mailto:"):
            continue
        if not (page.parent / target).exists():
            broken.append(target)
    assert not broken, f"{_name(page)}: broken links {broken}"


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_every_cohortsim_command_in_a_code_block_parses(page: Path):
    bad = []
    for line, args in commands(page):
        try:
            parse(args)
        except exceptions.ClickException as exc:
            bad.append(f"{_name(page)}:{line}: cohortsim {shlex.join(args)}: {exc}")
    assert not bad, "\n".join(bad)


def test_the_docs_show_commands_at_all():
    """The check above must have something to check: a page of commands it fails to find would
    pass it vacuously."""
    counted = {_name(p): len(commands(p)) for p in PAGES}
    assert counted["README.md"] >= 6
    assert counted["docs/cli.md"] >= 15
    assert sum(counted.values()) >= 60


def test_a_wrong_option_is_caught():
    with pytest.raises(exceptions.NoSuchOption):
        parse(["compare", "--seed", "3"])
    with pytest.raises(typer.BadParameter):
        parse(["compare", "--jobs", "0"])
    with pytest.raises(exceptions.UsageError):
        parse(["comapre"])


def test_the_sweep_shown_is_the_bundled_file():
    page = ROOT / "docs" / "sweeps.md"
    shown = next(b.code for b in blocks(page) if b.lang == "yaml")
    bundled = (ROOT / "sweeps" / "jackal-battery.yaml").read_text(encoding="utf-8")
    assert shown == "".join(line for line in bundled.splitlines(keepends=True) if not line.startswith("#"))


def test_the_readme_is_a_front_door():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    for section in ("## Set-up", "## Quick start", "## What a result means", "## Concepts", "## Documentation"):
        assert section in text, section
    linked = set(LINK.findall(text))
    for page in sorted((ROOT / "docs").glob("*.md")):
        if page.name == "mutation-survivors.md":  # a reference behind docs/testing.md, for contributors
            continue
        assert f"docs/{page.name}" in linked, f"the README does not link docs/{page.name}"
