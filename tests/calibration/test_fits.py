"""The estimators of ``cohortsim calibrate`` on samples whose truth is known: values, interval
coverage over many draws, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("scipy")

from cohortsim.calibration import fits  # noqa: E402
from cohortsim.calibration.fits import FitError  # noqa: E402


def _lognormal(rng, mean, cv, n):  # noqa: ANN001, ANN202
    s2 = math.log1p(cv * cv)
    return rng.lognormal(math.log(mean) - s2 / 2, math.sqrt(s2), n)


def test_the_lognormal_fit_recovers_mean_and_cv_and_its_intervals_cover_95_percent():
    rng = np.random.default_rng(1)
    hits_mean = hits_cv = 0
    for _ in range(400):
        f = fits.lognormal(_lognormal(rng, 0.25, 0.3, 200), "s")
        hits_mean += f["mean_s"].covers(0.25)
        hits_cv += f["cv"].covers(0.3)
    # 400 draws: a true 95 % interval covers 380 +- 9 of them
    assert 360 <= hits_mean <= 395 and 360 <= hits_cv <= 395
    big = fits.lognormal(_lognormal(rng, 0.012, 0.1, 20_000), "s")
    assert big["mean_s"].value == pytest.approx(0.012, rel=0.003) and big["cv"].value == pytest.approx(0.1, rel=0.02)
    assert big.gof < 0.02 and not big.poor
    # two modes (a cache hit and a miss, say) are far from one log-normal: flagged as poor
    bad = fits.lognormal(np.concatenate([_lognormal(rng, 0.05, 0.05, 1000), _lognormal(rng, 0.4, 0.05, 1000)]), "exp")
    assert bad.poor and bad.warning.startswith("exp: poor fit (KS distance") and bad.warning.endswith("> 0.1)")


def test_a_rail_gives_idle_at_no_load_and_peak_at_full_load():
    util = np.array([0.0, 0.25, 0.5, 1.0] * 10)
    f = fits.power(util, 4.0 + 17.5 * util, "gpu")
    assert f["gpu_idle_w"].value == pytest.approx(4.0) and f["gpu_peak_w"].value == pytest.approx(21.5)
    with pytest.raises(FitError, match=r"power gpu: gpu_util never varies \(1 in all 40 samples\)"):
        fits.power(np.ones(40), np.full(40, 21.5), "gpu")
    with pytest.raises(FitError, match="power cpu: 5 samples, at least 30 needed"):
        fits.power(util[:5], util[:5], "cpu")


def test_the_battery_fit_gives_each_recording_its_own_starting_charge():
    t = np.arange(0.0, 600.0, 1.0)
    watts = 80.0 + 20.0 * np.sin(t / 30.0)
    cap_j = 270.0 * 3600.0
    seg, soc = [], []
    for k, start in enumerate((0.95, 0.60)):
        e = np.concatenate([[0.0], np.cumsum(0.5 * (watts[1:] + watts[:-1]) * np.diff(t))])
        soc.append(start - e / cap_j)
        seg.append(np.full(len(t), k))
    f = fits.battery(np.concatenate([t, t]), np.concatenate(soc), np.concatenate([watts, watts]), np.concatenate(seg))
    assert f["capacity_wh"].value == pytest.approx(270.0, rel=1e-9)
    with pytest.raises(FitError, match="the SoC does not fall as energy is drawn"):
        fits.battery(t, 0.5 + t * 1e-6, watts)


def test_path_loss_and_rtt_recover_their_parameters_and_refuse_what_they_cannot_see():
    rng = np.random.default_rng(0)  # over 200 seeds: mean 3.198, sd 0.018, 192 intervals cover 3.2
    d = rng.uniform(2.0, 60.0, 4000)
    rssi = 22.0 - (40.0 + 10 * 3.2 * np.log10(d)) - rng.normal(0.0, 4.0, len(d))
    f = fits.path_loss(d, rssi, 22.0, 1.0)
    assert f["exponent"].value == pytest.approx(3.2, abs=0.05) and f["exponent"].covers(3.2)
    assert f["reference_loss_db"].value == pytest.approx(40.0, abs=0.6)
    assert f["sigma_db"].value == pytest.approx(4.0, rel=0.05) and f["sigma_db"].covers(4.0)
    with pytest.raises(FitError, match=r"path loss: the distance to the access point hardly varies \(5 to 5 m\)"):
        fits.path_loss(np.full(100, 5.0), rssi[:100], 22.0, 1.0)
    r = rng.uniform(-80.0, -40.0, 1000)
    rtt = 0.004 + 0.002 * np.maximum(0.0, -60.0 - r) + rng.normal(0.0, 0.0005, len(r))
    g = fits.rtt(r, rtt)
    assert g["knee_dbm"].value == pytest.approx(-60.0, abs=0.7) and g["knee_dbm"].covers(-60.0)
    assert g["slope_s_per_db"].value == pytest.approx(0.002, rel=0.05)
    with pytest.raises(FitError, match=r"rtt: the RTT does not rise as the RSSI falls \(RSSI -59.9 to -40.0 dBm\)"):
        fits.rtt(np.linspace(-59.9, -40.0, 200), np.full(200, 0.004))
