"""A pytest plugin for `make mutation` only: mutmut's trampoline, resolved once per mutant.

mutmut 3 wraps every mutated function in a trampoline that decides, at every call, whether to
run the original or the active mutant: it reads ``os.environ`` twice, copies the arguments
into a list and splits the mutant's name. On the simulation's hot path that is millions of
calls, and the kernel tests ran 3-4x slower under it than without it (the per-survivor cost
that made the mutation run take an hour).

The active mutant is fixed for the life of a test process: mutmut forks one child per mutant
and names the mutant once, through ``set_mutant_under_test``, which stores it in a module
global. So this plugin wraps mutmut's decorator: each wrapped function looks that global up,
and only when it differs from the one it last saw does it resolve its target again (the
original or the mutant, by the same rule as mutmut's trampoline). In a mutant's own process
it then binds the target where the wrapper is looked up (``_rebind``), so later calls skip the
wrapper too. Every other mode (the ``stats`` phase that records which tests reach which
function, the forced-fail check, an unset global) goes through mutmut's own trampoline
unchanged. docs/testing.md has the measured speed-up and the check that no outcome changed.

It is loaded with ``-p tests.mutation_trampoline`` from ``[tool.mutmut]`` in pyproject.toml,
so it patches mutmut before any mutated module is imported. It checks the mutmut version it
was written against (3.8.1, pinned by the ``mutation`` extra) and leaves mutmut alone on any
other.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Callable
from functools import wraps
from importlib.metadata import version
from typing import Any

_WRITTEN_FOR = "3.8.1"
# Modes in which mutmut's trampoline does more than pick a function: record, fail, list.
_MUTMUT_MODES = frozenset({"stats", "fail", "list_all_tests", "mutant_generation"})


def _install() -> None:
    try:
        import mutmut.mutation.trampoline as trampoline
    except ImportError:
        return
    if version("mutmut") != _WRITTEN_FOR:
        return
    slow_wrap = trampoline.wrap_in_trampoline

    def wrap_in_trampoline(mutants_dict: dict[str, Callable[..., Any]],
                           is_classmethod: bool = False) -> Callable[[Callable[..., Any]], Any]:
        slow_decorator = slow_wrap(mutants_dict, is_classmethod)

        def decorator(func: Callable[..., Any]) -> Any:
            slow = slow_decorator(func)
            if is_classmethod or inspect.iscoroutinefunction(func) or inspect.isasyncgenfunction(func):
                return slow
            module = func.__module__
            seen: list[Any] = [None, slow]  # the mutant name last seen, and its target
            made: list[Any] = []  # the wrapper, once made

            def resolve(name: str | None) -> Callable[..., Any]:
                if name is None or name in _MUTMUT_MODES:
                    chosen = slow
                else:
                    owner, _, mutant = name.rpartition(".")
                    chosen = mutants_dict.get(mutant) if owner == module else None
                    chosen = chosen or mutants_dict["_mutmut_orig"]
                    if "__mutmut_" in mutant:  # in a mutant's own process: bind the target itself
                        _rebind(func, made[0], chosen)
                seen[0], seen[1] = name, chosen
                return chosen

            if inspect.isgeneratorfunction(func):
                @wraps(func)
                def fast_generator(*args: Any, **kwargs: Any) -> Any:
                    name = trampoline._mutant_under_test
                    chosen = seen[1] if name is seen[0] else resolve(name)
                    return (yield from chosen(*args, **kwargs))
                made.append(fast_generator)
                return fast_generator

            @wraps(func)
            def fast(*args: Any, **kwargs: Any) -> Any:
                name = trampoline._mutant_under_test
                if name is seen[0]:
                    return seen[1](*args, **kwargs)
                return resolve(name)(*args, **kwargs)
            made.append(fast)
            return fast

        return decorator

    trampoline.wrap_in_trampoline = wrap_in_trampoline


def _rebind(func: Callable[..., Any], wrapper: Callable[..., Any], target: Callable[..., Any]) -> None:
    """Put ``target`` where ``wrapper`` is looked up (its module's global, or its class's
    attribute), so the rest of this mutant's process calls it without the wrapper. Only in a
    mutant's own process, whose mutant never changes: mutmut forks it from a parent that never
    names a mutant, so the parent and every other mutant keep the wrappers. References taken
    earlier (bound methods, imported names) still go through the wrapper, which gives the same
    target. Properties, class methods and nested functions are left alone."""
    if "<locals>" in func.__qualname__:
        return
    owner: Any = sys.modules.get(func.__module__)
    for part in func.__qualname__.split(".")[:-1]:
        owner = getattr(owner, part, None)
    if owner is not None and vars(owner).get(func.__name__) is wrapper:
        setattr(owner, func.__name__, target)


_install()
