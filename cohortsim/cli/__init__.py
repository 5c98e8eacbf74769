"""The ``cohortsim`` command line: a thin Typer shell over the library.

Every bad input (YAML, flags, files) ends as one line per problem on stderr and exit code 2,
without a traceback.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any

import typer

try:  # typer >= 0.2x vendors click; older releases depend on it
    from typer._click import exceptions as click_exc
except ImportError:  # pragma: no cover - depends on the installed typer
    import click.exceptions as click_exc

from cohortsim.config.loading import with_changes
from cohortsim.core import accel
from cohortsim.core.errors import ConfigError, one_line
from cohortsim.core.version import __version__
from cohortsim.core.workers import Interrupted, check_backend, left_blocked
from cohortsim.protocol.registry import SchedulerError

if TYPE_CHECKING:
    from cohortsim.config.scenario import Scenario

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="cohortsim: simulate heterogeneous robot fleets sharing DNN perception work.")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cohortsim {__version__}\nbuild: {accel.state()}")  # which code runs: compiled or source
        raise typer.Exit(0)


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                help="Print the version and the build (compiled or source), and exit.")] = False) -> None:
    """cohortsim: simulate heterogeneous robot fleets sharing DNN perception work."""


def _register() -> None:
    from cohortsim.cli import collect, compare, gate, recordings, run, sweep, train, validate  # noqa: F401 - commands register on import


def check_duration(duration: float | None) -> None:
    """``--duration`` must be a finite number > 0 when given."""
    if duration is not None and not (0 < duration < float("inf")):
        raise typer.BadParameter(f"--duration must be a finite number > 0 (got {duration:g})")


BackendOption = Annotated[str, typer.Option(help="Where the runs go: local (a process pool) or ray.")]
RayAddressOption = Annotated[str | None, typer.Option(help="Address of an existing Ray cluster (default: start Ray here with --jobs CPUs).")]


def check_backend_flag(backend: str) -> None:
    """``--backend`` must be local or ray, and ray must be installed, checked before anything runs."""
    try:
        check_backend(backend)
    except ValueError as exc:
        raise typer.BadParameter(str(exc).replace("backend must", "--backend must", 1)) from None


SET_HELP = ("Change a scenario field, PATH=VALUE (repeatable), e.g. --set protocol.offer=processor "
            "or --set fleet.jackal.battery.capacity_wh=135. VALUE is read as YAML.")


def apply_sets(scenario: Scenario, sets: list[str] | None) -> Scenario:
    """The scenario with every ``--set PATH=VALUE`` applied through ``with_changes`` (validated
    again as a whole); a bad path or value is a ConfigError naming it."""
    if not sets:
        return scenario
    import yaml

    changes = {}
    for item in sets:
        path, sep, text = item.partition("=")
        if not sep or not path.strip():
            raise typer.BadParameter(f"--set must be PATH=VALUE (got {item!r})")
        try:
            changes[path.strip()] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise typer.BadParameter(f"--set {path}: {text!r} is not a YAML value") from None
    try:
        return with_changes(scenario, changes)
    except ConfigError as exc:
        raise ConfigError([f"--set: {p}" for p in exc.problems]) from None


_REPORTED: list[Interrupted] = []


def reports_interrupts(command: Callable[..., Any]) -> Callable[..., Any]:
    """Under ``@app.command()``: Ctrl-C in the command prints the one line saying what finished
    and what was kept, and exits 130 (Typer would turn the interrupt into a bare exit 130)."""
    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except Interrupted as stop:
            # the process only exits from here: a second Ctrl-C must not cut that short
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            _REPORTED.append(stop)
            print(stop.line(), file=sys.stderr)
            raise typer.Exit(130) from None
    return wrapper


def fail(lines: list[str] | str) -> None:
    """Print problems to stderr and exit 2."""
    for line in [lines] if isinstance(lines, str) else lines:
        print(f"error: {one_line(line)}", file=sys.stderr)
    raise SystemExit(2)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``cohortsim`` script."""
    try:
        _main(argv)
    except SystemExit as done:
        # Stopped by Ctrl-C after saying what was kept: what finished is written, so exit now.
        # A normal exit would join the stopped pool's threads, and one of them (the manager, or
        # the feeder writing tasks into a pipe whose reader was terminated) can block for ever.
        if done.code == 130 and (_REPORTED or left_blocked()):
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(130)
        raise


def _main(argv: list[str] | None) -> None:
    _register()
    _REPORTED.clear()
    try:
        rc = app(args=argv, standalone_mode=False)
    except ConfigError as exc:
        fail(str(exc).splitlines())
    except SchedulerError as exc:
        fail(str(exc))
    except getattr(click_exc, 'NoArgsIsHelpError', ()):
        raise SystemExit(0) from None
    except click_exc.UsageError as exc:
        fail(exc.format_message().replace("\n", " "))
    except click_exc.ClickException as exc:
        fail(exc.format_message().replace("\n", " "))
    except (typer.Exit, typer.Abort) as exc:
        raise SystemExit(getattr(exc, "exit_code", 1)) from None
    except BrokenPipeError:
        raise SystemExit(0) from None
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    if rc == 130 and not _REPORTED:  # Ctrl-C in a command that keeps nothing
        print("interrupted", file=sys.stderr)
    raise SystemExit(rc if isinstance(rc, int) else 0)
