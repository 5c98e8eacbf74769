"""The estimators of ``cohortsim calibrate`` against independent computations: scipy's least
squares and t and chi-square quantiles, numpy's covariance, and sums worked by hand. Fast, and
first for a mutant of ``cohortsim.calibration``."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("scipy")

from scipy import stats  # noqa: E402

from cohortsim.calibration import fits  # noqa: E402
from cohortsim.calibration.fits import Estimate, Fit, FitError  # noqa: E402

X = np.arange(40.0) / 39.0
WIGGLE = 0.1 * np.sin(np.arange(40) * 1.7)  # residuals with a negative lag-1 correlation
SLOW = 0.1 * np.sin(np.arange(40) * 1.0)  # residuals that follow each other


def _t(dof: float) -> float:
    return float(stats.t.ppf(0.975, dof))


def test_a_line_is_scipys_least_squares_with_its_standard_errors():
    y = 3.0 + 2.0 * X + WIGGLE
    ln = fits.line(X, y, "w", "x")
    ref = stats.linregress(X, y)
    assert ln.a == pytest.approx(ref.intercept, abs=1e-12) and ln.b == pytest.approx(ref.slope, abs=1e-12)
    assert ln.se_a == pytest.approx(ref.intercept_stderr, rel=1e-12)
    assert ln.se_b == pytest.approx(ref.stderr, rel=1e-12)
    assert ln.r2 == pytest.approx(ref.rvalue**2, rel=1e-12)
    _, cov = np.polyfit(X, y, 1, cov=True)
    assert ln.cov_ab == pytest.approx(cov[0, 1], rel=1e-9)
    assert ln.residuals == pytest.approx(y - (ref.intercept + ref.slope * X), abs=1e-12)
    assert ln.n_eff == 40.0
    # a negative lag-1 correlation does not grow the sample: the same errors, correlated or not
    neg = fits.line(X, y, "w", "x", correlated=True)
    assert neg.n_eff == 40.0 and (neg.se_a, neg.se_b) == (ln.se_a, ln.se_b)
    flat = fits.line(X, np.full(40, 2.0), "w", "x")  # y never varies: R² is 1 (nothing to explain)
    assert (flat.a, flat.b, flat.r2) == (2.0, 0.0, 1.0)


def test_correlated_residuals_shrink_the_sample_to_n_1_minus_rho_over_1_plus_rho():
    y = 3.0 + 2.0 * X + SLOW
    ref = stats.linregress(X, y)
    res = y - (ref.intercept + ref.slope * X)
    rho = float(np.corrcoef(res[:-1], res[1:])[0, 1])
    assert 0.4 < rho < 0.6
    n_eff = 40 * (1 - rho) / (1 + rho)
    ln = fits.line(X, y, "w", "x", correlated=True)
    assert ln.n_eff == pytest.approx(n_eff, rel=1e-12)
    assert ln.se_b == pytest.approx(ref.stderr * math.sqrt(40 / n_eff), rel=1e-9)
    assert ln.se_a == pytest.approx(ref.intercept_stderr * math.sqrt(40 / n_eff), rel=1e-9)
    assert fits.line(X, y, "w", "x").n_eff == 40.0  # only when asked
    # all but perfectly correlated: at least 3 samples' worth
    very = fits.line(X, 3.0 + 2.0 * X + 0.1 * np.sin(np.arange(40) * 0.05), "w", "x", correlated=True)
    assert very.n_eff == 3.0


def test_power_and_platform_intervals_are_t_intervals_of_the_line():
    y = 4.0 + 17.5 * X + WIGGLE
    ref = stats.linregress(X, y)
    t = _t(38)
    f = fits.power(X, y, "gpu")
    assert f.what == "power gpu" and f.n == 40 and f.gof_name == "R²" and f.gof == pytest.approx(ref.rvalue**2)
    assert not f.poor and f.warning is None
    idle, peak = f["gpu_idle_w"], f["gpu_peak_w"]
    assert (idle.unit, peak.unit) == ("W", "W")
    assert idle.value == pytest.approx(ref.intercept, abs=1e-12)
    assert (idle.low, idle.high) == pytest.approx((ref.intercept - t * ref.intercept_stderr,
                                                   ref.intercept + t * ref.intercept_stderr), rel=1e-9)
    _, cov = np.polyfit(X, y, 1, cov=True)  # cov of (slope, intercept)
    se_peak = math.sqrt(cov[0, 0] + cov[1, 1] + 2 * cov[0, 1])
    assert peak.value == pytest.approx(ref.intercept + ref.slope, abs=1e-12)
    assert (peak.low, peak.high) == pytest.approx((peak.value - t * se_peak, peak.value + t * se_peak), rel=1e-9)
    assert list(f.data) == ["x", "y", "fit"] and f.data["fit"] == pytest.approx([ref.intercept, ref.slope])
    assert f.data["x"].tolist() == X.tolist() and f.data["y"].tolist() == y.tolist()  # the figure's samples
    g = fits.platform(X, y)
    assert g.what == "power platform" and g.n == 40
    base, k = g["platform_base_w"], g["motion_w_per_mps"]
    assert (base.unit, k.unit) == ("W", "W/(m/s)")
    assert (base.low, base.value, base.high) == pytest.approx(
        (idle.low, idle.value, idle.high), rel=1e-12)
    assert (k.low, k.value, k.high) == pytest.approx(
        (ref.slope - t * ref.stderr, ref.slope, ref.slope + t * ref.stderr), rel=1e-9)
    noisy = fits.power(X, np.where(np.arange(40) % 2 == 0, 0.0, 10.0) + X, "cpu")  # R² far below 0.5
    assert noisy.poor and noisy.warning == f"power cpu: poor fit (R² {noisy.gof:.3f} < 0.5)"


def test_the_battery_capacity_and_its_interval_from_the_slope():
    t = np.arange(60.0)
    watts = np.full(60, 360.0)  # 0.1 Wh a second
    soc = 0.9 - np.arange(60) * 0.1 / 100.0 + 0.0001 * np.sin(np.arange(60) * 1.7)  # 100 Wh, a little noise
    f = fits.battery(t, soc, watts)
    energy = np.arange(60) * 360.0  # J: the trapezoid of a constant power
    ref = stats.linregress(energy, soc)
    tq = _t(58)
    cap = f["capacity_wh"]
    assert cap.unit == "Wh" and f.n == 60 and f.what == "battery"
    assert cap.value == pytest.approx(-1 / ref.slope / 3600, rel=1e-9) and cap.value == pytest.approx(100.0, rel=1e-3)
    assert cap.low == pytest.approx(-1 / (ref.slope - tq * ref.stderr) / 3600, rel=1e-9)
    assert cap.high == pytest.approx(-1 / (ref.slope + tq * ref.stderr) / 3600, rel=1e-9)
    assert f.data["x"] == pytest.approx(energy / 3600) and f.data["y"] == pytest.approx(soc)
    assert f.data["fit"] == pytest.approx([soc.mean() - ref.slope * energy.mean(), ref.slope * 3600])
    # two recordings: one slope, each its own level, and one dof fewer for the second level
    seg = np.repeat([0, 1], 60)
    two = fits.battery(np.concatenate([t, t]), np.concatenate([soc, soc - 0.5]), np.concatenate([watts, watts]), seg)
    both = stats.linregress(np.concatenate([energy, energy]) - energy.mean(), np.concatenate([soc, soc]) - soc.mean())
    se = both.stderr * math.sqrt(118 / 118)
    assert two["capacity_wh"].value == pytest.approx(cap.value, rel=1e-9)
    assert two["capacity_wh"].low == pytest.approx(-1 / (both.slope - _t(117) * se) / 3600, rel=1e-9)
    assert two.data["x"] == pytest.approx(energy / 3600) and two.data["y"] == pytest.approx(soc)  # the first only
    # an interval that reaches a flat SoC has no upper end
    loose = fits.battery(t, 0.9 - np.arange(60) * 1e-7 + 0.001 * np.sin(np.arange(60) * 1.7), watts)
    assert loose["capacity_wh"].high == math.inf
    with pytest.raises(FitError) as err:
        fits.battery(t, np.full(60, 0.5) + 1e-3 * np.arange(60), watts)
    assert str(err.value).startswith("battery: the SoC does not fall as energy is drawn (slope 2.77778e-06 per J)")


def test_fewer_than_30_samples_or_one_value_refused_naming_the_fit():
    with pytest.raises(FitError) as err:
        fits.line(X[:29], X[:29], "power cpu", "cpu_util")
    assert str(err.value) == "power cpu: 29 samples, at least 30 needed"
    assert fits.line(X[:30], X[:30] + 0.01 * np.sin(np.arange(30)), "w", "x").n_eff == 30.0
    with pytest.raises(FitError) as err:
        fits.line(np.full(30, 0.5), X[:30], "power gpu", "gpu_util")
    assert str(err.value) == ("power gpu: gpu_util never varies (0.5 in all 30 samples), so the fit cannot "
                              "separate its terms")


def test_an_estimate_covers_its_ends_and_a_fit_finds_its_numbers_by_name():
    e = Estimate("x", 1.0, 0.5, 2.0, "s")
    assert e.covers(0.5) and e.covers(2.0) and e.covers(1.0) and not e.covers(0.49) and not e.covers(2.01)
    f = Fit("service a on the gpu", [e, Estimate("y", 3.0, 2.0, 4.0, "")], 40, "KS distance", 0.2, True)
    assert f["y"].value == 3.0 and f["x"] is e
    assert f.warning == "service a on the gpu: poor fit (KS distance 0.200 > 0.1)"
    assert Fit("p", [e], 40, "R²", 0.25, True).warning == "p: poor fit (R² 0.250 < 0.5)"
    assert Fit("p", [e], 40, "R²", 0.25, False).warning is None and f.data == {}
    assert (fits.MIN_SAMPLES, fits.POOR_R2, fits.POOR_KS, fits.BOOTSTRAP) == (30, 0.5, 0.1, 200)


def test_the_lognormal_fit_and_its_cox_and_chi_square_intervals_by_hand():
    z = np.tile([-1.0, 1.0], 15)  # 30 samples, logs at mu -+ 0.3
    mu, s = math.log(0.2), 0.3
    x = np.exp(mu + s * z)
    f = fits.lognormal(x, "service a on the gpu")
    assert f.what == "service a on the gpu" and f.n == 30 and f.gof_name == "KS distance"
    s2, s2u = 0.09, 0.09 * 30 / 29  # the variance of the logs: ddof 0 (the MLE) and 1
    mean, cv = f["mean_s"], f["cv"]
    assert (mean.unit, cv.unit) == ("s", "")
    assert mean.value == pytest.approx(math.exp(mu + s2 / 2), rel=1e-12)
    half = 1.959964 * math.sqrt(s2u / 30 + s2u**2 / (2 * 29))  # Cox's interval of a log-normal mean
    assert (mean.low, mean.high) == pytest.approx((math.exp(mu + s2u / 2 - half), math.exp(mu + s2u / 2 + half)), rel=1e-12)
    assert cv.value == pytest.approx(math.sqrt(math.expm1(s2)), rel=1e-12)
    lo, hi = 29 * s2u / stats.chi2.ppf(0.975, 29), 29 * s2u / stats.chi2.ppf(0.025, 29)
    assert (cv.low, cv.high) == pytest.approx((math.sqrt(math.expm1(lo)), math.sqrt(math.expm1(hi))), rel=1e-12)
    ks = stats.kstest(np.log(x), "norm", args=(mu, s)).statistic
    assert f.gof == pytest.approx(ks, rel=1e-9) and f.poor == (ks > 0.1) and f.poor  # two points are no bell
    assert f.data["samples"].tolist() == x.tolist()
    assert f.data["mu"] == pytest.approx([mu]) and f.data["sigma"] == pytest.approx([s])
    for v in (0.1, 0.02):  # no spread: no KS distance to measure (log(0.02) x 30 / 30 is not log(0.02) to the bit)
        same = fits.lognormal(np.full(30, v), "s")
        assert same.gof == 0.0 and same["cv"].value == 0.0 and same["mean_s"].value == pytest.approx(v, rel=1e-12)
        assert not same.poor and (same["cv"].low, same["cv"].high) == (0.0, 0.0), v
    with pytest.raises(FitError) as err:
        fits.lognormal(np.concatenate([x[:29], [-0.5]]), "service b on the cpu")
    assert str(err.value) == "service b on the cpu: service times must be > 0 (got -0.5 s)"
    with pytest.raises(FitError) as err:
        fits.lognormal(np.concatenate([x[:29], [0.0]]), "s")
    assert str(err.value) == "s: service times must be > 0 (got 0 s)"
    with pytest.raises(FitError) as err:
        fits.lognormal(x[:29], "s")
    assert str(err.value) == "s: 29 samples, at least 30 needed"


def test_path_loss_is_a_line_in_log_distance_with_shrunk_dof_for_the_shadowing():
    d = np.concatenate([[0.5, 1.0], 2.0 + np.arange(60.0)])  # two at or inside the reference distance
    shadow = 3.0 * np.sin(np.arange(62) * 1.0)
    rssi = 22.0 - (40.0 + 10 * 3.0 * np.log10(d)) - shadow
    f = fits.path_loss(d, rssi, 22.0, 1.0)
    keep = d > 1.0
    x = 10 * np.log10(d[keep])
    ln = fits.line(x, rssi[keep], "path loss", "distance", correlated=True)
    assert 3.0 < ln.n_eff < 60.0  # the shadowing follows itself: fewer samples' worth
    assert f.n == 60 and f.what == "path loss" and f.gof == pytest.approx(ln.r2)
    t = _t(ln.n_eff - 2)
    e, pl0, sig = f["exponent"], f["reference_loss_db"], f["sigma_db"]
    assert (e.unit, pl0.unit, sig.unit) == ("", "dB", "dB")
    assert (e.low, e.value, e.high) == pytest.approx((-ln.b - t * ln.se_b, -ln.b, -ln.b + t * ln.se_b), rel=1e-12)
    assert (pl0.low, pl0.value, pl0.high) == pytest.approx(
        (22.0 - ln.a - t * ln.se_a, 22.0 - ln.a, 22.0 - ln.a + t * ln.se_a), rel=1e-12)
    ref = stats.linregress(x, rssi[keep])
    sigma = math.sqrt(float(((rssi[keep] - ref.intercept - ref.slope * x) ** 2).sum()) / 58)
    dof = ln.n_eff - 2
    assert sig.value == pytest.approx(sigma, rel=1e-9)
    assert (sig.low, sig.high) == pytest.approx((sigma * math.sqrt(dof / stats.chi2.ppf(0.975, dof)),
                                                 sigma * math.sqrt(dof / stats.chi2.ppf(0.025, dof))), rel=1e-9)
    assert f.data["x"].tolist() == d[keep].tolist() and f.data["d0"].tolist() == [1.0]
    assert f.data["y"].tolist() == rssi[keep].tolist()
    assert f.data["fit"] == pytest.approx([ln.a, ln.b])
    assert fits.path_loss(d * 2, rssi, 25.0, 2.0)["reference_loss_db"].value == pytest.approx(25.0 - ln.a, rel=1e-12)
    with pytest.raises(FitError) as err:
        fits.path_loss(d[:31], rssi[:31], 22.0, 1.0)  # 29 beyond the reference distance
    assert str(err.value) == "path loss (samples farther than the reference distance 1 m): 29 samples, at least 30 needed"
    near = 50.0 + 4.9 * np.arange(40) / 39  # spans 4.9 m at a mean of 52.45: under a tenth
    with pytest.raises(FitError) as err:
        fits.path_loss(near, rssi[:40], 22.0, 1.0)
    assert str(err.value) == ("path loss: the distance to the access point hardly varies (50 to 54.9 m), so the "
                              "exponent cannot be told from the reference loss")
    fits.path_loss(50.0 + 5.5 * np.arange(40) / 39, rssi[:40], 22.0, 1.0)  # 5.5 of 52.75: enough


def test_the_hinge_at_one_knee_by_hand():
    rssi = np.array([-70.0, -60.0, -50.0])
    # knee -55: h = 15, 5, 0; slope = 1/700, base = 1/140, sse = 1/35000
    sse, base, slope = fits._hinge_at(rssi, np.array([0.03, 0.01, 0.01]), -55.0)
    assert (sse, base, slope) == pytest.approx((1 / 35000, 1 / 140, 1 / 700), rel=1e-9)
    # an RTT that falls as the signal weakens: the slope is held at 0, the base is the mean
    assert fits._hinge_at(rssi, np.array([0.01, 0.02, 0.03]), -55.0) == pytest.approx((2e-4, 0.02, 0.0), rel=1e-9)
    # a knee below every sample: h is all 0, no slope (and no 0 / 0 on the way to it)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert fits._hinge_at(rssi, np.array([0.01, 0.02, 0.03]), -80.0) == pytest.approx((2e-4, 0.02, 0.0), rel=1e-9)
    # a knee half a dB above the weakest: h = 0.5, 0.3, 0 (a sum of squares of 0.127 dB²), slope 10 ms/dB
    sse, base, slope = fits._hinge_at(np.array([-60.0, -59.8, -50.0]), np.array([0.009, 0.007, 0.004]), -59.5)
    assert sse == pytest.approx(0.0, abs=1e-20) and (base, slope) == pytest.approx((0.004, 0.01), rel=1e-9)


def test_the_rtt_hinge_is_found_exactly_without_noise_and_its_bootstrap_is_seeded(monkeypatch):
    r = np.linspace(-80.0, -40.0, 81)
    y = 0.004 + 0.002 * np.maximum(0.0, -60.0 - r)
    f = fits.rtt(r, y)
    assert f.what == "rtt" and f.n == 81 and f.gof_name == "R²" and f.gof == pytest.approx(1.0) and not f.poor
    base, knee, slope = f["base_s"], f["knee_dbm"], f["slope_s_per_db"]
    assert (base.unit, knee.unit, slope.unit) == ("s", "dBm", "s/dB")
    assert base.value == pytest.approx(0.004, rel=1e-9) and knee.value == pytest.approx(-60.0, abs=1e-6)
    assert slope.value == pytest.approx(0.002, rel=1e-9)
    for e, width in ((base, 1e-8), (knee, 1e-3), (slope, 1e-8)):
        assert e.low <= e.value <= e.high and e.high - e.low < width, e
    assert f.data["fit"] == pytest.approx([0.004, -60.0, 0.002], rel=1e-6) and f.data["x"].tolist() == r.tolist()
    assert f.data["y"].tolist() == y.tolist()
    monkeypatch.setattr(fits, "BOOTSTRAP", 10)  # the rest needs no 200 resamples
    a, b = fits.rtt(r, y), fits.rtt(r, y)
    assert [(e.low, e.high) for e in a.estimates] == [(e.low, e.high) for e in b.estimates]  # seeded
    # off the grid of knees (every 0.05 dB from the 2nd percentile): refined between its neighbours
    off = fits.rtt(r, 0.004 + 0.002 * np.maximum(0.0, -60.013 - r))
    assert off["knee_dbm"].value == pytest.approx(-60.013, abs=2e-4)
    rng = np.random.default_rng(3)
    noisy = fits.rtt(r, 0.004 + 0.0002 * np.maximum(0.0, -60.0 - r) + rng.normal(0, 0.002, 81))
    assert noisy.poor and noisy.warning == f"rtt: poor fit (R² {noisy.gof:.3f} < 0.5)"


def test_the_rtt_fit_refuses_what_cannot_place_a_knee_or_a_slope():
    def refused(r, y):  # noqa: ANN001, ANN202
        with pytest.raises(FitError) as err:
            fits.rtt(r, y)
        return str(err.value)

    assert refused(np.linspace(-60.0, -59.5, 40), np.full(40, 0.01)) == (
        "rtt: RSSI spans only 0.48 dB, too little to place a knee")
    top = np.linspace(-60.0, -40.0, 200)
    for k in (5, 9):
        r = np.concatenate([top, np.linspace(-70.0, -61.0, k)])
        assert refused(r, 0.004 + 0.002 * np.maximum(0.0, -60.5 - r)) == (
            f"rtt: only {k} samples below the knee; the slope cannot be fitted")
    r = np.concatenate([top, np.linspace(-70.0, -61.0, 10)])
    assert fits.rtt(r, 0.004 + 0.002 * np.maximum(0.0, -60.5 - r))["knee_dbm"].value == pytest.approx(-60.5, abs=1e-3)
    assert refused(np.linspace(-59.9, -40.0, 200), np.full(200, 0.004)) == (
        "rtt: the RTT does not rise as the RSSI falls (RSSI -59.9 to -40.0 dBm): the knee is below every "
        "sample; a recording that reaches weaker signal is needed")
    assert refused(np.linspace(-80.0, -40.0, 29), np.full(29, 0.004)) == "rtt: 29 samples, at least 30 needed"


def test_r2_of_exactly_one_half_is_not_poor_and_each_line_fit_names_its_input():
    x = np.tile([0.0, 0.0, 1.0, 1.0], 10)
    y = np.tile([0.0, 1.0, 1.0, 2.0], 10)  # slope 1, residuals -+0.5: sse 10 of sst 20
    for f in (fits.power(x, y, "cpu"), fits.platform(x, y)):
        assert f.gof_name == "R²" and f.gof == 0.5 and not f.poor and f.warning is None, f.what
    g = fits.platform(X, 50.0 + 20.0 * X + WIGGLE)
    assert g.gof_name == "R²" and not g.poor and list(g.data) == ["x", "y", "fit"]
    assert g.data["x"].tolist() == X.tolist() and g.data["y"].tolist() == (50.0 + 20.0 * X + WIGGLE).tolist()
    assert g.data["fit"] == pytest.approx([g["platform_base_w"].value, g["motion_w_per_mps"].value], rel=1e-12)
    poor = fits.platform(X, np.where(np.arange(40) % 2 == 0, 0.0, 10.0) + X)
    assert poor.poor and poor.warning == f"power platform: poor fit (R² {poor.gof:.3f} < 0.5)"
    with pytest.raises(FitError) as err:
        fits.platform(np.zeros(40), X)
    assert str(err.value) == ("power platform: speed never varies (0 in all 40 samples), so the fit cannot "
                              "separate its terms")
    with pytest.raises(FitError) as err:
        fits.power(np.full(40, 0.5), X, "gpu")
    assert str(err.value).startswith("power gpu: gpu_util never varies (0.5 in all 40 samples)")
    with pytest.raises(FitError) as err:
        fits.battery(np.zeros(40), X, np.ones(40))
    assert str(err.value).startswith("battery: energy drawn never varies (0 in all 40 samples)")


def test_each_recording_is_centred_on_its_own_mean_before_the_pooled_slope():
    # two recordings of different lengths and power: the slope pools the within-recording
    # deviations (each recording's own mean energy and SoC taken out), by hand here
    t1, t2 = np.arange(40.0), np.arange(70.0)
    w1, w2 = np.full(40, 360.0), np.full(70, 720.0)
    e1, e2 = 360.0 * t1, 720.0 * t2  # J, the trapezoid of a constant power
    s1 = 0.9 - e1 / 360_000 + 1e-4 * np.sin(t1 * 1.7)
    s2 = 0.5 - e2 / 360_000 + 1e-4 * np.cos(t2 * 1.3)
    f = fits.battery(np.concatenate([t1, t2]), np.concatenate([s1, s2]), np.concatenate([w1, w2]),
                     np.repeat([0, 1], [40, 70]))
    dx = np.concatenate([e1 - e1.mean(), e2 - e2.mean()])
    dy = np.concatenate([s1 - s1.mean(), s2 - s2.mean()])
    slope = float((dx * dy).sum() / (dx * dx).sum())
    assert f["capacity_wh"].value == pytest.approx(-1 / slope / 3600, rel=1e-9)
    assert f.n == 110 and f.data["x"] == pytest.approx(e1 / 3600)  # the figure shows the first
    with pytest.raises(FitError) as err:
        fits.battery(t1, np.full(40, 0.5), w1)  # a SoC that never moves: slope 0
    assert str(err.value) == "battery: the SoC does not fall as energy is drawn (slope 0 per J)"


def test_the_battery_fit_at_r2_one_half_and_a_one_sample_first_recording():
    c = 2.0**-10
    seg = np.repeat(np.arange(10), 4)  # ten recordings of 0, 0, 1, 1 s at 2048 W: energy 0, 0, 2048, 2048 J
    f = fits.battery(np.tile([0.0, 0.0, 1.0, 1.0], 10), 0.5 + np.tile([c, 0.0, 0.0, -c], 10), np.full(40, 2048.0), seg)
    assert f.gof_name == "R²" and f.gof == 0.5 and not f.poor and f.warning is None  # slope -c/2048, residuals +-c/2
    assert f["capacity_wh"].value == pytest.approx(2048 / c / 3600, rel=1e-12)
    one = fits.battery(np.concatenate([[5.0], np.arange(40.0)]), np.concatenate([[0.7], 0.9 - np.arange(40.0) * 1e-3]),
                       np.full(41, 360.0), np.repeat([0, 1], [1, 40]))
    assert one.data["x"].tolist() == [0.0] and one.data["y"].tolist() == [0.7]  # the figure's: the first recording
    assert one["capacity_wh"].value == pytest.approx(360.0 / 1e-3 / 3600, rel=1e-9)


def test_a_battery_fit_that_explains_little_is_flagged():
    t = np.arange(60.0)
    soc = 0.9 - t * 1e-6 + 1e-3 * np.sin(t * 1.7)  # the fall is lost in the noise
    f = fits.battery(t, soc, np.full(60, 360.0))
    assert f.gof < 0.5 and f.poor and f.warning == f"battery: poor fit (R² {f.gof:.3f} < 0.5)"


def test_a_line_far_from_the_origin_is_still_scipys_least_squares():
    # stamps of a million seconds against readings near 1e8: the sums are taken about the means,
    # so the offsets cost no digits (a sum about the wrong centre is off by 1e-9 to 5 %)
    x, y = 1e6 + X, 1e8 + 2.0 * X + WIGGLE
    ln, ref = fits.line(x, y, "w", "x"), stats.linregress(x, y)
    assert ln.b == pytest.approx(ref.slope, rel=1e-12) and ln.a == pytest.approx(ref.intercept, rel=1e-12)


def test_the_path_loss_fit_is_judged_by_its_r2_and_flagged_below_one_half():
    d = np.tile([10.0, 10.0, 100.0, 100.0], 10)  # 10 log10(d / 1 m) = 10 and 20 dB, exactly
    f = fits.path_loss(d, np.tile([-60.0, -61.0, -61.0, -62.0], 10), 22.0, 1.0)  # residuals -+0.5: sse 10 of sst 20
    assert f.gof_name == "R²" and f.gof == 0.5 and not f.poor and f.warning is None
    assert f["exponent"].value == pytest.approx(0.1, rel=1e-12)
    assert f["reference_loss_db"].value == pytest.approx(22.0 + 59.5, rel=1e-12)
    poor = fits.path_loss(d, np.tile([-60.0, -70.0, -62.0, -70.0], 10), 22.0, 1.0)  # R² 10 / 830
    assert poor.gof == pytest.approx(1 / 83, rel=1e-9) and poor.poor
    assert poor.warning == "path loss: poor fit (R² 0.012 < 0.5)"


def test_a_path_loss_without_shadowing_and_one_whose_distance_spans_exactly_a_tenth():
    d = np.tile([10.0, 100.0], 20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no residuals to correlate: no 0 / 0 on the way
        f = fits.path_loss(d, np.where(d == 10.0, -60.0, -80.0), 22.0, 1.0)
    assert [(e.low, e.value, e.high) for e in f.estimates] == [(2.0, 2.0, 2.0), (62.0, 62.0, 62.0), (0.0, 0.0, 0.0)]
    assert f.gof == 1.0
    near = np.tile([19.0, 21.0], 20)  # spans 2 m at a mean of 20 m: exactly a tenth is enough
    fits.path_loss(near, np.where(near == 19.0, -60.0, -61.5) + np.tile([0.0, 0.0, 0.5, 0.5], 10), 22.0, 1.0)


def test_shadowing_that_follows_itself_leaves_three_samples_worth_and_one_degree_of_freedom():
    d = 2.0 + np.arange(60.0)
    rssi = 22.0 - (40.0 + 30.0 * np.log10(d)) - 3.0 * np.sin(np.arange(60) * 0.05)  # one slow swing
    f = fits.path_loss(d, rssi, 22.0, 1.0)
    ln = fits.line(10 * np.log10(d), rssi, "path loss", "distance", correlated=True)
    assert ln.n_eff == 3.0  # n (1 - rho) / (1 + rho) is below 3: held at 3, so t and chi-square have 1 dof
    e, sig = f["exponent"], f["sigma_db"]
    t1 = 12.706204736174698  # t's 97.5 % point at 1 degree of freedom
    assert _t(1) == pytest.approx(t1, rel=1e-12)
    assert (e.low, e.high) == pytest.approx((-ln.b - t1 * ln.se_b, -ln.b + t1 * ln.se_b), rel=1e-12)
    assert (sig.low, sig.high) == pytest.approx((sig.value / math.sqrt(stats.chi2.ppf(0.975, 1)),
                                                 sig.value / math.sqrt(stats.chi2.ppf(0.025, 1))), rel=1e-12)


# two RSSI values 1 dB apart (the 2nd and 98th percentiles exactly), RTTs of 1 and 2 / 256 s at
# -61 dBm and 0 and 1 / 256 s at -60 dBm: any knee between the two fits them as two means
TWO_R = np.repeat([-61.0, -60.0], 20)
TWO_Y = np.concatenate([np.tile([1.0, 2.0], 10), np.tile([0.0, 1.0], 10)]) / 256


def test_an_rtt_spread_of_exactly_1_db_places_a_knee_and_r2_one_half_is_not_poor():
    f = fits.rtt(TWO_R, TWO_Y)
    base, knee, slope = (f[n].value for n in ("base_s", "knee_dbm", "slope_s_per_db"))
    assert -61.0 < knee < -60.0
    assert base == pytest.approx(0.5 / 256, rel=1e-12) and base + slope * (knee + 61.0) == pytest.approx(1.5 / 256, rel=1e-9)
    assert f.gof_name == "R²" and f.gof == 0.5 and not f.poor and f.warning is None  # residuals -+0.5/256: sse 10 of 20


def test_the_rtt_spread_is_the_2nd_to_98th_percentile_so_one_stray_sample_is_not_spread():
    r = np.concatenate([np.linspace(-60.0, -59.5, 99), [-40.0]])
    with pytest.raises(FitError) as err:
        fits.rtt(r, np.full(100, 0.004))
    # 1.98 to 97.02 steps of 0.5/98 dB: 0.485 dB (the 99th percentile would reach 0.685 towards -40)
    assert str(err.value) == "rtt: RSSI spans only 0.48 dB, too little to place a knee"


def test_the_rtt_must_rise_by_a_hundredth_of_its_base_from_the_knee_to_the_weakest_sample(monkeypatch):
    monkeypatch.setattr(fits, "BOOTSTRAP", 10)  # the intervals are not looked at
    r = np.linspace(-80.0, -40.0, 201)
    rises = 0.004 + 4e-6 * np.maximum(0.0, -60.0 - r)  # 20 dB below the knee: 8e-5 s, 2 % of the base
    assert fits.rtt(r, rises)["knee_dbm"].value == pytest.approx(-60.0, abs=2e-4)
    msg = ("rtt: the RTT does not rise as the RSSI falls (RSSI -80.0 to -40.0 dBm): the knee is below every sample; "
           "a recording that reaches weaker signal is needed")
    with pytest.raises(FitError) as err:
        fits.rtt(r, 0.004 + 1e-6 * np.maximum(0.0, -60.0 - r))  # 2e-5 s: half a hundredth
    assert str(err.value) == msg
    with pytest.raises(FitError) as err:  # a knee 0.9 dB above the weakest: 0.9 x 4.2e-5 s < 4e-5 s
        fits.rtt(r, 0.004 + 4.2e-5 * np.maximum(0.0, -79.1 - r))
    assert str(err.value) == msg


def test_a_knee_at_either_end_of_the_grid_is_refined_between_its_neighbours(monkeypatch):
    monkeypatch.setattr(fits, "BOOTSTRAP", 10)
    r = np.linspace(-80.0, -40.0, 601)  # knees every 0.05 dB from -79.2 (2nd percentile) to -40.8
    for knee in (-79.18, -40.82):  # off the grid, beside its first and its last knee
        f = fits.rtt(r, 0.004 + 0.002 * np.maximum(0.0, knee - r))
        assert f["knee_dbm"].value == pytest.approx(knee, abs=2e-4), knee


def test_with_whole_dbm_readings_the_samples_at_the_knee_are_not_below_it():
    # radios report whole dBm: here the knee is exactly -70 dBm, the 2nd percentile, where 5 samples sit
    rest = np.repeat(np.arange(-69.0, -39.0), 15)
    r = np.concatenate([np.arange(-79.0, -70.0), [-70.0] * 5, rest])  # 9 below -70
    with pytest.raises(FitError) as err:
        fits.rtt(r, 0.004 + 0.002 * np.maximum(0.0, -70.0 - r))
    assert str(err.value) == "rtt: only 9 samples below the knee; the slope cannot be fitted"


def test_the_rtt_intervals_are_the_2_5th_to_97_5th_percentiles_of_resamples_of_every_sample(monkeypatch):
    monkeypatch.setattr(fits, "BOOTSTRAP", 40)
    r = np.linspace(-80.0, -40.0, 81)
    y = 0.004 + 0.0005 * np.maximum(0.0, -60.0 - r) + 0.001 * np.sin(np.arange(81) * 1.7)
    calls = []
    hinge = fits._hinge

    def spy(rssi, rtt, knees):  # noqa: ANN001, ANN202
        calls.append((rssi, rtt, hinge(rssi, rtt, knees)))
        return calls[-1][2]

    monkeypatch.setattr(fits, "_hinge", spy)
    f = fits.rtt(r, y)
    assert len(calls) == 41 and all(len(c[0]) == 81 for c in calls)
    drawn = np.concatenate([c[0] for c in calls[1:]])
    assert set(drawn.tolist()) == set(r.tolist())  # with replacement, from all 81 (the first too)
    pairs = {(a, b) for c in calls[1:] for a, b in zip(c[0].tolist(), c[1].tolist(), strict=True)}
    assert pairs <= set(zip(r.tolist(), y.tolist(), strict=True))  # each RSSI with its own RTT
    boot = np.array([c[2][1:] for c in calls[1:]])  # knee, base, slope of each resample
    lo, hi = np.percentile(boot, 2.5, axis=0), np.percentile(boot, 97.5, axis=0)
    for e, col in ((f["knee_dbm"], 0), (f["base_s"], 1), (f["slope_s_per_db"], 2)):
        assert lo[col] < e.value < hi[col], e  # the estimate inside: the ends are the percentiles themselves
        assert (e.low, e.high) == (lo[col], hi[col]), e


def test_the_rtt_r2_by_hand_and_no_warning_on_the_way(monkeypatch):
    monkeypatch.setattr(fits, "BOOTSTRAP", 10)
    r = np.linspace(-80.0, -40.0, 81)
    y = 0.004 + 0.0005 * np.maximum(0.0, -60.0 - r) + 0.001 * np.sin(np.arange(81) * 1.7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the bounded search's options are all known to scipy
        f = fits.rtt(r, y)
    base, knee, slope = (f[n].value for n in ("base_s", "knee_dbm", "slope_s_per_db"))
    sse = float(((y - base - slope * np.maximum(0.0, knee - r)) ** 2).sum())
    assert f.gof == pytest.approx(1 - sse / float(((y - y.mean()) ** 2).sum()), rel=1e-12)
    assert 0.5 < f.gof < 0.99
