"""Every tutorial page runs, block by block, in a fresh folder (``tests.tutorials``): a page
whose commands or code no longer work fails here, so a tutorial cannot rot."""

from __future__ import annotations

import pytest

from tests.paths import ROOT
from tests.tutorials import blocks, run_page

PAGES = sorted((ROOT / "docs" / "tutorials").glob("*.md"))


def test_there_are_tutorials_and_the_readme_links_each():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert PAGES
    for page in PAGES:
        assert f"docs/tutorials/{page.name}" in readme, page.name
        assert any(b.lang in ("sh", "python") for b in blocks(page)), f"{page.name} runs nothing"


@pytest.mark.slow  # 5 minutes for the seven pages: `make test-slow`, which CI runs after `make test`
@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_a_tutorial_runs_as_written(page, tmp_path):
    run_page(page, tmp_path)
