"""The report page: one self-contained HTML file per run or compare folder, checked as text and
then opened in a real headless browser (Debian's chromium, through playwright), offline."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from tests.clirun import run_cli

pytestmark = pytest.mark.heavy


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    run, cmp = root / "run", root / "cmp"
    p = run_cli("run", "fault-sprint", "--duration", "30", "--out", str(run), "--report")
    assert p.returncode == 0, p.stderr
    p = run_cli("compare", "fault-sprint", "--schedulers", "local,auction", "--seeds", "2", "--duration", "20",
                "--jobs", "1", "--out", str(cmp))
    assert p.returncode == 0, p.stderr
    p = run_cli("report", str(cmp))
    assert p.returncode == 0 and p.stdout.strip() == f"wrote {cmp / 'report.html'}"
    return run, cmp


def test_the_page_holds_everything_and_links_nothing_outside(folders):
    for folder in folders:
        page = (folder / "report.html").read_text(encoding="utf-8")
        assert not re.search(r"""(src|href)=["'](?!data:|#)""", page)  # no file, no URL: only data and anchors
        assert "http://" not in page and "https://" not in page
        figures = sorted(p.stem for p in folder.glob("*.png"))
        assert page.count('<img alt="') == len(figures) > 0
        assert "name: fault-sprint" in page  # the resolved scenario
        assert "<code class=\"command\">cohortsim " in page  # the command that made it
    run, cmp = (f.joinpath("report.html").read_text() for f in folders)
    events = run.split('id="events"')[1]
    assert "<td>fail:fail</td>" in events and "<td>join</td>" in events  # 30 s: before the leave at 45 s
    assert (run.index('id="fig-timeline"') < run.index('id="fig-latency-breakdown"') < run.index('id="fig-latency-over-time"')
            < run.index('id="fig-channel"')
            < run.index('id="fig-fleet-map"'))
    assert "± is the half-width of the 95 % confidence interval" in cmp
    assert cmp.index('id="fig-success"') < cmp.index('id="fig-timeline-auction"')


def test_the_tables_read_as_the_terminals_do(folders):
    """The comparison table has the terminal's columns and formats (one decimal, FPS against its
    goal, the latency column) and its key; event times are seconds to one decimal."""
    run, cmp = (f.joinpath("report.html").read_text() for f in folders)
    head = cmp.split("<thead>")[1].split("</thead>")[0]
    assert re.findall(r"<th[^>]*>([^<]*)</th>", head) == [
        "robot", "scheduler", "success %", "± 95 % CI", "FPS / goal", "latency p50/p95 s", "offload %",
        "CPU %", "GPU %", "compute Wh", "SoC drop %"]
    body = cmp.split("<tbody>")[1].split("</tbody>")[0]
    first = re.findall(r"<td[^>]*>([^<]*)</td>", body.split("</tr>")[0])
    assert all(re.fullmatch(r"-?\d+\.\d", c) for c in first[2:4] + first[6:]), first
    assert re.fullmatch(r"clip \d+\.\d\d/4 · sam \d+\.\d\d/2", first[4]), first[4]
    assert 'class="key">success: frames that finished within their latency budget' in cmp
    times = re.findall(r"<td>([^<]*)</td><td>[^<]*</td><td>(?:fail|join|leave)", run.split('id="events"')[1])
    assert times and all(re.fullmatch(r"\d+\.\d s", t) for t in times), times


def test_report_refuses_a_folder_without_results(tmp_path):
    p = run_cli("report", str(tmp_path))
    assert p.returncode == 2
    assert p.stderr.strip() == (f"error: {tmp_path}: no results.json or summary.json (give a folder written by "
                                "`cohortsim compare --out` or `cohortsim run --out`)")
    p = run_cli("run", "fault-sprint", "--duration", "1", "--report")
    assert p.returncode == 2 and "--report needs --out" in p.stderr


def _browser():  # noqa: ANN202
    chromium = shutil.which("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install 'cohortsim[browser]')")
    if chromium is None:
        pytest.skip("no chromium on PATH (Debian: apt-get install chromium); the page was not opened")
    return sync_playwright, chromium


def test_the_page_opens_offline_in_headless_chromium(folders):
    sync_playwright, chromium = _browser()
    flags = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync"]
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, headless=True, args=flags)
        try:
            context = browser.new_context(offline=True)
            page = context.new_page()
            errors, requests = [], []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            for folder in folders:
                requests.clear()
                page.goto(Path(folder / "report.html").as_uri())
                page.wait_for_load_state("load")
                assert page.title().startswith("cohortsim ")
                shown = page.evaluate("Array.from(document.images).filter(i => i.complete && i.naturalWidth > 100).length")
                assert shown == len(list(folder.glob("*.png")))
                assert page.locator("h2").all_inner_texts() == ["Tables", "Figures", "Event log",
                                                                "The resolved scenario"]
                assert page.locator("table").count() >= 2
                assert [u for u in requests if not u.startswith(("file:", "data:"))] == []
            assert errors == []
        finally:
            browser.close()
