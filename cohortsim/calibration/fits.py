"""The estimators of ``cohortsim calibrate``: each takes measured samples and returns a ``Fit``,
its numbers with 95 % confidence intervals, the sample count and a goodness of fit.

- Service times: log-normal by maximum likelihood. The mean's interval is Cox's for a
  log-normal mean, the CV's comes from the chi-square interval of the log-variance; the fit is
  judged by the Kolmogorov-Smirnov distance to the fitted law.
- Power, battery and path loss: ordinary least squares, with t intervals. For the path loss the
  residuals (the shadowing) are correlated in time, so the intervals use the effective sample
  size n (1 - rho) / (1 + rho), rho the lag-1 autocorrelation of the residuals.
- RTT: a hinge, base + slope x max(0, knee - RSSI), by least squares over a grid of knees, with
  percentile intervals from a seeded bootstrap.

A fit that is poor (``POOR_R2``, ``POOR_KS``) carries a warning; one that cannot be made (too
few samples, an input that never varies) raises ``FitError`` naming what is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MIN_SAMPLES = 30
"""Fewer samples than this and a fit is refused."""
POOR_R2 = 0.5
"""A regression explaining less than this share of the variance is flagged as poor."""
POOR_KS = 0.1
"""A service-time fit whose Kolmogorov-Smirnov distance exceeds this is flagged as poor."""
BOOTSTRAP = 200


class FitError(ValueError):
    """A fit that cannot be made from these samples (the message says why)."""


@dataclass(frozen=True)
class Estimate:
    """One fitted number and its 95 % confidence interval."""

    name: str
    value: float
    low: float
    high: float
    unit: str

    def covers(self, truth: float) -> bool:
        return self.low <= truth <= self.high


@dataclass
class Fit:
    """The numbers of one fit, how many samples made them, and how well the model fits."""

    what: str
    estimates: list[Estimate]
    n: int
    gof_name: str
    gof: float
    poor: bool
    data: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """The samples and the fitted curve, for its figure."""

    def __getitem__(self, name: str) -> Estimate:
        return next(e for e in self.estimates if e.name == name)

    @property
    def warning(self) -> str | None:
        if not self.poor:
            return None
        limit = f"> {POOR_KS}" if self.gof_name == "KS distance" else f"< {POOR_R2}"
        return f"{self.what}: poor fit ({self.gof_name} {self.gof:.3f} {limit})"


def _need(x: np.ndarray, what: str, minimum: int = MIN_SAMPLES) -> None:
    if len(x) < minimum:
        raise FitError(f"{what}: {len(x)} samples, at least {minimum} needed")


def _t(n_eff: float) -> float:
    from scipy import stats

    return float(stats.t.ppf(0.975, max(n_eff, 1.0)))


# ------------------------------------------------------------------ service times
def lognormal(samples: np.ndarray, what: str) -> Fit:
    """Log-normal service times: ``mean_s`` and ``cv`` by maximum likelihood."""
    from scipy import stats

    x = np.asarray(samples, dtype=float)
    _need(x, what)
    if np.any(x <= 0):
        raise FitError(f"{what}: service times must be > 0 (got {x.min():g} s)")
    logs = np.log(x)
    n = len(x)
    m, s2 = float(logs.mean()), float(logs.var())  # the MLE (ddof 0)
    s2u = float(logs.var(ddof=1))
    if float(np.ptp(logs)) == 0.0:  # all equal: a variance above 0 would be the mean's rounding, not spread
        m, s2, s2u = float(logs[0]), 0.0, 0.0
    mean = math.exp(m + s2 / 2)
    half = 1.959964 * math.sqrt(s2u / n + s2u**2 / (2 * (n - 1)))  # Cox
    lo_s2 = (n - 1) * s2u / stats.chi2.ppf(0.975, n - 1)
    hi_s2 = (n - 1) * s2u / stats.chi2.ppf(0.025, n - 1)
    cv = math.sqrt(math.expm1(s2))
    sigma = math.sqrt(s2)
    ks = float(stats.kstest(logs, "norm", args=(m, sigma)).statistic) if sigma > 0 else 0.0
    return Fit(what, [Estimate("mean_s", mean, math.exp(m + s2u / 2 - half), math.exp(m + s2u / 2 + half), "s"),
                      Estimate("cv", cv, math.sqrt(math.expm1(lo_s2)), math.sqrt(math.expm1(hi_s2)), "")],
               n, "KS distance", ks, ks > POOR_KS, {"samples": x, "mu": np.array([m]), "sigma": np.array([sigma])})


# ------------------------------------------------------------------ regressions
@dataclass(frozen=True)
class Line:
    """y = a + b x by least squares, with the standard errors of a and b and their covariance."""

    a: float
    b: float
    se_a: float
    se_b: float
    cov_ab: float
    r2: float
    residuals: np.ndarray
    n_eff: float


def line(x: np.ndarray, y: np.ndarray, what: str, xname: str, correlated: bool = False) -> Line:
    """Ordinary least squares. ``correlated``: shrink the sample size by the residuals' lag-1
    autocorrelation (for samples in time order of a correlated process)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    _need(x, what)
    if float(np.ptp(x)) == 0.0:
        raise FitError(f"{what}: {xname} never varies ({x[0]:g} in all {len(x)} samples), so the "
                       "fit cannot separate its terms")
    n = len(x)
    xm, ym = x.mean(), y.mean()
    sxx = float(((x - xm) ** 2).sum())
    b = float(((x - xm) * (y - ym)).sum() / sxx)
    a = float(ym - b * xm)
    res = y - (a + b * x)
    sse = float((res**2).sum())
    sst = float(((y - ym) ** 2).sum())
    r2 = 1.0 - sse / sst if sst > 0 else 1.0
    n_eff = float(n)
    if correlated and n > 3 and sse > 0:
        rho = float(np.corrcoef(res[:-1], res[1:])[0, 1])
        if rho > 0:
            n_eff = max(3.0, n * (1 - rho) / (1 + rho))
    s2 = sse / max(n - 2, 1) * (n / n_eff)
    se_b = math.sqrt(s2 / sxx)
    se_a = math.sqrt(s2 * (1.0 / n + xm**2 / sxx))
    return Line(a, b, se_a, se_b, -xm * s2 / sxx, r2, res, n_eff)


