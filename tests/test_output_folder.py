"""Output files: a run's folder written whole or not at all, Ctrl-C during writing
and clean-up, and permissions that respect the umask (:mod:`etsmc._io`)."""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from etsmc import _io


@contextlib.contextmanager
def umask(mask: int) -> Iterator[None]:
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def listing(folder: Path) -> list[str]:
    """Every name in ``folder``, hidden ones included."""
    return sorted(p.name for p in folder.iterdir())


def text_files(**names: str) -> dict[str, object]:
    return {name: (lambda p, t=text: p.write_text(t)) for name, text in names.items()}


# ----------------------------------------------------------------------------- permissions


@pytest.mark.parametrize(("mask", "file", "folder"), [(0o022, 0o644, 0o755), (0o027, 0o640, 0o750), (0o002, 0o664, 0o775)])
def test_files_and_folders_respect_the_umask(tmp_path: Path, mask: int, file: int, folder: int) -> None:
    with umask(mask):
        assert _io.file_mode() == file and _io.file_mode(folder=True) == folder
        single = _io.write_atomic(tmp_path / "one.txt", lambda p: p.write_text("x"))
        run = _io.write_folder(tmp_path / "run", text_files(**{"a.txt": "a", "b.txt": "b"}))
        assert os.umask(mask) == mask  # reading the umask left it as it was
    assert mode(single) == file  # not the 0o600 of mkstemp
    assert mode(run) == folder  # not the 0o700 of mkdtemp
    assert [mode(run / n) for n in ("a.txt", "b.txt")] == [file, file]


# ----------------------------------------------------------------------------- all or nothing


def test_write_folder_creates_the_folder_and_leaves_nothing_else(tmp_path: Path) -> None:
    seen: list[Path] = []

    def first(path: Path) -> None:
        seen.append(path)
        assert not (tmp_path / "run").exists()  # nothing under the final name while writing
        path.write_text("1")

    _io.write_folder(tmp_path / "run", {"1.txt": first, **text_files(**{"2.txt": "2"})})
    assert listing(tmp_path) == ["run"] and listing(tmp_path / "run") == ["1.txt", "2.txt"]
    assert seen[0].parent.parent == tmp_path and seen[0].parent.name.startswith(".run.")
    assert seen[0].parent.name.endswith(".tmp")


@pytest.mark.parametrize("failure", [OSError("disk full"), KeyboardInterrupt()])
@pytest.mark.parametrize("existing", [False, True])
def test_a_failure_while_writing_leaves_the_old_folder(tmp_path: Path, failure: BaseException, existing: bool) -> None:
    out = tmp_path / "run"
    if existing:
        _io.write_folder(out, text_files(**{"trajectory": "old", "events": "old"}))

    def broken(path: Path) -> None:
        path.write_text("half")
        raise failure

    with pytest.raises(type(failure)):
        _io.write_folder(out, {**text_files(trajectory="new"), "events": broken}, force=True)
    assert listing(tmp_path) == (["run"] if existing else [])  # no hidden temporary folder
    if existing:
        assert {p.name: p.read_text() for p in out.iterdir()} == {"trajectory": "old", "events": "old"}


def test_force_replaces_the_folder_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _io.write_folder(out, text_files(trajectory="old", events="old", stale="old"))
    _io.write_folder(out, text_files(events="new"), force=True)
    assert {p.name: p.read_text() for p in out.iterdir()} == {"events": "new"}  # no old trajectory beside
    assert listing(tmp_path) == ["run"]  # the old folder is gone, not left aside


