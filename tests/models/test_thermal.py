"""The thermal model against its closed form, and the throttling rule."""

from __future__ import annotations

import math

import pytest

from cohortsim.config.device import ThermalSpec
from cohortsim.models.thermal import Thermal

SPEC = ThermalSpec(ambient_c=25.0, r_th_k_per_w=0.5, tau_s=60.0, throttle_c=70.0,
                   slowdown_per_c=0.02, max_slowdown=1.5)


def test_heating_follows_the_first_order_solution():
    th = Thermal(SPEC)
    th.advance(30.0, 100.0)  # T_inf = 25 + 100 * 0.5 = 75
    assert th.temp_c == pytest.approx(75.0 + (25.0 - 75.0) * math.exp(-0.5), rel=1e-12)
    th.advance(1e6, 100.0)
    assert th.temp_c == pytest.approx(75.0, abs=1e-9)
    th.advance(60.0, 0.0)  # cooling towards ambient with the same time constant
    assert th.temp_c == pytest.approx(25.0 + 50.0 * math.exp(-1.0), rel=1e-12)


def test_segments_compose_exactly():
    one, two = Thermal(SPEC), Thermal(SPEC)
    one.advance(40.0, 80.0)
    for _ in range(8):
        two.advance(5.0, 80.0)
    assert two.temp_c == pytest.approx(one.temp_c, rel=1e-12)


def test_slowdown_is_linear_above_the_threshold_and_capped():
    th = Thermal(SPEC)
    for temp, want in [(25.0, 1.0), (70.0, 1.0), (70.5, 1.01), (71.0, 1.02), (80.0, 1.2), (90.0, 1.4), (120.0, 1.5)]:
        th.temp_c = temp
        assert th.slowdown() == pytest.approx(want, rel=1e-12), temp
