"""What a plugin author meets: the exports, a plugin imported from the current folder, one
clear line when the plugin fails (naming its file and line), the bids-count check, the
default name; and the CLI's conventions (--version, -h, flags shown as flags)."""

from __future__ import annotations

import json
import sys
import textwrap

import pytest

import cohortsim as cs
from cohortsim.core import accel
from tests.clirun import run_cli

PLUGIN = '''
import cohortsim as cs


class Broken(cs.Scheduler):
    def bids(self, request, bidders):
        return [b.queue / 0 for b in bidders]


class FewBids(cs.Scheduler):
    def bids(self, request, bidders):
        return [1.0]


class ShortestQueue(cs.Scheduler):
    def bids(self, request, bidders):
        return [b.queue for b in bidders]
'''


@pytest.fixture
def plugin_dir(tmp_path):
    """A plugin module in its own folder, under a name nothing else imports: a process that runs
    the tests more than once (mutmut does) must not find an earlier folder's module cached."""
    name = f"plug_{tmp_path.parent.name}_{tmp_path.name}".replace("-", "_")
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(PLUGIN))
    yield tmp_path, name
    sys.modules.pop(name, None)


def test_what_a_plugin_needs_is_exported():
    assert cs.OBS_FIELDS[:2] == ("battery_horizon_s", "soc") and len(cs.OBS_FIELDS) == 19
    assert {"BidderView", "StageRequest", "OBS_FIELDS", "Scheduler", "SchedulerContext"} <= set(cs.__all__)
    assert cs.BidderView.__module__ == "cohortsim.protocol.observation"


def test_a_plugin_in_the_current_folder_runs_and_is_called_after_its_class(plugin_dir):
    folder, name = plugin_dir
    p = run_cli("run", "fault-sprint", "-s", f"{name}:ShortestQueue", "--duration", "3", "--json", cwd=folder)
    assert p.returncode == 0, p.stderr
    assert '"scheduler": "ShortestQueue"' in p.stdout


def test_a_failing_plugin_is_one_line_naming_its_own_line(plugin_dir):
    folder, name = plugin_dir
    p = run_cli("run", "fault-sprint", "-s", f"{name}:Broken", "--duration", "3", cwd=folder)
    assert p.returncode == 2
    assert p.stderr.strip() == (f"error: scheduler 'Broken' ({name}.Broken) failed in decide() at "
                                f"{folder / f'{name}.py'}:7 in <listcomp>(): ZeroDivisionError: division by zero")


def test_a_plugin_that_cannot_be_imported_names_the_line(plugin_dir):
    folder, name = plugin_dir
    (folder / f"{name}.py").write_text("import cohortsim\n\nclass X(cohortsim.Scheduler)\n    pass\n")
    p = run_cli("run", "-s", f"{name}:X", "--duration", "1", cwd=folder)
    assert p.returncode == 2
    assert p.stderr.strip() == (f"error: cannot import scheduler '{name}:X': SyntaxError: expected ':' "
                                f"({folder / f'{name}.py'}, line 3)")


def _line_of(cls: str) -> int:
    """The line of ``cls``'s bids() in the plugin file the fixture writes."""
    lines = PLUGIN.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"class {cls}("))
    return next(i for i in range(start, len(lines)) if "def bids(" in lines[i]) + 1


def test_a_plugin_returning_the_wrong_number_of_bids_is_blamed_on_its_own_line(plugin_dir):
    folder, name = plugin_dir
    p = run_cli("run", "fault-sprint", "-s", f"{name}:FewBids", "--duration", "3", cwd=folder)
    assert p.returncode == 2
    assert p.stderr.strip() == (f"error: scheduler 'FewBids' ({name}.FewBids) failed in decide(): BidCountError: "
                                f"bids() returned 1 bids for 3 bidders (bids() at {folder / f'{name}.py'}:"
                                f"{_line_of('FewBids')})")


def test_the_conformance_check_counts_the_bids(plugin_dir, monkeypatch):
    folder, name = plugin_dir
    monkeypatch.chdir(folder)
    assert cs.check_scheduler(f"{name}:FewBids", duration_s=5) == [
        f"bids() returned 1 bids for 3 bidders (bids() at {folder / f'{name}.py'}:{_line_of('FewBids')})"]
    assert cs.check_scheduler(f"{name}:ShortestQueue", duration_s=5) == []
    (problem,) = cs.check_scheduler(f"{name}:Broken", duration_s=5)
    assert problem.startswith("the run stopped: scheduler 'Broken' ") and "ZeroDivisionError" in problem