def power(util: np.ndarray, watts: np.ndarray, processor: str) -> Fit:
    """A rail's idle and peak power: watts = idle + (peak - idle) x utilisation."""
    what = f"power {processor}"
    ln = line(util, watts, what, f"{processor}_util")
    t = _t(ln.n_eff - 2)
    peak = ln.a + ln.b
    se_peak = math.sqrt(max(ln.se_a**2 + ln.se_b**2 + 2 * ln.cov_ab, 0.0))
    return Fit(what, [Estimate(f"{processor}_idle_w", ln.a, ln.a - t * ln.se_a, ln.a + t * ln.se_a, "W"),
                      Estimate(f"{processor}_peak_w", peak, peak - t * se_peak, peak + t * se_peak, "W")],
               len(util), "R²", ln.r2, ln.r2 < POOR_R2, {"x": np.asarray(util), "y": np.asarray(watts),
                                                          "fit": np.array([ln.a, ln.b])})


def platform(speed: np.ndarray, watts: np.ndarray) -> Fit:
    """Platform power at rest and per m/s: watts = base + k x speed (watts: battery power less
    the compute module's)."""
    what = "power platform"
    ln = line(speed, watts, what, "speed")
    t = _t(ln.n_eff - 2)
    return Fit(what, [Estimate("platform_base_w", ln.a, ln.a - t * ln.se_a, ln.a + t * ln.se_a, "W"),
                      Estimate("motion_w_per_mps", ln.b, ln.b - t * ln.se_b, ln.b + t * ln.se_b, "W/(m/s)")],
               len(speed), "R²", ln.r2, ln.r2 < POOR_R2, {"x": np.asarray(speed), "y": np.asarray(watts),
                                                "fit": np.array([ln.a, ln.b])})


