"""The figures ``cohortsim calibrate`` writes beside its report, looked at through matplotlib's
artists: which figures, their titles and labels, the samples and the fitted model drawn, sizes
and styles. Exact fits (no noise) make the titles' numbers exact."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("scipy")
pytest.importorskip("matplotlib")

from cohortsim.calibration import figures, fits  # noqa: E402

RED, GREY = "#cb181d", "#636363"
U = np.tile([0.0, 0.25, 0.5, 1.0], 10)  # 40 utilisations


@pytest.fixture(scope="module")
def made():  # noqa: ANN201 - one fit of each kind, with the bootstrap cut (the figures draw its numbers only)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(fits, "BOOTSTRAP", 10)
        i = np.arange(60.0)
        d = 2.0 + i
        r = np.linspace(-80.0, -40.0, 81)
        return {
            "service": fits.lognormal(np.exp(np.log(0.05) + 0.2 * np.tile([-1.0, 1.0], 15)), "service clip_text on the gpu"),
            "flat": fits.lognormal(np.full(30, 0.02), "service yolo on the cpu"),
            "cpu": fits.power(U, 10.0 + 100.0 * U, "cpu"),
            "gpu": fits.power(U, 4.0 + 16.0 * U, "gpu"),
            "platform": fits.platform(U * 2.0, 50.0 + 20.0 * U * 2.0 + np.tile([0.5, -0.5], 20)),
            "battery": fits.battery(i, 0.9 - i * 360.0 / 360_000 + 1e-4 * np.sin(i * 1.7), np.full(60, 360.0)),
            "path loss": fits.path_loss(d, 22.0 - 40.0 - 30.0 * np.log10(d) - 2.0 * np.sin(i * 1.7), 22.0, 1.0),
            "rtt": fits.rtt(r, 0.004 + 0.002 * np.maximum(0.0, -60.0 - r) + 1e-4 * np.sin(np.arange(81) * 1.7)),
        }


def _panel_style(fig, xlabel: str, ylabel: str, legend: list[str]):  # noqa: ANN001, ANN202
    """One axes of 6.4 x 4.2 in, constrained, labelled, gridded, with its legend; returns it."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    assert len(fig.axes) == 1 and list(fig.get_size_inches()) == [6.4, 4.2]
    assert isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == (xlabel, ylabel)
    assert ax.title.get_fontsize() == 8.0
    assert [t.get_text() for t in ax.get_legend().get_texts()] == legend
    assert {t.get_fontsize() for t in ax.get_legend().get_texts()} == {7.0}
    for axis in (ax.xaxis, ax.yaxis):
        grid = axis.get_gridlines()[0]
        assert grid.get_visible() and grid.get_alpha() == 0.3
    return ax


def _measured(ax, x, y) -> None:  # noqa: ANN001
    dots = ax.collections[0]
    assert dots.get_label() == "measured" and dots.get_offsets().tolist() == np.column_stack([x, y]).tolist()
    assert dots.get_sizes().tolist() == [4.0] and dots.get_alpha() == 0.35
    assert dots.get_facecolor()[0][:3].tolist() == pytest.approx([0x63 / 255] * 3)


def test_one_figure_per_kind_of_fit_named_by_file(made):
    kinds = ["service", "flat", "cpu", "gpu", "platform", "battery", "path loss", "rtt"]
    got = figures.calibration_figures([made[k] for k in kinds])
    assert list(got) == ["fit-service", "fit-power-cpu", "fit-power-gpu", "fit-platform", "fit-battery",
                         "fit-path-loss", "fit-rtt"]
    assert list(figures.calibration_figures([made["rtt"], made["cpu"]])) == ["fit-rtt", "fit-power-cpu"]
    assert figures.calibration_figures([]) == {}