def test_version_and_short_help():
    p = run_cli("--version")
    # the child inherits this process's environment, so it runs the same build
    assert (p.returncode, p.stdout) == (0, f"cohortsim {cs.__version__}\nbuild: {accel.state()}\n")
    p = run_cli("run", "-h")
    assert p.returncode == 0 and "--json" in p.stdout and "<bool>" not in p.stdout


def test_every_command_is_listed_by_a_one_line_sentence():
    """``cohortsim --help`` lists each command by the first paragraph of its docstring, with
    its line breaks kept: that paragraph must be one whole sentence on one line."""
    import typer

    from cohortsim.cli import _register, app

    _register()  # the commands register on import, as main() does
    group = typer.main.get_command(app)
    firsts = {name: cmd.help.strip().split("\n\n")[0] for name, cmd in group.commands.items()}
    assert len(firsts) >= 17 and {"report", "plot-sweep", "schema"} <= set(firsts)
    bad = {name: first for name, first in firsts.items() if "\n" in first or not first.endswith((".", ")"))}
    assert bad == {}
    listing = run_cli("--help").stdout
    assert "Write one self-contained HTML page of a run or compare folder." in listing
    assert "tables, figures, events," not in listing


def test_a_flag_given_a_value_says_flags_take_none():
    p = run_cli("run", "--json", "true")
    assert p.returncode == 2
    assert p.stderr.strip() == ("error: unknown scenario 'true': flags such as --json take no value "
                                "(write --json, not --json true)")


class _Picks(cs.Scheduler):
    """Chooses whatever it was built with, whatever the bidders."""

    def __init__(self, pick: object) -> None:
        super().__init__()
        self.pick = pick

    def choose(self, request, bidders):  # noqa: ANN001, ANN201
        return len(bidders) if self.pick == "past the end" else self.pick


@pytest.mark.parametrize(("pick", "message"), [
    ("past the end", r"^scheduler '_Picks' chose bidder (\d+) of \1$"),
    ("x", r"^scheduler '_Picks' chose 'x', not a bidder index$"),
    (-1, r"^scheduler '_Picks' chose bidder -1 of \d+$"),
])
def test_a_pick_that_is_not_a_bidder_stops_the_run_in_one_line(pick, message):
    from cohortsim.protocol.registry import SchedulerError

    with pytest.raises(SchedulerError, match=message):
        cs.run("fault-sprint", _Picks(pick), seed=0, duration_s=2.0)


def test_a_failure_without_a_message_is_named_by_its_type():
    from cohortsim.protocol.registry import failure

    class Quiet(cs.Scheduler):
        pass

    try:
        raise KeyError()
    except KeyError as exc:
        err = failure(Quiet(), "start", exc)
    text = str(err)
    assert text.startswith("scheduler 'Quiet' (tests.protocol.test_plugins.")
    assert f"failed in start() at {__file__}:" in text
    assert text.endswith(" in test_a_failure_without_a_message_is_named_by_its_type(): KeyError")


def test_a_plugin_can_defer_a_decision_on_an_event_of_its_context():
    """``ctx.event()`` gives a scheduler the run's own events, with no simulator handle: a
    decision deferred on one and succeeded with the same index is the same run."""

    class FirstBidder(cs.Scheduler):
        name = "first"

        def choose(self, request, bidders):
            return 0

    class Deferred(FirstBidder):
        name = "deferred"

        def choose(self, request, bidders):
            ev = self.ctx.event()
            ev.succeed(0)
            return ev

    sc = cs.load_scenario("fault-sprint")
    direct = cs.run(sc, FirstBidder(), seed=3, duration_s=20).to_dict()
    deferred = cs.run(sc, Deferred(), seed=3, duration_s=20).to_dict()
    for d in (direct, deferred):
        d.pop("wall_time_s"), d.pop("scheduler")
    assert deferred == direct and direct["stages_executed"] > 100


def test_frame_outcomes_are_named_members_that_read_as_their_names():
    from cohortsim.kernel.frames import NoAward, Outcome

    seen = []

    class Listener(cs.Scheduler):
        name = "listener"

        def choose(self, request, bidders):
            return 0

        def on_frame_done(self, outcome):
            seen.append(outcome["outcome"])

    cs.run("fault-sprint", Listener(), seed=0, duration_s=20)
    assert seen and all(isinstance(o, Outcome) for o in seen)
    assert {o.value for o in seen} <= {"completed", "failed", "dropped"} and Outcome.COMPLETED in seen
    assert Outcome.COMPLETED == "completed" and json.dumps(Outcome.DROPPED) == '"dropped"'
    assert not isinstance(NoAward.NOBODY, str)  # never mistaken for a device id or a cause