def battery(t_s: np.ndarray, soc: np.ndarray, watts: np.ndarray, segment: np.ndarray | None = None) -> Fit:
    """Usable pack energy: SoC falls by (energy drawn) / capacity; the energy is the trapezoid
    integral of the battery power. ``segment`` numbers the recordings: each has its own
    starting charge, so the fit takes out each one's mean (one slope, one intercept each)."""
    what = "battery"
    t_s, soc, watts = (np.asarray(v, dtype=float) for v in (t_s, soc, watts))
    seg = np.zeros(len(t_s), dtype=int) if segment is None else np.asarray(segment)
    energy_j = np.zeros(len(t_s))
    x, y = np.zeros(len(t_s)), np.zeros(len(t_s))
    for k in np.unique(seg):
        i = np.flatnonzero(seg == k)
        e = np.concatenate([[0.0], np.cumsum(0.5 * (watts[i][1:] + watts[i][:-1]) * np.diff(t_s[i]))])
        energy_j[i] = e
        x[i], y[i] = e - e.mean(), soc[i] - soc[i].mean()
    ln = line(x, y, what, "energy drawn")
    if ln.b >= 0:
        raise FitError(f"{what}: the SoC does not fall as energy is drawn (slope {ln.b:g} per J)")
    t = _t(ln.n_eff - 2 - (len(np.unique(seg)) - 1))
    cap = -1.0 / ln.b / 3600.0
    worst = ln.b + t * ln.se_b
    lo = -1.0 / (ln.b - t * ln.se_b) / 3600.0
    hi = math.inf if worst >= 0 else -1.0 / worst / 3600.0
    first = seg == seg[0]
    return Fit(what, [Estimate("capacity_wh", cap, lo, hi, "Wh")], len(t_s), "R²", ln.r2, ln.r2 < POOR_R2,
               {"x": energy_j[first] / 3600.0, "y": soc[first],
                "fit": np.array([soc[first].mean() - ln.b * energy_j[first].mean(), ln.b * 3600.0])})


def path_loss(distance_m: np.ndarray, rssi_dbm: np.ndarray, k_dbm: float, d0_m: float) -> Fit:
    """Log-distance path loss: RSSI = k - PL0 - 10 n log10(d / d0) - X, X the shadowing of
    standard deviation sigma. ``k_dbm`` is the radiated power plus receive gain of the link."""
    what = "path loss"
    d, r = np.asarray(distance_m, dtype=float), np.asarray(rssi_dbm, dtype=float)
    keep = d > d0_m
    d, r = d[keep], r[keep]
    _need(d, f"{what} (samples farther than the reference distance {d0_m:g} m)")
    if float(np.ptp(d)) < 0.1 * float(d.mean()):
        raise FitError(f"{what}: the distance to the access point hardly varies ({d.min():.3g} to "
                       f"{d.max():.3g} m), so the exponent cannot be told from the reference loss")
    x = 10.0 * np.log10(d / d0_m)
    ln = line(x, r, what, "distance", correlated=True)
    t = _t(ln.n_eff - 2)
    n_exp = -ln.b
    pl0 = k_dbm - ln.a
    dof = max(ln.n_eff - 2, 1.0)
    sigma = math.sqrt(float((ln.residuals**2).sum()) / max(len(x) - 2, 1))
    from scipy import stats

    s_lo = sigma * math.sqrt(dof / stats.chi2.ppf(0.975, dof))
    s_hi = sigma * math.sqrt(dof / stats.chi2.ppf(0.025, dof))
    return Fit(what, [Estimate("exponent", n_exp, n_exp - t * ln.se_b, n_exp + t * ln.se_b, ""),
                      Estimate("reference_loss_db", pl0, pl0 - t * ln.se_a, pl0 + t * ln.se_a, "dB"),
                      Estimate("sigma_db", sigma, s_lo, s_hi, "dB")],
               len(x), "R²", ln.r2, ln.r2 < POOR_R2,
               {"x": d, "y": r, "fit": np.array([ln.a, ln.b]), "d0": np.array([d0_m])})


