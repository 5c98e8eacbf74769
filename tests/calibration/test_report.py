"""What ``cohortsim calibrate`` writes, piece by piece: the rows of the report, its Markdown,
where each number goes, and which targets it refuses to replace."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace as NS

import pytest

pytest.importorskip("scipy")

from cohortsim.calibration import report  # noqa: E402
from cohortsim.calibration.fits import Estimate, Fit  # noqa: E402
from cohortsim.core.errors import ConfigError  # noqa: E402


def _cal(kept=(), poor=False):  # noqa: ANN001, ANN202 - what rows and markdown read of a Calibration
    service = Fit("service clip_text on the gpu", [Estimate("mean_s", 0.05, 0.04, 0.0625, "s"),
                                                   Estimate("cv", 0.2, 0.15, 0.3, "")], 30, "KS distance", 0.05, False)
    bat = Fit("battery", [Estimate("capacity_wh", 100.0, 90.0, math.inf, "Wh")], 60, "R²", 0.99, False)
    loss = Fit("path loss", [Estimate("exponent", 3.0, 2.9, 3.1, "")], 60, "R²", 0.25 if poor else 0.9, poor)
    fits = [service, bat, loss]
    return NS(device="d", fits=fits, kept=list(kept), warnings=[f.warning for f in fits if f.warning])


BASE = {"stages": {"clip_text": {"gpu": {"mean_s": 0.04, "cv": None}}}, "battery": {"capacity_wh": 270},
        "network": {"path_loss": {"exponent": 2.7}}}


def test_each_fitted_number_is_a_row_with_its_target_and_base_value():
    rows = report.rows(_cal(), BASE)
    assert [(r["fit"], r["field"], r["value"], r["low"], r["high"], r["unit"], r["n"], r["base"]) for r in rows] == [
        ("service clip_text on the gpu", "stages.clip_text.gpu.mean_s", 0.05, 0.04, 0.0625, "s", 30, 0.04),
        ("service clip_text on the gpu", "stages.clip_text.gpu.cv", 0.2, 0.15, 0.3, "", 30, None),  # None: no base
        ("battery", "battery.capacity_wh", 100.0, 90.0, math.inf, "Wh", 60, 270),
        ("path loss", "network.path_loss.exponent", 3.0, 2.9, 3.1, "", 60, 2.7)]
    assert [(r["gof_name"], r["gof"], r["poor"]) for r in rows][1:3] == [("KS distance", 0.05, False), ("R²", 0.99, False)]
    assert report._lookup({"a": {"b": 1}}, "a.b") == 1 and report._lookup({"a": {"b": 1}}, "a.c") is None
    assert report._lookup({"a": 5}, "a.b") is None and report._lookup({"a": None}, "a") is None
    assert report._num(math.inf) == "∞" and report._num(1234567.0) == "1.23457e+06" and report._num(0.05) == "0.05"


def test_the_markdown_lists_the_numbers_what_was_kept_and_the_warnings():
    cal = _cal()
    md = report.markdown(cal, report.rows(cal, BASE), ["a.mcap", "b"], "husky", Path("/x/d.yaml"))
    assert md.split("\n") == [
        "# Calibration of d", "",
        "Recordings: `a.mcap`, `b`. Base profile: `husky`. Fitted profile: `d.yaml`; fitted network block: "
        "`network.yaml`.", "",
        "| fit | field | value | 95 % CI | n | goodness of fit | base |", "|---|---|---|---|---|---|---|",
        "| service clip_text on the gpu | `stages.clip_text.gpu.mean_s` | 0.05 s | [0.04, 0.0625] | 30 | KS distance 0.050 | 0.04 |",
        "| service clip_text on the gpu | `stages.clip_text.gpu.cv` | 0.2  | [0.15, 0.3] | 30 | KS distance 0.050 |  |",
        "| battery | `battery.capacity_wh` | 100 Wh | [90, ∞] | 60 | R² 0.990 | 270 |",
        "| path loss | `network.path_loss.exponent` | 3  | [2.9, 3.1] | 60 | R² 0.900 | 2.7 |",
        "", "## Kept from the base profile", "", "- nothing",
        "", "## Warnings", "", "- none: every fit is within its threshold (R² >= 0.5; Kolmogorov-Smirnov distance <= 0.1)",
        "", "## Use it", "",
        "In a scenario: `profile: d.yaml` for the device, and the `network:` block of `network.yaml` (or "
        "`--set network.path_loss.exponent=...` and so on).", ""]
    poor = _cal(kept=["radio: kept from the base profile (--keep)", "x"], poor=True)
    md = report.markdown(poor, report.rows(poor, BASE), ["a"], "husky", Path("d.yaml")).splitlines()
    assert "| path loss | `network.path_loss.exponent` | 3  | [2.9, 3.1] | 60 | R² 0.250 (poor) | 2.7 |" in md
    at = md.index("## Kept from the base profile")
    assert md[at + 2:at + 4] == ["- radio: kept from the base profile (--keep)", "- x"]
    at = md.index("## Warnings")
    assert md[at + 2] == "- path loss: poor fit (R² 0.250 < 0.5)"


def test_the_report_goes_beside_the_profile_and_nothing_foreign_is_replaced(tmp_path):
    assert report.report_folder(tmp_path / "my.yaml", None) == tmp_path / "my.calibration"
    assert report.report_folder(tmp_path / "my.yaml", tmp_path / "r") == tmp_path / "r"
    report.check_targets(tmp_path / "new.yaml", None, False)  # nothing there: fine
    (tmp_path / "new.calibration").mkdir()
    (tmp_path / "new.calibration" / "thesis.tex").write_text("x")
    with pytest.raises(ConfigError) as err:
        report.check_targets(tmp_path / "new.yaml", None, False)
    assert str(err.value) == (f"--report-dir {tmp_path / 'new.calibration'} exists, is not empty and was not written "
                              "by `cohortsim calibrate`; choose another folder or pass --force to replace it (and "
                              "everything in it)")
    report.check_targets(tmp_path / "new.yaml", None, True)  # forced
    (tmp_path / "old.yaml").write_text(report.PROFILE_HEADER + "x\nname: old\n")
    report.check_targets(tmp_path / "old.yaml", None, False)  # calibrate's own: replaced
    (tmp_path / "mine.yaml").write_text("name: mine\n")
    with pytest.raises(ConfigError, match="exists and was not written by"):
        report.check_targets(tmp_path / "mine.yaml", None, False)
    assert report.PROFILE_HEADER == "# Fitted by `cohortsim calibrate` from " and report.MARK_KIND == "calibration report"


def test_write_puts_the_profile_and_the_report_where_asked_and_refuses_foreign_targets(tmp_path):
    import json

    import yaml

    import cohortsim as cs
    from cohortsim.calibration.fit_profile import Calibration
    from cohortsim.config.loading import load_device

    base = load_device("stage/husky")
    cal = Calibration("d", base.model_copy(update={"name": "d-fit", "description": "Husky — fitted"}),
                      cs.load_scenario("fault-sprint").network, [],
                      ["radio: kept from the base profile (--keep)"])
    out, folder = report.write(cal, tmp_path / "d.yaml", tmp_path / "rep", ["a.mcap", "b"], {}, "husky")
    assert (out, folder) == (tmp_path / "d.yaml", tmp_path / "rep")
    assert sorted(p.name for p in folder.iterdir()) == [".cohortsim", "calibration.json", "network.yaml", "report.md"]
    text = out.read_text()
    assert text.startswith("# Fitted by `cohortsim calibrate` from a.mcap, b (device d, base profile husky).\n"
                           "# Every number, its 95 % interval and its sample count: rep/report.md\nname: d-fit\n")
    assert yaml.safe_load(text) == cal.profile.model_dump(mode="json")
    assert list(yaml.safe_load(text)) == list(cal.profile.model_dump())  # in the profile's own order
    assert "description: Husky — fitted\n" in text  # as written, not escaped
    net = yaml.safe_load((folder / "network.yaml").read_text())
    assert net == {"network": cal.network.model_dump(mode="json")} and list(net["network"]) == list(cal.network.model_dump())
    assert json.loads((folder / "calibration.json").read_text()) == {
        "device": "d", "recordings": ["a.mcap", "b"], "base_profile": "husky", "profile": "d.yaml", "fits": [],
        "kept": ["radio: kept from the base profile (--keep)"], "warnings": []}
    assert (folder / "report.md").read_text() == report.markdown(cal, [], ["a.mcap", "b"], "husky", out)
    assert "Base profile: `husky`. Fitted profile: `d.yaml`" in (folder / "report.md").read_text()
    assert folder.stat().st_mode & 0o777 == 0o755
    # beside the profile when no folder is given; what calibrate wrote it replaces
    _, beside = report.write(cal, tmp_path / "e.yaml", None, ["a"], {}, "husky")
    assert beside == tmp_path / "e.calibration" and (beside / "report.md").is_file()
    report.write(cal, tmp_path / "d.yaml", tmp_path / "rep", ["a"], {}, "husky")
    # a folder it did not write, or a profile it did not write: refused unless forced
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("x")
    with pytest.raises(ConfigError, match="--report-dir .*mine exists, is not empty and was not written"):
        report.write(cal, tmp_path / "f.yaml", mine, ["a"], {}, "husky")
    assert not (tmp_path / "f.yaml").exists() and (mine / "thesis.tex").exists()
    report.write(cal, tmp_path / "f.yaml", mine, ["a"], {}, "husky", True)
    assert not (mine / "thesis.tex").exists() and (mine / "report.md").is_file()
    (tmp_path / "own.yaml").write_text("name: own\n")
    with pytest.raises(ConfigError) as err:
        report.write(cal, tmp_path / "own.yaml", None, ["a"], {}, "husky")
    assert str(err.value) == (f"--out {tmp_path / 'own.yaml'} exists and was not written by `cohortsim calibrate`; "
                              "choose another file or pass --force to replace it")
    assert (tmp_path / "own.yaml").read_text() == "name: own\n" and not (tmp_path / "own.calibration").exists()
    report.write(cal, tmp_path / "own.yaml", None, ["a"], {}, "husky", True)  # forced
    assert (tmp_path / "own.yaml").read_text().startswith(report.PROFILE_HEADER)


def test_the_figures_are_saved_at_110_dpi_and_a_failed_write_leaves_nothing_beside(tmp_path, monkeypatch):
    import json

    import numpy as np
    from matplotlib.figure import Figure

    import cohortsim as cs
    from cohortsim.calibration import figures
    from cohortsim.calibration.fit_profile import Calibration
    from cohortsim.config.loading import load_device

    base = load_device("stage/husky")
    x = np.linspace(0.0, 1.0, 30)
    f = Fit("power cpu", [Estimate("cpu_idle_w", 10.0, 9.0, 11.0, "W"), Estimate("cpu_peak_w", 110.0, 100.0, 120.0, "W")],
            30, "R²", np.float32(0.875), False, {"x": x, "y": 10.0 + 100.0 * x, "fit": np.array([10.0, 100.0])})
    cal = Calibration("d", base, cs.load_scenario("fault-sprint").network, [f])
    monkeypatch.setattr(figures, "calibration_figures", lambda fits: {"fit-power-cpu": Figure(figsize=(2.0, 1.0))})
    _, folder = report.write(cal, tmp_path / "d.yaml", None, ["a"], {}, "husky")
    png = (folder / "fit-power-cpu.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and (int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")) == (220, 110)
    lines = (folder / "calibration.json").read_text().splitlines()
    assert lines[:2] == ["{", ' "device": "d",'] and json.loads("\n".join(lines))["fits"][0]["field"] == "power.cpu_idle_w"
    assert json.loads("\n".join(lines))["fits"][0]["gof"] == 0.875  # a numpy float32 written as a number

    class Broken(Figure):
        def savefig(self, *args, **kwargs):  # noqa: ANN002, ANN003, ANN202
            raise OSError("disk full")

    monkeypatch.setattr(figures, "calibration_figures", lambda fits: {"fit-power-cpu": Broken()})
    with pytest.raises(OSError, match="disk full"):
        report.write(cal, tmp_path / "e.yaml", None, ["a"], {}, "husky")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.calibration", "d.yaml"]  # no temporary, no e.yaml


def test_write_fills_the_base_column_from_the_base_profile(tmp_path, monkeypatch):
    import json

    import cohortsim as cs
    from cohortsim.calibration import figures
    from cohortsim.calibration.fit_profile import Calibration
    from cohortsim.config.loading import load_device

    monkeypatch.setattr(figures, "calibration_figures", lambda fits: {})  # the figures are another test's
    base = load_device("stage/husky")
    bat = Fit("battery", [Estimate("capacity_wh", 100.0, 90.0, 110.0, "Wh")], 60, "R²", 0.99, False)
    cal = Calibration("d", base, cs.load_scenario("fault-sprint").network, [bat], [])
    _, folder = report.write(cal, tmp_path / "d.yaml", None, ["a"], {"battery": {"capacity_wh": 270.0}}, "husky")
    row = json.loads((folder / "calibration.json").read_text())["fits"][0]
    assert (row["field"], row["value"], row["base"]) == ("battery.capacity_wh", 100.0, 270.0)
    assert "| battery | `battery.capacity_wh` | 100 Wh | [90, 110] | 60 | R² 0.990 | 270 |" in (
        (folder / "report.md").read_text().splitlines())
