"""Scheduler lookup: a lazy built-in table, the ``cohortsim.schedulers`` entry-point group, and
``"module:Class"`` strings. Unknown names get a "did you mean" error."""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import math
import os
import re
import sys
import traceback
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from cohortsim.core.errors import did_you_mean
from cohortsim.protocol.contract import Scheduler

BUILTINS: dict[str, str] = {
    "local": "cohortsim.schedulers.local:LocalScheduler",
    "auction": "cohortsim.schedulers.auction:AuctionScheduler",
    "ga": "cohortsim.schedulers.ga:GAScheduler",
    "rl": "cohortsim.rl.scheduler:RLScheduler",
}
"""Built-in schedulers, imported only when asked for."""

ENTRY_POINT_GROUP = "cohortsim.schedulers"


class SchedulerError(ValueError):
    """An unknown or broken scheduler name, bad scheduler options, or a scheduler that failed
    during a run (the CLI prints it as one line, exit 2)."""


_OWN = (str(Path(__file__).resolve().parents[1]), str(Path(importlib.util.find_spec("simpy").origin).parent))


def failure(scheduler: Scheduler, call: str, exc: BaseException) -> SchedulerError:
    """A scheduler's exception as one line naming the scheduler and the line of its own code
    that raised (the innermost frame outside cohortsim and SimPy), not a SimPy traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    theirs = [f for f in frames if not str(Path(f.filename).resolve()).startswith(_OWN)]
    where = (theirs or frames)[-1] if frames else None
    if getattr(exc, "located", False):  # it says itself which of the scheduler's lines to blame
        where = None
    at = f" at {where.filename}:{where.lineno} in {where.name}()" if where else ""
    what = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return SchedulerError(f"scheduler {scheduler.name!r} ({type(scheduler).__module__}."
                          f"{type(scheduler).__qualname__}) failed in {call}(){at}: {what}")


def _plugins() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def file_label(scheduler: str) -> str:
    """A scheduler name as part of a file name: a plugin's ``module:Class`` as ``module_Class``
    (a colon is not allowed in every file system)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", scheduler)


def available_schedulers() -> list[str]:
    """Names that ``make_scheduler`` accepts (built-ins and installed plugins)."""
    return sorted(set(BUILTINS) | set(_plugins()))


def _import(target: str) -> type:
    """``module:Class``; the module may sit in the current folder (a plugin being written)."""
    module, _, attr = target.partition(":")
    here = os.getcwd()
    if here not in sys.path and "" not in sys.path:
        sys.path.append(here)  # after the installed packages: a local file cannot shadow them
    try:
        obj = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise SchedulerError(f"cannot import scheduler {target!r}: {exc}") from None
    except Exception as exc:  # the plugin's own module failed while importing
        if isinstance(exc, SyntaxError):
            what = f"SyntaxError: {exc.msg} ({exc.filename}, line {exc.lineno})"
        else:
            frames = traceback.extract_tb(exc.__traceback__)
            at = f" ({frames[-1].filename}, line {frames[-1].lineno})" if frames else ""
            what = f"{type(exc).__name__}: {exc}{at}"
        raise SchedulerError(f"cannot import scheduler {target!r}: {what}") from None
    return obj


def resolve_scheduler(name: str) -> type[Scheduler]:
    """The scheduler class for a name, plugin name or ``module:Class`` string."""
    if ":" in name:
        cls = _import(name)
    elif name in BUILTINS:
        cls = _import(BUILTINS[name])
    else:
        plugins = _plugins()
        if name not in plugins:
            known = available_schedulers()
            raise SchedulerError(f"unknown scheduler {name!r} (known: {', '.join(known)})"
                                 f"{did_you_mean(name, known)}")
        cls = plugins[name].load()
    if not (isinstance(cls, type) and issubclass(cls, Scheduler)):
        raise SchedulerError(f"{name!r} is not a cohortsim.schedulers.Scheduler subclass")
    return cls


_PLUGIN_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*$")


def check_named_in_file(name: str, plugins: str = "refuse", flag: str = "--allow-plugins") -> None:
    """A scheduler named in a data file (a sweep, a QoS baseline). A built-in or installed name
    is resolved. A ``module:Class`` is imported, which runs its code, only with
    ``plugins="import"`` (the user passed ``flag``); ``"form"`` checks its form only (what
    ``validate`` does) and ``"refuse"`` makes it an error that names ``flag``."""
    if ":" not in name or plugins == "import":
        resolve_scheduler(name)
    elif not _PLUGIN_PATH.match(name):
        raise SchedulerError(f"{name!r} is not a scheduler name or a module:Class reference")
    elif plugins != "form":
        raise SchedulerError(f"{name!r} is a plugin (module:Class) named in a file; cohortsim imports "
                             f"it, and so runs its code, only with {flag}")


def option_names(cls: type[Scheduler]) -> list[str] | None:
    """The keyword options a scheduler class takes, in the order of its ``__init__``; None when
    it takes any keyword (``**options``) and checks them itself (the GA)."""
    init = cls.__init__
    if init is Scheduler.__init__:
        return []
    params = list(inspect.signature(init).parameters.values())[1:]
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def _unknown_options(name: str, cls: type[Scheduler], options: dict[str, Any]) -> str | None:
    """One line naming the scheduler, the options it does not take and the ones it does."""
    valid = option_names(cls)
    if valid is None:
        return None
    unknown = [k for k in options if k not in valid]
    if not unknown:
        return None
    if not valid:
        return f"scheduler {name!r} takes no options (got {', '.join(unknown)})"
    what = f"option {unknown[0]!r}" if len(unknown) == 1 else "options " + ", ".join(map(repr, unknown))
    return f"scheduler {name!r}: unknown {what} (its options: {', '.join(valid)}){did_you_mean(unknown[0], valid)}"


def make_scheduler(name: str | Scheduler, **options: Any) -> Scheduler:
    """An instance of the named scheduler (an instance passes through unchanged). An option the
    scheduler does not take is refused in one line that lists the options it does take."""
    if isinstance(name, Scheduler):
        return name
    cls = resolve_scheduler(name)
    refused = _unknown_options(name, cls, options)
    if refused:
        raise SchedulerError(refused)
    for key, value in options.items():  # NaN passes every ``< 0`` check a scheduler makes
        if isinstance(value, float) and not math.isfinite(value):
            raise SchedulerError(f"scheduler {name!r}: option {key} must be a finite number (got {value})")
    try:
        return cls(**options)
    except (TypeError, ValueError, OverflowError, MemoryError) as exc:
        raise SchedulerError(f"scheduler {name!r}: {exc or type(exc).__name__}") from None
