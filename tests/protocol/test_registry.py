"""Scheduler lookup message by message: unknown names and options, targets that do not import or
are not schedulers, a plugin module that fails while importing, installed entry points, and
when the current folder joins the import path. Each message is compared whole."""

from __future__ import annotations

import sys
import textwrap

import pytest

import cohortsim as cs
from cohortsim.protocol import registry
from cohortsim.protocol.registry import SchedulerError, make_scheduler, resolve_scheduler


def _message(call) -> str:
    with pytest.raises(SchedulerError) as exc:
        call()
    return str(exc.value)


@pytest.mark.parametrize("name, message", [
    ("auctoin", "unknown scheduler 'auctoin' (known: auction, ga, local, rl); did you mean 'auction'?"),
    ("zzz", "unknown scheduler 'zzz' (known: auction, ga, local, rl)"),
    ("collections:OrderedDict", "'collections:OrderedDict' is not a cohortsim.schedulers.Scheduler subclass"),
    ("math:pi", "'math:pi' is not a cohortsim.schedulers.Scheduler subclass"),
    ("nosuchmod_xyz:X", "cannot import scheduler 'nosuchmod_xyz:X': No module named 'nosuchmod_xyz'"),
    # the first colon splits module from class: what follows is looked up whole
    ("cohortsim.schedulers.local:LocalScheduler:extra",
     "cannot import scheduler 'cohortsim.schedulers.local:LocalScheduler:extra': module "
     "'cohortsim.schedulers.local' has no attribute 'LocalScheduler:extra'"),
])
def test_a_name_that_is_not_a_scheduler_is_refused_in_one_line(name: str, message: str) -> None:
    assert _message(lambda: resolve_scheduler(name)) == message


@pytest.mark.parametrize("name, options, message", [
    ("local", {"a": 1, "b": 2}, "scheduler 'local' takes no options (got a, b)"),
    ("auction", {"a": 1, "b": 2},
     "scheduler 'auction': unknown options 'a', 'b' (its options: energy_weight, offload_penalty_s)"),
    ("auction", {"energy_wieght": 1},
     "scheduler 'auction': unknown option 'energy_wieght' (its options: energy_weight, "
     "offload_penalty_s); did you mean 'energy_weight'?"),
])
def test_options_a_scheduler_does_not_take_are_named_with_the_ones_it_does(name, options, message) -> None:
    assert _message(lambda: make_scheduler(name, **options)) == message


class _EntryPoint:
    """What ``importlib.metadata`` hands back for an installed plugin: ``load()`` gives the class."""

    def __init__(self, name: str, target: object) -> None:
        self.name, self._target = name, target

    def load(self) -> object:
        return self._target


class _Installed(cs.Scheduler):
    def bids(self, request, bidders):
        return [0.0 for _ in bidders]


def test_an_installed_entry_point_is_found_by_its_name_and_listed(monkeypatch) -> None:
    monkeypatch.setattr(registry, "_plugins", lambda: {"installed": _EntryPoint("installed", _Installed),
                                                       "notone": _EntryPoint("notone", dict)})
    assert resolve_scheduler("installed") is _Installed
    assert registry.available_schedulers() == ["auction", "ga", "installed", "local", "notone", "rl"]
    assert _message(lambda: resolve_scheduler("notone")) == "'notone' is not a cohortsim.schedulers.Scheduler subclass"


@pytest.fixture
def module_in(tmp_path, monkeypatch):
    """Write a module under a name nothing else imports into an empty folder, and work there."""
    name = f"reg_{tmp_path.parent.name}_{tmp_path.name}".replace("-", "_")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])

    def write(source: str) -> str:
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(source))
        return name
    yield write
    sys.modules.pop(name, None)


def test_a_plugin_that_raises_while_importing_names_its_own_line(module_in, tmp_path) -> None:
    name = module_in("import os\nraise RuntimeError('no licence server')\n")
    assert _message(lambda: resolve_scheduler(f"{name}:X")) == (
        f"cannot import scheduler '{name}:X': RuntimeError: no licence server "
        f"({tmp_path / f'{name}.py'}, line 2)")