def _hinge_at(rssi: np.ndarray, rtt: np.ndarray, knee: float) -> tuple[float, float, float]:
    """(sse, base, slope) of the best hinge with this knee (slope >= 0)."""
    h = np.maximum(0.0, knee - rssi)
    hm, ym = h.mean(), rtt.mean()
    shh = float(((h - hm) ** 2).sum())
    slope = max(0.0, float(((h - hm) * (rtt - ym)).sum() / shh)) if shh > 0 else 0.0
    base = float(ym - slope * hm)
    return float(((rtt - base - slope * h) ** 2).sum()), base, slope


def _hinge(rssi: np.ndarray, rtt: np.ndarray, knees: np.ndarray) -> tuple[float, float, float, float]:
    """Best (sse, knee, base, slope): the best knee of the grid, then refined between its
    neighbours (the sum of squares is smooth in the knee between samples)."""
    from scipy.optimize import minimize_scalar

    sse = [_hinge_at(rssi, rtt, k)[0] if np.any(rssi < k) else math.inf for k in knees]
    j = int(np.argmin(sse))
    lo, hi = knees[max(j - 1, 0)], knees[min(j + 1, len(knees) - 1)]
    if hi > lo:
        res = minimize_scalar(lambda k: _hinge_at(rssi, rtt, k)[0], bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-4})
        knee = float(res.x) if res.fun <= sse[j] else float(knees[j])
    else:
        knee = float(knees[j])
    s, base, slope = _hinge_at(rssi, rtt, knee)
    return s, knee, base, slope


def rtt(rssi_dbm: np.ndarray, rtt_s: np.ndarray) -> Fit:
    """RTT against RSSI: base + slope x max(0, knee - RSSI)."""
    what = "rtt"
    r, y = np.asarray(rssi_dbm, dtype=float), np.asarray(rtt_s, dtype=float)
    _need(r, what)
    lo, hi = np.percentile(r, [2.0, 98.0])
    if hi - lo < 1.0:
        raise FitError(f"{what}: RSSI spans only {hi - lo:.2f} dB, too little to place a knee")
    knees = np.arange(lo, hi, 0.05)
    sse, knee, base, slope = _hinge(r, y, knees)
    rise = slope * max(0.0, knee - float(r.min()))  # the most the fitted hinge adds to the base
    if rise < max(1e-6, 0.01 * abs(base)):
        raise FitError(f"{what}: the RTT does not rise as the RSSI falls (RSSI {r.min():.1f} to "
                       f"{r.max():.1f} dBm): the knee is below every sample; a recording that reaches "
                       "weaker signal is needed")
    below = int((r < knee).sum())
    if below < 10:
        raise FitError(f"{what}: only {below} samples below the knee; the slope cannot be fitted")
    sst = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - sse / sst if sst > 0 else 1.0
    rng = np.random.default_rng(0)
    boot = []
    coarse = np.arange(lo, hi, 0.25)
    for _ in range(BOOTSTRAP):
        i = rng.integers(0, len(r), len(r))
        boot.append(_hinge(r[i], y[i], coarse)[1:])
    b = np.array(boot)
    q = np.percentile(b, [2.5, 97.5], axis=0)

    return Fit(what, [Estimate("base_s", base, min(q[0, 1], base), max(q[1, 1], base), "s"),
                      Estimate("knee_dbm", knee, min(q[0, 0], knee), max(q[1, 0], knee), "dBm"),
                      Estimate("slope_s_per_db", slope, min(q[0, 2], slope), max(q[1, 2], slope), "s/dB")],
               len(r), "R²", r2, r2 < POOR_R2, {"x": r, "y": y, "fit": np.array([base, knee, slope])})
