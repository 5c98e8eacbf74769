"""What ``cohortsim calibrate`` writes: the profile YAML and a report folder beside it.

The report folder (``<profile stem>.calibration/`` unless given) holds:
- ``report.md``: every fitted number with its 95 % confidence interval, the sample count, the
  goodness of fit and the base profile's value; what was kept and why; the warnings;
- ``calibration.json``: the same, for tools;
- ``network.yaml``: the fitted radio parameters as a scenario's ``network:`` block;
- ``fit-*.png``: one figure per fit, the data against the fitted model.

Everything is computed before anything is written; the folder is filled aside and swapped in
whole, then the profile is renamed into place.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import yaml

from cohortsim.calibration.fit_profile import Calibration
from cohortsim.calibration.fits import Fit
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError

# where each fitted number goes in the profile or in the network block
TARGETS = {
    "mean_s": "stages.{stage}.{proc}.mean_s", "cv": "stages.{stage}.{proc}.cv",
    "cpu_idle_w": "power.cpu_idle_w", "cpu_peak_w": "power.cpu_peak_w",
    "gpu_idle_w": "power.gpu_idle_w", "gpu_peak_w": "power.gpu_peak_w",
    "platform_base_w": "power.platform_base_w", "motion_w_per_mps": "power.motion_w_per_mps",
    "capacity_wh": "battery.capacity_wh",
    "exponent": "network.path_loss.exponent", "reference_loss_db": "network.path_loss.reference_loss_db",
    "sigma_db": "network.shadowing.sigma_db",
    "base_s": "network.rtt.base_s", "knee_dbm": "network.rtt.knee_dbm",
    "slope_s_per_db": "network.rtt.slope_s_per_db",
}


def _target(f: Fit, name: str) -> str:
    if f.what.startswith("service"):
        _, stage, _, _, proc = f.what.split()
        return TARGETS[name].format(stage=stage, proc=proc)
    return TARGETS[name]


def _lookup(tree: dict[str, Any], dotted: str) -> Any:
    node: Any = tree
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node or node[key] is None:
            return None
        node = node[key]
    return node


def _num(v: float) -> str:
    return "∞" if math.isinf(v) else f"{v:.6g}"


def rows(cal: Calibration, base: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per fitted number: fit, target field, value, interval, n, goodness, base value."""
    out = []
    for f in cal.fits:
        for e in f.estimates:
            target = _target(f, e.name)
            out.append({"fit": f.what, "field": target, "value": e.value, "low": e.low, "high": e.high,
                        "unit": e.unit, "n": f.n, "gof_name": f.gof_name, "gof": f.gof, "poor": f.poor,
                        "base": _lookup(base, target)})
    return out


def markdown(cal: Calibration, table: list[dict[str, Any]], sources: list[str], base_name: str,
             out: Path) -> str:
    lines = [f"# Calibration of {cal.device}", "",
             f"Recordings: {', '.join(f'`{s}`' for s in sources)}. Base profile: `{base_name}`. "
             f"Fitted profile: `{out.name}`; fitted network block: `network.yaml`.", "",
             "| fit | field | value | 95 % CI | n | goodness of fit | base |", "|---|---|---|---|---|---|---|"]
    for r in table:
        flag = " (poor)" if r["poor"] else ""
        base = "" if r["base"] is None else _num(float(r["base"]))
        lines.append(f"| {r['fit']} | `{r['field']}` | {_num(r['value'])} {r['unit']} | "
                     f"[{_num(r['low'])}, {_num(r['high'])}] | {r['n']} | {r['gof_name']} {r['gof']:.3f}{flag} | {base} |")
    lines += ["", "## Kept from the base profile", ""]
    lines += [f"- {k}" for k in cal.kept] or ["- nothing"]
    lines += ["", "## Warnings", ""]
    lines += [f"- {w}" for w in cal.warnings] or ["- none: every fit is within its threshold "
                                                  "(R² >= 0.5; Kolmogorov-Smirnov distance <= 0.1)"]
    lines += ["", "## Use it", "",
              f"In a scenario: `profile: {out.name}` for the device, and the `network:` block of "
              "`network.yaml` (or `--set network.path_loss.exponent=...` and so on).", ""]
    return "\n".join(lines)


PROFILE_HEADER = "# Fitted by `cohortsim calibrate` from "
MARK_KIND = "calibration report"


def report_folder(out: Path, report_dir: Path | None) -> Path:
    """Where the report goes: ``report_dir``, or ``OUT-stem.calibration/`` beside the profile."""
    return Path(report_dir) if report_dir is not None else Path(out).with_name(Path(out).stem + ".calibration")


def check_targets(out: Path, report_dir: Path | None, force: bool) -> None:
    """Refuse (ConfigError) to overwrite what calibrate did not write, unless ``force``: a
    profile file without calibrate's header, or a non-empty folder without its mark."""
    folder = report_folder(out, report_dir)
    atomic.check_file_target(out, force, atomic.starts_with(PROFILE_HEADER), "calibrate")
    if not force and not atomic.replaceable(folder, MARK_KIND):
        raise ConfigError([f"--report-dir {folder} exists, is not empty and was not written by "
                           "`cohortsim calibrate`; choose another folder or pass --force to replace "
                           "it (and everything in it)"])


def write(cal: Calibration, out: Path, report_dir: Path | None, sources: list[str], base: dict[str, Any],
          base_name: str, force: bool = False) -> tuple[Path, Path]:
    """Write the profile and the report folder; returns both paths. ``base``: the base
    profile's fields, with the base network's under ``network`` (the report's "base" column).
    What calibrate did not write is replaced only with ``force`` (``check_targets``)."""
    from cohortsim.calibration.figures import calibration_figures  # matplotlib: only when writing

    out = Path(out)
    report_dir = report_folder(out, report_dir)
    check_targets(out, report_dir, force)
    table = rows(cal, base)
    profile_yaml = (PROFILE_HEADER + ", ".join(sources) + f" (device {cal.device},"
                    f" base profile {base_name}).\n# Every number, its 95 % interval and its sample count: "
                    f"{report_dir.name}/report.md\n"
                    + yaml.safe_dump(cal.profile.model_dump(mode="json"), sort_keys=False, allow_unicode=True))
    net_yaml = yaml.safe_dump({"network": cal.network.model_dump(mode="json")}, sort_keys=False)
    doc = {"device": cal.device, "recordings": sources, "base_profile": base_name, "profile": out.name,
           "fits": table, "kept": cal.kept, "warnings": cal.warnings}
    tmp = atomic.new_folder_beside(report_dir)
    try:
        (tmp / "report.md").write_text(markdown(cal, table, sources, base_name, out), encoding="utf-8")
        (tmp / "calibration.json").write_text(json.dumps(doc, indent=1, default=float) + "\n", encoding="utf-8")
        (tmp / "network.yaml").write_text(net_yaml, encoding="utf-8")
        for stem, fig in calibration_figures(cal.fits).items():
            fig.savefig(tmp / f"{stem}.png", dpi=110)
        tmp.chmod(0o755)
        atomic.mark(tmp, MARK_KIND)
        atomic.swap_in(tmp, report_dir)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    atomic.write_text(out, profile_yaml)
    return out, report_dir