def test_a_rail_figure_spans_no_load_to_full_load_with_the_fit_in_the_title(made):
    f = made["cpu"]
    ax = _panel_style(figures.calibration_figures([f])["fit-power-cpu"], "CPU utilisation", "CPU rail power (W)",
                      ["measured", "fitted line"])
    assert ax.get_title() == "power cpu (n = 40, R² 1.000)\ncpu_idle_w 10 [10, 10], cpu_peak_w 110 [110, 110]"
    _measured(ax, U, 10.0 + 100.0 * U)
    (line,) = ax.lines
    assert line.get_label() == "fitted line" and line.get_color() == RED and line.get_linewidth() == 1.6
    assert line.get_xdata().tolist() == np.linspace(0.0, 1.0, 50).tolist()
    assert line.get_ydata() == pytest.approx(10.0 + 100.0 * np.linspace(0.0, 1.0, 50), rel=1e-12)
    gpu = figures.calibration_figures([made["gpu"]])["fit-power-gpu"].axes[0]
    assert (gpu.get_xlabel(), gpu.get_ylabel()) == ("GPU utilisation", "GPU rail power (W)")
    with pytest.MonkeyPatch.context() as mp:  # a rail measured at 25 to 75 % only: the line still spans 0 to 100 %
        mp.setattr(fits, "BOOTSTRAP", 10)
        mid = fits.power(0.25 + U / 2, 10.0 + 50.0 * U, "cpu")
    assert figures.calibration_figures([mid])["fit-power-cpu"].axes[0].lines[0].get_xdata()[[0, -1]].tolist() == [0.0, 1.0]


def test_the_platform_and_battery_figures_draw_the_line_over_the_samples_range(made):
    f = made["platform"]
    ax = _panel_style(figures.calibration_figures([f])["fit-platform"], "speed (m/s)",
                      "battery power less compute module (W)", ["measured", "fitted line"])
    assert ax.get_title() == ("power platform (n = 40, R² 0.999)\nplatform_base_w 50.3 [50.08, 50.52], "
                              "motion_w_per_mps 19.66 [19.47, 19.85]")
    (line,) = ax.lines
    assert line.get_xdata().tolist() == np.linspace(0.0, 2.0, 50).tolist()
    a, b = f.data["fit"]
    assert line.get_ydata() == pytest.approx(a + b * np.linspace(0.0, 2.0, 50), rel=1e-12)
    bat = made["battery"]
    ax = _panel_style(figures.calibration_figures([bat])["fit-battery"], "energy drawn (Wh)", "state of charge",
                      ["measured", "fitted line"])
    _measured(ax, bat.data["x"], bat.data["y"])
    assert ax.lines[0].get_xdata()[[0, -1]].tolist() == [0.0, 5.9]  # 0 to 59 x 360 J


def test_the_path_loss_figure_is_on_a_log_distance_axis_with_a_band_of_one_sigma(made):
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    f = made["path loss"]
    ax = _panel_style(figures.calibration_figures([f])["fit-path-loss"], "distance to the access point (m, log scale)",
                      "RSSI (dBm)", ["measured", "fitted path loss", "± 1 σ shadowing"])
    d, r = f.data["x"], f.data["y"]
    _measured(ax, d, r)
    assert ax.get_xscale() == "log" and list(ax.xaxis.get_major_locator()()) == [2, 3, 5, 10, 20, 30, 50]
    assert isinstance(ax.xaxis.get_major_formatter(), ScalarFormatter)
    assert isinstance(ax.xaxis.get_minor_formatter(), NullFormatter)
    (line,) = ax.lines
    grid = np.geomspace(2.0, 61.0, 100)
    a, b = f.data["fit"]
    mean = a + b * 10 * np.log10(grid)
    assert line.get_color() == RED and line.get_linewidth() == 1.6
    assert line.get_xdata() == pytest.approx(grid, rel=1e-12) and line.get_ydata() == pytest.approx(mean, rel=1e-12)
    band = ax.collections[1]
    sigma = f["sigma_db"].value
    ys = band.get_paths()[0].vertices[:, 1]
    assert ys.min() == pytest.approx(mean.min() - sigma) and ys.max() == pytest.approx(mean.max() + sigma)
    assert band.get_alpha() == 0.15 and band.get_facecolor()[0][:3].tolist() == pytest.approx([0xcb / 255, 0x18 / 255, 0x1d / 255])


def test_the_rtt_figure_draws_the_hinge_in_ms_and_a_dashed_line_at_the_knee(made):
    f = made["rtt"]
    ax = _panel_style(figures.calibration_figures([f])["fit-rtt"], "RSSI (dBm)", "RTT (ms)", ["measured", "fitted hinge"])
    _measured(ax, f.data["x"], 1000 * f.data["y"])
    hinge, knee = ax.lines
    base, k, slope = f.data["fit"]
    grid = np.linspace(-80.0, -40.0, 200)
    assert hinge.get_color() == RED and hinge.get_linewidth() == 1.6 and hinge.get_xdata().tolist() == grid.tolist()
    assert hinge.get_ydata() == pytest.approx(1000 * (base + slope * np.maximum(0.0, k - grid)), rel=1e-12)
    assert knee.get_xdata() == [k, k] and knee.get_color() == "black" and knee.get_linewidth() == 0.8
    assert knee.get_linestyle() == "--" and knee._unscaled_dash_pattern == (0, (4, 3))  # 4 on, 3 off (in lw units)
    assert ax.get_title().startswith("rtt (n = 81, R² 1.000)\nbase_s 0.003999 [")


