"""Wi-Fi: log-distance path loss, time-correlated shadowing, 802.11ac MCS rates, RTT.

RSSI = P_tx + G_tx + G_rx - [PL0 + 10 n log10(d / d0)] - X(t), where X is a Gauss-Markov
(AR(1)) process per link sampled on a fixed time grid and linearly interpolated. Because the grid
values are drawn in grid order from the link's own stream, they do not depend on when or how
often anyone asks, so schedulers see identical radio conditions (common random numbers).

Tables: docs/calibration.md §9 (IEEE 802.11 minimum sensitivity, 10 % PER; VHT PHY rates,
one spatial stream, short guard interval).
"""

from __future__ import annotations

import math
import random
from typing import NamedTuple

from cohortsim.config.scenario import Network, Shadowing

# Minimum receiver sensitivity (dBm) for MCS0..9 by channel width (S: docs/calibration.md §9).
SENSITIVITY_DBM: dict[int, tuple[float, ...]] = {
    20: (-82, -79, -77, -74, -70, -66, -65, -64, -59, -57),
    40: (-79, -76, -74, -71, -67, -63, -62, -61, -56, -54),
    80: (-76, -73, -71, -68, -64, -60, -59, -58, -53, -51),
}
# VHT PHY rate (Mbit/s), 1 SS, short GI, MCS0..9 (S: docs/calibration.md §9; MCS9 is not valid at 20 MHz).
PHY_RATE_MBPS: dict[int, tuple[float, ...]] = {
    20: (7.2, 14.4, 21.7, 28.9, 43.3, 57.8, 65.0, 72.2, 86.7, 86.7),
    40: (15.0, 30.0, 45.0, 60.0, 90.0, 120.0, 135.0, 150.0, 180.0, 200.0),
    80: (32.5, 65.0, 97.5, 130.0, 195.0, 260.0, 292.5, 325.0, 390.0, 433.3),
}


class LinkState(NamedTuple):
    """A radio link at one instant. ``rate_bps`` is goodput; 0 when the link is down."""

    up: bool
    rssi_dbm: float
    rate_bps: float
    rtt_s: float
    mcs: int


DOWN = LinkState(False, -200.0, 0.0, math.inf, -1)


class ShadowingProcess:
    """AR(1) shadowing in dB on a grid of ``step_s``: X_k = rho X_{k-1} + sqrt(1 - rho^2) sigma N."""

    __slots__ = ("_sigma", "_rho", "_inn", "_step", "_rng", "_k", "_x0", "_x1")

    def __init__(self, cfg: Shadowing, rng: random.Random) -> None:
        self._sigma = cfg.sigma_db
        self._step = cfg.step_s
        self._rho = math.exp(-cfg.step_s / cfg.correlation_time_s)
        self._inn = math.sqrt(1.0 - self._rho**2) * cfg.sigma_db
        self._rng = rng
        self._k = 0  # grid index of _x1; _x0 is the value at k - 1
        x = rng.gauss(0.0, cfg.sigma_db)  # exactly 0.0 when sigma is 0
        self._x0 = self._x1 = x

    def at(self, t: float) -> float:
        """Shadowing at time t (t never decreases between calls)."""
        if self._sigma == 0.0:
            return 0.0
        pos = t / self._step
        need = int(pos) + 1
        while self._k < need:
            self._x0 = self._x1
            self._x1 = self._rho * self._x1 + self._inn * self._rng.gauss(0.0, 1.0)
            self._k += 1
        frac = pos - (self._k - 1)
        return self._x0 + (self._x1 - self._x0) * frac


class RadioModel:
    """Path loss, rate adaptation and RTT for one network configuration."""

    def __init__(self, cfg: Network) -> None:
        self.cfg = cfg
        width = cfg.phy.channel_width_mhz
        shift = cfg.phy.noise_figure_db
        self._sens = tuple(s + shift for s in SENSITIVITY_DBM[width])
        scale = 1e6 * cfg.phy.spatial_streams * cfg.phy.efficiency
        self._rates = tuple(r * scale for r in PHY_RATE_MBPS[width])
        self._margin = cfg.phy.rate_margin_db
        pl = cfg.path_loss
        self._pl0, self._d0, self._n10 = pl.reference_loss_db, pl.reference_distance_m, 10.0 * pl.exponent

    def path_loss_db(self, distance_m: float) -> float:
        """Log-distance path loss; distances below d0 are treated as d0."""
        d = max(distance_m, self._d0)
        return self._pl0 + self._n10 * math.log10(d / self._d0)

    def rssi_dbm(self, eirp_dbm: float, rx_gain_dbi: float, distance_m: float, shadow_db: float) -> float:
        """Received power for an effective radiated power and receive gain."""
        return eirp_dbm + rx_gain_dbi - self.path_loss_db(distance_m) - shadow_db

    def state(self, rssi_dbm: float) -> LinkState:
        """Rate adaptation and RTT for a received power."""
        sens = self._sens
        if rssi_dbm < sens[0]:
            return LinkState(False, rssi_dbm, 0.0, math.inf, -1)
        mcs = 0
        for i in range(len(sens) - 1, -1, -1):
            if rssi_dbm >= sens[i] + self._margin:
                mcs = i
                break
        rtt_cfg = self.cfg.rtt
        rtt = rtt_cfg.base_s + rtt_cfg.slope_s_per_db * max(0.0, rtt_cfg.knee_dbm - rssi_dbm)
        return LinkState(True, rssi_dbm, self._rates[mcs], rtt, mcs)

    def ap_link(self, eirp_dbm: float, rx_gain_dbi: float, ap_eirp_dbm: float,
                distance_m: float, shadow_db: float) -> LinkState:
        """A device's link to the access point: the weaker of uplink and downlink, so the
        lower of the two radiated powers."""
        return self.state(self.rssi_dbm(min(eirp_dbm, ap_eirp_dbm), rx_gain_dbi, distance_m, shadow_db))

    def peer_link(self, eirp_a: float, gain_a: float, eirp_b: float, gain_b: float,
                  distance_m: float, shadow_db: float) -> LinkState:
        """The ad-hoc link between two devices (symmetric: the weaker transmitter and receiver
        set it)."""
        return self.state(self.rssi_dbm(min(eirp_a, eirp_b), min(gain_a, gain_b), distance_m, shadow_db))
