"""One figure per fit of ``cohortsim calibrate``: the measured samples against the fitted model.

- service: the histogram of each (stage, processor)'s service times with the fitted log-normal
  density, one panel each;
- power: each rail's power against its utilisation, with the fitted line (idle at 0, peak at 1);
- platform: battery power less the compute module's against speed, with the fitted line;
- battery: SoC against the energy drawn, with the fitted line (its slope is -1 / capacity);
- path loss: RSSI against distance (log axis), the fitted law and +-1 sigma of shadowing;
- rtt: RTT against RSSI, with the fitted hinge.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from cohortsim.calibration.fits import Fit


def _title(ax, f: Fit) -> None:  # noqa: ANN001
    text = ", ".join(f"{e.name} {e.value:.4g} [{e.low:.4g}, {e.high:.4g}]" for e in f.estimates)
    ax.set_title(f"{f.what} (n = {f.n}, {f.gof_name} {f.gof:.3f})\n{text}", fontsize=8)


def service_figure(service: list[Fit]) -> Figure:
    cols = min(3, len(service))
    rows = math.ceil(len(service) / cols)
    fig = Figure(figsize=(4.6 * cols, 3.4 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, f in zip(axes, service, strict=False):
        x = f.data["samples"]
        ax.hist(x * 1000, bins=40, density=True, color="#9ecae1", label="measured")
        mu, sigma = float(f.data["mu"][0]), float(f.data["sigma"][0])
        grid = np.linspace(x.min(), x.max(), 200)
        if sigma > 0:
            pdf = np.exp(-((np.log(grid) - mu) ** 2) / (2 * sigma**2)) / (grid * sigma * math.sqrt(2 * math.pi))
            ax.plot(grid * 1000, pdf / 1000, color="#08519c", lw=1.5, label="fitted log-normal")
        ax.set_xlabel("service time (ms)")
        ax.set_ylabel("density (1/ms)")
        ax.legend(fontsize=7)
        _title(ax, f)
    for ax in axes[len(service):]:
        ax.set_visible(False)
    fig.suptitle("Service times: measured against the fitted log-normal")
    return fig


def _panel() -> tuple[Figure, object]:
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    return fig, fig.subplots()


def _finish(ax, f: Fit, xlabel: str, ylabel: str) -> None:  # noqa: ANN001
    """Labels, grid, legend and the fit's numbers as the title."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    _title(ax, f)


def _scatter(ax, x: np.ndarray, y: np.ndarray) -> None:  # noqa: ANN001
    step = max(1, len(x) // 3000)  # a few thousand points say it all
    ax.scatter(x[::step], y[::step], s=4, alpha=0.35, color="#636363", label="measured")


def line_figure(f: Fit, xlabel: str, ylabel: str, x_range: tuple[float, float] | None = None) -> Figure:
    fig, ax = _panel()
    x, y = f.data["x"], f.data["y"]
    _scatter(ax, x, y)
    a, b = f.data["fit"]
    lo, hi = x_range or (float(x.min()), float(x.max()))
    grid = np.linspace(lo, hi, 50)
    ax.plot(grid, a + b * grid, color="#cb181d", lw=1.6, label="fitted line")
    _finish(ax, f, xlabel, ylabel)
    return fig


def path_loss_figure(f: Fit) -> Figure:
    fig, ax = _panel()
    d, r = f.data["x"], f.data["y"]
    _scatter(ax, d, r)
    a, b = f.data["fit"]
    d0 = float(f.data["d0"][0])
    grid = np.geomspace(d.min(), d.max(), 100)
    mean = a + b * 10 * np.log10(grid / d0)
    sigma = f["sigma_db"].value
    ax.plot(grid, mean, color="#cb181d", lw=1.6, label="fitted path loss")
    ax.fill_between(grid, mean - sigma, mean + sigma, color="#cb181d", alpha=0.15, label="± 1 σ shadowing")
    ax.set_xscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    ticks = [v for v in (1, 2, 3, 5, 10, 20, 30, 50, 100, 200, 500) if d.min() <= v <= d.max()]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    _finish(ax, f, "distance to the access point (m, log scale)", "RSSI (dBm)")
    return fig


def rtt_figure(f: Fit) -> Figure:
    fig, ax = _panel()
    r, y = f.data["x"], f.data["y"]
    _scatter(ax, r, 1000 * y)
    base, knee, slope = f.data["fit"]
    grid = np.linspace(r.min(), r.max(), 200)
    ax.plot(grid, 1000 * (base + slope * np.maximum(0.0, knee - grid)), color="#cb181d", lw=1.6,
            label="fitted hinge")
    ax.axvline(knee, color="black", lw=0.8, ls=(0, (4, 3)))
    _finish(ax, f, "RSSI (dBm)", "RTT (ms)")
    return fig


def calibration_figures(fits: list[Fit]) -> dict[str, Figure]:
    """File stem -> figure, one per kind of fit made."""
    out: dict[str, Figure] = {}
    service = [f for f in fits if f.what.startswith("service")]
    if service:
        out["fit-service"] = service_figure(service)
    for f in fits:
        if f.what.startswith("power ") and f.what != "power platform":
            proc = f.what.split()[1]
            out[f"fit-power-{proc}"] = line_figure(f, f"{proc.upper()} utilisation", f"{proc.upper()} rail power (W)", (0.0, 1.0))
        elif f.what == "power platform":
            out["fit-platform"] = line_figure(f, "speed (m/s)", "battery power less compute module (W)")
        elif f.what == "battery":
            out["fit-battery"] = line_figure(f, "energy drawn (Wh)", "state of charge")
        elif f.what == "path loss":
            out["fit-path-loss"] = path_loss_figure(f)
        elif f.what == "rtt":
            out["fit-rtt"] = rtt_figure(f)
    return out