def test_the_current_folder_is_searched_after_the_installed_packages_and_added_once(module_in, tmp_path) -> None:
    name = module_in("import cohortsim\n\nclass Mine(cohortsim.Scheduler):\n    pass\n")
    before = list(sys.path)
    assert resolve_scheduler(f"{name}:Mine").__name__ == "Mine"
    assert sys.path == [*before, str(tmp_path)]
    resolve_scheduler(f"{name}:Mine")
    assert sys.path == [*before, str(tmp_path)]


def test_the_current_folder_is_not_added_when_the_path_already_means_it(module_in) -> None:
    name = module_in("import cohortsim\n\nclass Mine(cohortsim.Scheduler):\n    pass\n")
    sys.path.insert(0, "")  # what `python -c` and the REPL start with: the current folder
    before = list(sys.path)
    assert resolve_scheduler(f"{name}:Mine").__name__ == "Mine"
    assert sys.path == before


def test_a_scheduler_name_becomes_a_file_name_by_replacing_what_file_systems_refuse() -> None:
    assert registry.file_label("plug_in:Mine") == "plug_in_Mine"
    assert registry.file_label("a/b c:D-2.x") == "a_b_c_D-2.x"
    assert registry.file_label("AuctionZ09") == "AuctionZ09"


def _raises_inside_cohortsim() -> None:
    # cohortsim.core.rng is outside the mutated packages: no mutation wrapper stands between
    from cohortsim.core.rng import Streams

    Streams(-1)


def test_a_scheduler_failure_names_the_innermost_line_of_the_schedulers_own_code() -> None:
    local = make_scheduler("local")
    try:
        _raises_inside_cohortsim()  # the plugin's code calls into cohortsim, which raises
    except ValueError as exc:
        caught = exc
    line = _raises_inside_cohortsim.__code__.co_firstlineno + 4
    expected = (f"scheduler 'local' (cohortsim.schedulers.local.LocalScheduler) failed in decide() at "
                f"{__file__}:{line} in _raises_inside_cohortsim(): ValueError: root seed must be >= 0")
    assert str(registry.failure(local, "decide", caught)) == expected
    # only cohortsim's own frames: the innermost of them
    caught.__traceback__ = caught.__traceback__.tb_next.tb_next
    message = str(registry.failure(local, "decide", caught))
    assert "/cohortsim/core/rng.py:" in message and " in __init__(): ValueError: " in message
    # never raised, so no frames at all: no place
    assert str(registry.failure(local, "bids", RuntimeError("odd"))) == (
        "scheduler 'local' (cohortsim.schedulers.local.LocalScheduler) failed in bids(): RuntimeError: odd")


class _Unnamed(cs.Scheduler):
    def bids(self, request, bidders):
        return [0.0]


class _Named(cs.Scheduler):
    name = "my-auction"


def test_a_scheduler_is_named_after_its_class_unless_it_names_itself() -> None:
    # classes made here, not at import: the naming runs when a class is made
    unnamed = type("Unnamed", (cs.Scheduler,), {})
    named = type("Named", (cs.Scheduler,), {"name": "my-auction"})
    assert (unnamed.name, named.name, unnamed().name) == ("Unnamed", "my-auction", "Unnamed")


def test_a_scheduler_that_bids_nothing_or_the_wrong_count_is_told_so() -> None:
    with pytest.raises(NotImplementedError) as info:
        _Named().bids(None, [])
    assert str(info.value) == "_Named must implement bids() or choose()"
    with pytest.raises(ValueError) as info:
        _Unnamed().choose(None, [object(), object()])
    code = _Unnamed.bids.__code__
    assert str(info.value) == f"bids() returned 1 bids for 2 bidders (bids() at {code.co_filename}:{code.co_firstlineno})"
