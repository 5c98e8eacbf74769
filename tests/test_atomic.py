"""``atomic``: a reader sees the old file or the new one, never half of one, and two writers of
one file cannot collide."""

from __future__ import annotations

import os
import threading

import pytest

from cohortsim.core import atomic


def test_a_write_that_fails_midway_leaves_the_old_file_whole_and_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    target.write_text("old and whole")

    def half(tmp):  # noqa: ANN001
        tmp.write_text("new but ha")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic.write_with(target, half)
    assert target.read_text() == "old and whole"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_the_new_file_has_a_plain_files_permissions(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    atomic.write_text(tmp_path / "atomic.txt", "x")
    assert (tmp_path / "atomic.txt").stat().st_mode == plain.stat().st_mode


def test_two_writers_of_one_file_neither_fail_nor_tear_it(tmp_path):
    target = tmp_path / "shared.txt"
    texts = {name: name * 5000 for name in ("a", "b")}
    atomic.write_text(target, texts["a"])
    errors: list[BaseException] = []
    seen: set[str] = set()
    stop = threading.Event()

    def write(name: str) -> None:
        try:
            for _ in range(150):
                atomic.write_text(target, texts[name])
        except BaseException as exc:  # noqa: BLE001 - the test reports it
            errors.append(exc)

    def read() -> None:
        while not stop.is_set():
            seen.add(target.read_text())

    reader = threading.Thread(target=read)
    reader.start()
    writers = [threading.Thread(target=write, args=(n,)) for n in texts]
    for w in writers:
        w.start()
    for w in writers:
        w.join()
    stop.set()
    reader.join()
    assert errors == []
    assert seen <= set(texts.values()) and seen
    assert [p.name for p in tmp_path.iterdir()] == ["shared.txt"] and not os.listdir(tmp_path)[1:]
