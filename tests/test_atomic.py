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


# --- the writers' helpers, one behaviour each: names, messages and what is left on disk ---

def test_a_write_makes_the_missing_folders_and_its_temporary_is_hidden_beside_the_target(tmp_path):
    target = tmp_path / "a" / "b" / "run.gif"
    seen = []

    def write(tmp):  # noqa: ANN001
        seen.append(tmp)
        tmp.write_bytes(b"GIF89a")

    atomic.write_with(target, write, suffix=".gif")
    (tmp,) = seen
    assert tmp.parent == target.parent
    assert tmp.name.startswith(".run.gif.") and tmp.name.endswith(".tmp.gif")
    assert target.read_bytes() == b"GIF89a"
    assert sorted(p.name for p in target.parent.iterdir()) == ["run.gif"]
    atomic.write_with(tmp_path / "plain.json", seen.append)
    assert seen[-1].name.startswith(".plain.json.") and seen[-1].name.endswith(".tmp")


def test_write_text_writes_utf8_and_replaces_the_old_text(tmp_path):
    target = tmp_path / "t.txt"
    atomic.write_text(target, "old")
    atomic.write_text(target, "Grüße, 30 °C\n")
    assert target.read_bytes() == "Grüße, 30 °C\n".encode()


def test_a_new_folder_beside_is_empty_hidden_and_next_to_the_folder(tmp_path):
    folder = tmp_path / "deep" / "er" / "bag"
    new = atomic.new_folder_beside(folder)
    assert new.is_dir() and list(new.iterdir()) == []
    assert new.parent == folder.parent and new.name.startswith(".bag-")
    assert not folder.exists()
    assert atomic.new_folder_beside(folder) != new
    # what the umask lets a folder have, as mkdir gives it, not mkdtemp's private 0700: a policy
    # or a recording swapped in from it is readable by whoever may read the folder around it
    assert new.stat().st_mode & 0o777 == 0o777 & ~atomic._UMASK


@pytest.mark.parametrize(("argv", "line"), [
    (["/usr/local/bin/cohortsim", "run", "a b.yaml", "--seed", "3"], "cohortsim run 'a b.yaml' --seed 3"),
    (["/x/cohortsim/__main__.py", "compare"], "cohortsim compare"),
    (["/home/me/myscript.py"], "myscript.py"),
    ([], "python"),
    (["", "-c"], "python -c"),
])
def test_the_command_line_is_shown_as_a_shell_would(monkeypatch, argv, line):
    monkeypatch.setattr("sys.argv", argv)
    assert atomic.command_line() == line


def test_record_command_writes_the_given_or_this_processs_command_line(tmp_path, monkeypatch):
    atomic.record_command(tmp_path, "cohortsim run x")
    assert (tmp_path / "command.txt").read_text(encoding="utf-8") == "cohortsim run x\n"
    monkeypatch.setattr("sys.argv", ["/bin/cohortsim", "compare", "--out", "o"])
    atomic.record_command(tmp_path)
    assert (tmp_path / "command.txt").read_text(encoding="utf-8") == "cohortsim compare --out o\n"


def test_mark_and_in_marked_folder(tmp_path):
    assert not atomic.in_marked_folder(tmp_path / "page.html")
    atomic.mark(tmp_path, "comparison")
    assert (tmp_path / ".cohortsim").read_text(encoding="utf-8") == "comparison\n"
    assert atomic.in_marked_folder(tmp_path / "page.html")
    (tmp_path / "sub" / ".cohortsim").mkdir(parents=True)  # a folder of that name is no mark
    assert not atomic.in_marked_folder(tmp_path / "sub" / "page.html")


def _folder(tmp_path, name, files):  # noqa: ANN001, ANN202
    folder = tmp_path / name
    folder.mkdir()
    for fname, data in files.items():
        if isinstance(data, bytes):
            (folder / fname).write_bytes(data)
        else:
            (folder / fname).write_text(data, encoding="utf-8")
    return folder


@pytest.mark.parametrize(("files", "kind", "ok"), [
    ({}, "run", True),
    ({".cohortsim.lock": ""}, "run", True),
    ({".cohortsim": "run\n"}, "run", True),
    ({".cohortsim": "  run \n", "x.json": "{}"}, "run", True),
    ({".cohortsim": "comparison\n"}, "run", False),
    ({".cohortsim.lock": "", "notes.txt": "mine"}, "run", False),
    ({"command.txt": "cohortsim compare paper --out o\n"}, "comparison", True),
    ({"command.txt": "cohortsim run paper\n"}, "run", True),
    ({"command.txt": "cohortsim run paper\n"}, "comparison", False),
    ({"command.txt": "cohortsim runner\n"}, "run", False),
    ({"command.txt": "cohortsim sweep s.yaml\n"}, "sweep", False),
    ({".cohortsim": b"\xff\xfe", "command.txt": "cohortsim run x\n"}, "run", True),
    ({".cohortsim": b"\xff\xfe"}, "run", False),
    ({"command.txt": b"cohortsim run \xff"}, "run", False),
])
def test_which_folders_a_writer_may_replace(tmp_path, files, kind, ok):
    assert atomic.replaceable(_folder(tmp_path, "out", files), kind) is ok