def test_the_service_figure_has_a_panel_per_stage_with_its_histogram_and_density(made):
    fig = figures.calibration_figures([made["service"], made["flat"]])["fit-service"]
    assert fig.get_suptitle() == "Service times: measured against the fitted log-normal"
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    assert fig.get_size_inches() == pytest.approx([9.2, 3.4]) and len(fig.axes) == 2
    assert isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    ax, flat = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("service time (ms)", "density (1/ms)")
    assert ax.get_title().startswith("service clip_text on the gpu (n = 30, KS distance ") and ax.title.get_fontsize() == 8.0
    x = made["service"].data["samples"]
    bars = ax.patches
    assert len(bars) == 40 and bars[0].get_x() == pytest.approx(1000 * x.min())
    assert bars[0].get_facecolor()[:3] == pytest.approx((0x9e / 255, 0xca / 255, 0xe1 / 255))  # light blue bars
    assert sum(b.get_height() * b.get_width() for b in bars) == pytest.approx(1.0)  # a density, per ms
    (pdf,) = ax.lines
    grid = np.linspace(x.min(), x.max(), 200)
    mu, sigma = math.log(0.05), 0.2
    assert pdf.get_xdata() == pytest.approx(1000 * grid, rel=1e-12) and pdf.get_linewidth() == 1.5
    want = np.exp(-((np.log(grid) - mu) ** 2) / (2 * sigma**2)) / (grid * sigma * math.sqrt(2 * math.pi)) / 1000
    assert pdf.get_ydata() == pytest.approx(want, rel=1e-9) and pdf.get_color() == "#08519c"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["measured", "fitted log-normal"]
    assert {t.get_fontsize() for t in ax.get_legend().get_texts()} == {7.0}
    assert not flat.lines and [t.get_text() for t in flat.get_legend().get_texts()] == ["measured"]  # no spread, no density
    four = figures.calibration_figures([made["service"]] * 4)["fit-service"]
    assert four.get_size_inches() == pytest.approx([13.8, 6.8]) and [a.get_visible() for a in four.axes] == [True] * 4 + [False] * 2
    assert list(figures.calibration_figures([made["service"]])["fit-service"].get_size_inches()) == [4.6, 3.4]


def test_thousands_of_samples_are_thinned_to_a_few_thousand_points():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(fits, "BOOTSTRAP", 10)
        x = np.linspace(0.0, 1.0, 6001)
        f = fits.power(x, 10.0 + 100.0 * x, "cpu")
    ax = figures.calibration_figures([f])["fit-power-cpu"].axes[0]
    assert ax.collections[0].get_offsets()[:, 0].tolist() == x[::2].tolist()


def test_the_log_distance_ticks_are_the_round_distances_within_the_samples_ends_inclusive():
    # a reference distance of 0.5 m: the law is drawn in log10(d / d0), and the ends are ticks themselves
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(fits, "BOOTSTRAP", 10)
        for d, ticks in ((np.geomspace(1.0, 500.0, 60), [1, 2, 3, 5, 10, 20, 30, 50, 100, 200, 500]),
                         (np.geomspace(2.0, 50.0, 60), [2, 3, 5, 10, 20, 30, 50])):
            f = fits.path_loss(d, 20.0 - 30.0 * np.log10(d / 0.5) + np.sin(np.arange(60) * 1.7), 22.0, 0.5)
            ax = figures.calibration_figures([f])["fit-path-loss"].axes[0]
            assert list(ax.xaxis.get_major_locator()()) == ticks
            a, b = f.data["fit"]
            line = ax.lines[0]
            assert line.get_ydata() == pytest.approx(a + b * 10 * np.log10(line.get_xdata() / 0.5), rel=1e-12)
            assert ax.xaxis.get_minor_ticks()[0].gridline.get_visible()  # the log axis's minor grid too