def test_without_force_a_non_empty_folder_is_refused_and_an_empty_one_replaced(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    _io.write_folder(out, text_files(a="1"))  # empty: no force needed
    with pytest.raises(FileExistsError, match="pass --force"):
        _io.write_folder(out, text_files(a="2"))
    assert (out / "a").read_text() == "1" and listing(tmp_path) == ["run"]


def test_check_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileExistsError, match="not a directory"):
        _io.check_folder(tmp_path / "file", force=True)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        _io.check_folder(tmp_path / "missing" / "run", force=True)
    with pytest.raises(FileNotFoundError, match="is not a directory"):
        _io.check_folder(tmp_path / "file" / "run", force=True)
    with pytest.raises(FileExistsError, match="not empty"):
        _io.check_folder(tmp_path / "full", force=False)
    _io.check_folder(tmp_path / "full", force=True)
    _io.check_folder(tmp_path / "empty", force=False)
    _io.check_folder(tmp_path / "new", force=False)
    assert listing(tmp_path) == ["empty", "file", "full"]  # the write probe left nothing


def unwritable_folder(tmp_path: Path) -> Path:
    """A folder in which this process cannot create anything (root ignores modes)."""
    if os.geteuid() != 0:
        folder = tmp_path / "ro"
        folder.mkdir(mode=0o555)
        return folder
    for candidate in (Path("/sys"), Path("/proc/sys")):
        probe = candidate / f".etsmc-probe-{os.getpid()}"
        try:
            probe.mkdir()
        except OSError:
            return candidate
        probe.rmdir()
    pytest.skip("no folder this process cannot write in")


def test_check_folder_finds_a_parent_that_is_not_writable(tmp_path: Path) -> None:
    parent = unwritable_folder(tmp_path)
    with pytest.raises(PermissionError, match="cannot write in"):
        _io.check_folder(parent / "run", force=False)


# ----------------------------------------------------------------------------- Ctrl-C


def test_sigint_is_deferred_to_the_end_of_the_block() -> None:
    done = []
    with pytest.raises(KeyboardInterrupt):
        with _io._sigint_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler would have run by now
            done.append(1)
    assert done == [1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_ctrl_c_during_the_final_renames_completes_them_then_raises(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "run"
    _io.write_folder(out, text_files(trajectory="old", events="old"))
    rename = os.rename

    def interrupted_rename(src: str, dst: str) -> None:
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C between the two renames
        time.sleep(0.01)
        rename(src, dst)

    monkeypatch.setattr(_io.os, "rename", interrupted_rename)
    with pytest.raises(KeyboardInterrupt):
        _io.write_folder(out, text_files(events="new"), force=True)
    assert listing(tmp_path) == ["run"]
    assert {p.name: p.read_text() for p in out.iterdir()} == {"events": "new"}


def test_a_second_ctrl_c_during_the_clean_up_still_cleans_up(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A KeyboardInterrupt raised inside the clean-up (as one that arrived just before
    SIGINT was deferred would be) restarts it; the temporary folder goes all the same."""
    rmtree = _io.shutil.rmtree
    calls: list[str] = []

    def interrupted_rmtree(path: str, *args: object, **kw: object) -> None:
        calls.append(str(path))
        if len(calls) == 1:
            os.remove(next(Path(path).iterdir()))  # half done
            raise KeyboardInterrupt
        rmtree(path, *args, **kw)

    monkeypatch.setattr(_io.shutil, "rmtree", interrupted_rmtree)

    def broken(path: Path) -> None:
        raise OSError("disk full")

    with pytest.raises(KeyboardInterrupt):
        _io.write_folder(tmp_path / "run", {**text_files(a="1", b="2"), "c": broken})
    assert len(calls) == 2 and calls[0] == calls[1]
    assert listing(tmp_path) == []


def test_write_atomic_cleans_up_after_a_second_ctrl_c(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    unlink = Path.unlink
    calls: list[Path] = []

    def interrupted_unlink(self: Path, *args: object, **kw: object) -> None:
        calls.append(self)
        if len(calls) == 1:
            raise KeyboardInterrupt
        unlink(self, *args, **kw)

    monkeypatch.setattr(Path, "unlink", interrupted_unlink)

    def broken(path: Path) -> None:
        path.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _io.write_atomic(tmp_path / "one.txt", broken)
    assert len(calls) == 2 and listing(tmp_path) == []