def test_absent_files_and_marks_that_are_folders(tmp_path):
    assert atomic.replaceable(tmp_path / "absent", "run") is True
    (tmp_path / "f").write_text("x")
    assert atomic.replaceable(tmp_path / "f", "run") is False
    folder = _folder(tmp_path, "out", {"command.txt": "cohortsim run x\n"})
    (folder / ".cohortsim").mkdir()  # unreadable as a mark: the legacy command line decides
    assert atomic.replaceable(folder, "run") is True
    other = _folder(tmp_path, "out2", {"x": "y"})
    (other / "command.txt").mkdir()
    assert atomic.replaceable(other, "run") is False


def test_claim_refuses_a_users_folder_and_a_file_and_marks_what_it_takes(tmp_path):
    from cohortsim.core.errors import ConfigError

    new = tmp_path / "a" / "out"
    atomic.claim(new, "run", force=False)
    assert (new / ".cohortsim").read_text(encoding="utf-8") == "run\n"
    atomic.claim(new, "run", force=False)  # its own folder again

    users = _folder(tmp_path, "mine", {"notes.txt": "keep"})
    with pytest.raises(ConfigError) as err:
        atomic.claim(users, "comparison", force=False)
    assert err.value.problems == [
        f"--out {users} is not empty and was not written by cohortsim as a comparison folder; choose a new "
        "folder, or pass --force to write into it (files of the same names are replaced)"]
    assert sorted(p.name for p in users.iterdir()) == ["notes.txt"]
    with pytest.raises(ConfigError) as err:
        atomic.claim(users, "comparison", force=False, option="--bag")
    assert err.value.problems[0].startswith(f"--bag {users} is not empty")
    atomic.claim(users, "comparison", force=True)
    assert (users / "notes.txt").read_text() == "keep" and (users / ".cohortsim").read_text() == "comparison\n"

    (tmp_path / "file").write_text("x")
    for force in (False, True):
        with pytest.raises(ConfigError) as err:
            atomic.claim(tmp_path / "file", "run", force=force)
        assert err.value.problems == [f"--out {tmp_path / 'file'}: exists and is not a folder"]
    with pytest.raises(ConfigError) as err:
        atomic.claim(tmp_path / "file", "run", force=False, option="--dir")
    assert err.value.problems == [f"--dir {tmp_path / 'file'}: exists and is not a folder"]
    assert (tmp_path / "file").read_text() == "x"


def test_check_file_target_replaces_only_its_own_files_unless_forced(tmp_path):
    from cohortsim.core.errors import ConfigError

    def boom(path):  # noqa: ANN001, ANN202
        raise ValueError("cannot parse")

    target = tmp_path / "qos.json"
    atomic.check_file_target(target, False, boom, "baseline")  # absent: nothing to refuse
    target.write_text("{}")
    atomic.check_file_target(target, True, boom, "baseline")  # forced
    atomic.check_file_target(target, False, lambda p: True, "baseline")
    for is_ours in (boom, lambda p: False):
        with pytest.raises(ConfigError) as err:
            atomic.check_file_target(target, False, is_ours, "baseline")
        assert err.value.problems == [f"--out {target} exists and was not written by `cohortsim baseline`; "
                                      "choose another file or pass --force to replace it"]
    with pytest.raises(ConfigError) as err:
        atomic.check_file_target(target, False, lambda p: False, "export", "--mcap")
    assert err.value.problems[0].startswith(f"--mcap {target} exists and was not written by `cohortsim export`")
    ours = atomic.starts_with("{}")  # a reader of the file's own content says it is ours
    atomic.check_file_target(target, False, ours, "baseline")
    target.write_text("[]")
    with pytest.raises(ConfigError):
        atomic.check_file_target(target, False, ours, "baseline")
    target.write_text("{}")
    with pytest.raises(ConfigError):  # a folder of that name is not a file of ours
        atomic.check_file_target(tmp_path, False, lambda p: True, "baseline")
    assert target.read_text() == "{}"


def test_starts_with_reads_only_the_beginning_as_text_or_bytes(tmp_path):
    f = tmp_path / "f"
    f.write_bytes(b'{\n  "kind": "x"' + b"\xff\xfe rest")
    assert atomic.starts_with('{\n  "kind": "x"')(f) is True
    assert atomic.starts_with('{\n  "kind": "y"')(f) is False
    assert atomic.starts_with(b'{\n  "kind"')(f) is True
    assert atomic.starts_with(b"\x89MCAP0\r\n")(f) is False
    f.write_bytes(b"\xff\xfeabc")
    assert atomic.starts_with("\ufffd\ufffdab")(f) is True  # undecodable bytes read as replacements
    f.write_bytes(b"ab")
    assert atomic.starts_with("abc")(f) is False and atomic.starts_with(b"abc")(f) is False


