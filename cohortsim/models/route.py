"""The end-to-end route between two devices at one instant (what a transfer pays per byte)."""

from __future__ import annotations

import math
from typing import NamedTuple

from cohortsim.models.radio import LinkState


class Route(NamedTuple):
    """End-to-end route between two devices at one instant."""

    up: bool
    s_per_byte: float  # airtime per byte over all hops
    rtt_s: float
    rssi_dbm: float  # weakest hop


SAME = Route(True, 0.0, 0.0, 0.0)
"""The route from a device to itself: nothing moves."""
NO_ROUTE = Route(False, math.inf, math.inf, -200.0)
"""No route: some hop is below the MCS0 sensitivity."""


def via_access_point(a: LinkState, b: LinkState) -> Route:
    """Device a to device b through the AP: airtime on both hops, the two RTTs, the weaker RSSI."""
    if not (a.up and b.up):
        return NO_ROUTE
    return Route(True, 8.0 / a.rate_bps + 8.0 / b.rate_bps, a.rtt_s + b.rtt_s,
                 min(a.rssi_dbm, b.rssi_dbm))


def direct(link: LinkState) -> Route:
    """Device to device over one ad-hoc link."""
    if not link.up:
        return NO_ROUTE
    return Route(True, 8.0 / link.rate_bps, link.rtt_s, link.rssi_dbm)
