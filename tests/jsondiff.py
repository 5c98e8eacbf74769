"""How the goldens compare a run with its recording: JSON documents, floats to 1e-9."""

from __future__ import annotations

import math
from typing import Any


def differences(got: Any, want: Any, path: str = "") -> list[str]:
    """Where two JSON documents differ: floats beyond 1e-9 relative, anything else at all."""
    if isinstance(want, dict) and isinstance(got, dict):
        if list(got) != list(want):
            return [f"{path}: keys {list(got)} != {list(want)}"]
        return [x for k in want for x in differences(got[k], want[k], f"{path}.{k}")]
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{path}: {len(got)} items != {len(want)}"]
        return [x for i, (g, w) in enumerate(zip(got, want, strict=True)) for x in differences(g, w, f"{path}[{i}]")]
    if isinstance(want, float) and isinstance(got, float) and type(got) is type(want):
        return [] if math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-12) else [f"{path}: {got!r} != {want!r}"]
    return [] if (got == want and type(got) is type(want)) else [f"{path}: {got!r} != {want!r}"]