def test_a_second_writer_of_a_locked_folder_or_file_is_refused_at_once(tmp_path):
    from cohortsim.core.errors import ConfigError

    out = tmp_path / "new" / "out"
    with atomic.locked(out):
        assert (out / ".cohortsim.lock").is_file()
        with pytest.raises(ConfigError) as err, atomic.locked(out):
            pass
        assert err.value.problems == [f"--out {out}: another cohortsim command is writing there; wait for "
                                      "it to finish, or choose another folder"]
        with pytest.raises(ConfigError) as err, atomic.locked(out, option="--dir"):
            pass
        assert err.value.problems[0].startswith(f"--dir {out}: another")
    with atomic.locked(out):  # released when the block ended
        pass
    rows = tmp_path / "sub" / "rows.csv"
    with atomic.locked_file(rows):
        assert (rows.parent / ".rows.csv.lock").is_file() and not rows.exists()
        with pytest.raises(ConfigError) as err, atomic.locked_file(rows):
            pass
        assert err.value.problems == [f"--out {rows}: another cohortsim command is writing it; wait for it "
                                      "to finish, or choose another file"]
        with pytest.raises(ConfigError) as err, atomic.locked_file(rows, option="--rows"):
            pass
        assert err.value.problems[0].startswith(f"--rows {rows}: another")
    with atomic.locked_file(rows):
        pass
    assert (rows.parent / ".rows.csv.lock").stat().st_mode & 0o777 == 0o644 & ~atomic._UMASK


def test_the_lock_is_released_when_the_block_raises(tmp_path):
    with pytest.raises(RuntimeError), atomic.locked(tmp_path):
        raise RuntimeError
    with atomic.locked(tmp_path):
        pass


def test_swap_in_replaces_the_folder_whole_and_leaves_nothing_aside(tmp_path):
    folder = _folder(tmp_path, "bag", {"old.db3": "old", "extra": "x"})
    _folder(tmp_path, "bag.old", {"stale": "s"})  # left by a crash in an earlier swap
    tmp = _folder(tmp_path, ".bag-1", {"new.db3": "new"})
    atomic.swap_in(tmp, folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
    assert sorted(p.name for p in folder.iterdir()) == ["new.db3"]
    tmp = _folder(tmp_path, ".fresh-1", {"a": "1"})
    atomic.swap_in(tmp, tmp_path / "fresh")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "fresh"]
    assert (tmp_path / "fresh" / "a").read_text() == "1"


def test_move_files_into_keeps_other_files_and_drops_the_temporary(tmp_path):
    tmp = _folder(tmp_path, ".tmp", {"summary.json": "new", "trace.csv": "t"})
    out = tmp_path / "x" / "out"
    atomic.move_files_into(tmp, out)
    assert not tmp.exists() and sorted(p.name for p in out.iterdir()) == ["summary.json", "trace.csv"]
    (out / "notes.txt").write_text("mine")
    tmp = _folder(tmp_path, ".tmp2", {"summary.json": "newer"})
    atomic.move_files_into(tmp, out)
    assert not tmp.exists()
    assert {p.name: p.read_text() for p in out.iterdir()} == {"summary.json": "newer", "trace.csv": "t",
                                                               "notes.txt": "mine"}


def test_a_first_swap_needs_no_old_folder_and_an_old_one_that_cannot_go_does_not_fail_it(tmp_path, monkeypatch):
    folder = _folder(tmp_path, "bag", {"old.db3": "old"})
    atomic.swap_in(_folder(tmp_path, ".bag-1", {"new.db3": "new"}), folder)  # no bag.old before it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
    assert (folder / "new.db3").read_text() == "new"
    (folder / "busy.db3").write_text("held")
    real_unlink = os.unlink

    def unlink(name, *args, **kw):  # noqa: ANN001, ANN002, ANN003, ANN202
        if str(name).endswith("busy.db3"):
            raise PermissionError(1, "Operation not permitted", str(name))
        return real_unlink(name, *args, **kw)

    monkeypatch.setattr(os, "unlink", unlink)
    atomic.swap_in(_folder(tmp_path, ".bag-2", {"newer.db3": "newer"}), folder)  # the swap has happened
    assert sorted(p.name for p in folder.iterdir()) == ["newer.db3"]
    assert sorted(p.name for p in (tmp_path / "bag.old").iterdir()) == ["busy.db3"]  # left behind, not an error


def test_reading_the_umask_returns_it_and_leaves_it_as_it_was():
    before = os.umask(0o027)
    try:
        assert atomic._read_umask() == 0o027
        assert os.umask(0o027) == 0o027
    finally:
        os.umask(before)
