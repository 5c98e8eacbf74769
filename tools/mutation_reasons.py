"""Why each surviving mutant of ``make mutation`` is not a missing test: the rules that
``tools/mutation_survivors.py`` attaches to the survivors it lists.

A rule is (function, pattern, reason): it explains a survivor of ``function`` (the dotted name
the survivors list uses) whose added or removed lines match the regular expression ``pattern``
("" matches any). The first rule that matches wins. Keep each reason specific: what the mutant
changes, and why no run can tell it from the original.
"""

from __future__ import annotations

import re

RULES: list[tuple[str, str, str]] = [
]


def reason_for(function: str, diff_lines: list[str]) -> str | None:
    """The reason of the first rule for ``function`` whose pattern matches the mutant's diff."""
    text = "\n".join(diff_lines)
    for func, pattern, reason in RULES:
        if func == function and (not pattern or re.search(pattern, text)):
            return reason
    return None
