"""Nothing a user made is overwritten without --force: each command that writes a file refuses
an existing one it did not write, replaces its own, and replaces anything with --force."""

from __future__ import annotations

import pytest

from tests.clirun import run_cli

WRITERS = {
    "baseline": ("qos.json", ("baseline", "fault-sprint", "--duration", "5", "--seeds", "1", "--jobs", "1")),
    "fleet": ("fleet.yaml", ("fleet", "--robots", "3")),
    "collect": ("d.npz", ("collect", "fault-sprint", "--duration", "5")),
}


@pytest.mark.parametrize("command", list(WRITERS))
def test_a_file_of_yours_is_refused_its_own_replaced_and_force_replaces_any(command, tmp_path):
    name, args = WRITERS[command]
    target = tmp_path / name
    target.write_text("mine")
    p = run_cli(*args, "--out", str(target))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: --out {target} exists and was not written by `cohortsim {command}`; choose another "
        "file or pass --force to replace it")
    assert target.read_text() == "mine"
    assert run_cli(*args, "--out", str(target), "--force").returncode == 0
    assert run_cli(*args, "--out", str(target)).returncode == 0  # its own: replaced, no --force


@pytest.mark.parametrize("command, option, name", [("report", "--out", "page.html"), ("replay", "--out", "x.gif"),
                                                   ("export", "--mcap", "x.mcap")])
def test_a_derived_file_of_yours_is_refused_and_force_replaces_it(command, option, name, tmp_path):
    run = tmp_path / "run"
    assert run_cli("run", "fault-sprint", "--duration", "5", "--out", str(run)).returncode == 0
    target = tmp_path / name
    target.write_text("mine")
    p = run_cli(command, str(run), option, str(target))
    assert p.returncode == 2 and p.stderr.strip() == (
        f"error: {option} {target} exists and was not written by `cohortsim {command}`; choose another "
        "file or pass --force to replace it")
    assert target.read_text() == "mine"
    assert run_cli(command, str(run), option, str(target), "--force").returncode == 0
    assert target.read_bytes() != b"mine"
    if command == "export":  # a recording it wrote it replaces
        assert run_cli(command, str(run), option, str(target)).returncode == 0
    else:  # inside a folder cohortsim wrote, its own default place, it replaces
        assert run_cli(command, str(run)).returncode == 0 and run_cli(command, str(run)).returncode == 0
