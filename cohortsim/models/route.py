"""The end-to-end route between two devices at one instant (what a transfer pays per byte)."""

from __future__ import annotations

import math
from typing import NamedTuple


class Path(NamedTuple):
    """End-to-end route between two devices at one instant."""

    up: bool
    s_per_byte: float  # airtime per byte over all hops
    rtt_s: float
    rssi_dbm: float  # weakest hop


SAME = Path(True, 0.0, 0.0, 0.0)
"""The route from a device to itself: nothing moves."""
NO_PATH = Path(False, math.inf, math.inf, -200.0)
"""No route: some hop is below the MCS0 sensitivity."""
