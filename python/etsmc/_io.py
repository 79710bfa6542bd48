"""Writing output files safely: all or nothing, and never over a file by accident.

- :func:`write_atomic` writes one file through a temporary file beside it.
- :func:`write_folder` writes the files of one run through a temporary folder beside
  the target and moves it into place whole; with ``force`` an existing folder is
  replaced whole, never mixed with the new files.
- :func:`check_folder` finds a bad output folder before any work.

Files come out with the permissions ``open()`` would give them (``0o666 & ~umask``,
folders ``0o777 & ~umask``), not the ``0o600`` of :func:`tempfile.mkstemp`.

Ctrl-C: a KeyboardInterrupt while the files are written removes the temporary file or
folder; the moves into place and the clean-up run with SIGINT deferred (the Python
handler is swapped for one that only records the signal, so it does not matter which
thread the operating system hands the signal to), and a KeyboardInterrupt that slips
through anyway makes the clean-up start over, then is raised. No hidden ``.*.tmp``
file or folder is left behind, short of the process being killed outright.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path

__all__ = ["check_folder", "file_mode", "refuse_overwrite", "write_atomic", "write_folder"]


def _umask() -> int:
    # os.umask can only be read by setting it; a thread creating a file between the
    # two calls would use mask 0o022 (not 0), which is the common default anyway.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode(*, folder: bool = False) -> int:
    """The mode ``open()``/``mkdir()`` would give a new file or folder: ``0o666`` or
    ``0o777`` less the process's umask."""
    return (0o777 if folder else 0o666) & ~_umask()


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Runs the body with Ctrl-C recorded instead of raised; raises KeyboardInterrupt
    (or whatever the previous handler does) at the end if one arrived."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers run, and KeyboardInterrupt is raised, in the main thread only
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
        if caught:
            if callable(previous):
                previous(signal.SIGINT, None)
            elif previous == signal.SIG_DFL:
                signal.raise_signal(signal.SIGINT)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:  # some file systems cannot fsync a folder
        if not path.is_dir():
            raise
    finally:
        os.close(fd)


def _remove(path: Path) -> None:
    """Removes a file, a symbolic link or a folder tree; errors are ignored."""
    with contextlib.suppress(OSError):
        if path.is_symlink() or not path.is_dir():
            path.unlink()
        else:
            shutil.rmtree(path, ignore_errors=True)


def _until_done(clean: Callable[[], None]) -> None:
    """Runs ``clean`` with SIGINT deferred until it completes once; a KeyboardInterrupt
    during it (one that arrived just before the deferral) restarts it and is raised
    after."""
    interrupted = False
    while True:
        try:
            with _sigint_deferred():
                clean()
            break
        except KeyboardInterrupt:
            interrupted = True
    if interrupted:
        raise KeyboardInterrupt


def write_atomic(path: str | os.PathLike[str], writer: Callable[[Path], object]) -> Path:
    """Writes ``path`` all at once: ``writer(tmp)`` fills a temporary file in the same
    directory, which then replaces ``path`` (:func:`os.replace`, atomic on POSIX and
    Windows within one file system).

    A reader sees either the old file or the complete new one, never a partial file; if
    ``writer`` fails (or Ctrl-C arrives) the temporary file is removed and ``path`` is
    left as it was. The file gets mode ``0o666 & ~umask``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "hello.txt"
    >>> _ = write_atomic(p, lambda tmp: tmp.write_text("hello"))
    >>> p.read_text(), sorted(q.name for q in p.parent.iterdir())
    ('hello', ['hello.txt'])
    """
    path = Path(path)
    tmp: Path | None = None
    try:
        with _sigint_deferred():
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            os.close(fd)
            tmp = Path(name)
        writer(tmp)
        os.chmod(tmp, file_mode())
        _fsync(tmp)  # the data on disk before the name points at it
        with _sigint_deferred():
            os.replace(tmp, path)
            tmp = None
    except BaseException:
        if tmp is not None:
            _until_done(lambda: _remove(tmp))
        raise
    return path


def _aside(path: Path, suffix: str) -> Path:
    """An unused hidden name beside ``path``."""
    while True:
        candidate = path.parent / f".{path.name}.{secrets.token_hex(4)}.{suffix}"
        if not os.path.lexists(candidate):
            return candidate


def write_folder(
    path: str | os.PathLike[str],
    files: Mapping[str, Callable[[Path], object]],
    *,
    force: bool = False,
) -> Path:
    """Writes the folder ``path`` holding ``files`` (name -> ``writer(file_path)``)
    all at once.

    The files are written into a temporary folder ``.<name>.<random>.tmp`` beside
    ``path``, which is then renamed to ``path``. If ``path`` is an existing non-empty
    folder, ``force`` is needed: the old folder is renamed aside, the new one renamed
    in, and the old one removed, so ``path`` holds either all the old files or all the
    new ones, never a mixture. An empty folder is replaced without ``force``. On any
    failure, Ctrl-C included, the temporary folder is removed and ``path`` is left (or
    put back) as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "run"
    >>> _ = write_folder(out, {"a.txt": lambda p: p.write_text("a"), "b.txt": lambda p: p.write_text("b")})
    >>> sorted(q.name for q in out.iterdir()), sorted(q.name for q in out.parent.iterdir())
    (['a.txt', 'b.txt'], ['run'])
    >>> _ = write_folder(out, {"c.txt": lambda p: p.write_text("c")}, force=True)
    >>> sorted(q.name for q in out.iterdir()), sorted(q.name for q in out.parent.iterdir())
    (['c.txt'], ['run'])
    """
    path = Path(os.path.abspath(path))  # '.', 'a/..': a name to rename
    tmp: Path | None = None
    old: Path | None = None
    swapped = False
    try:
        with _sigint_deferred():
            tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
        for name, writer in files.items():
            target = tmp / name
            writer(target)
            os.chmod(target, file_mode())
            _fsync(target)
        os.chmod(tmp, file_mode(folder=True))  # last: a umask may take away our own write bit
        _fsync(tmp)
        with _sigint_deferred():
            check_folder(path, force=force, probe=False)  # again: something may have appeared
            if os.path.lexists(path):
                if path.is_dir() and not path.is_symlink() and not any(path.iterdir()):
                    path.rmdir()
                else:
                    old = _aside(path, "old")
                    os.rename(path, old)
            os.rename(tmp, path)
            swapped = True
            with contextlib.suppress(OSError):
                _fsync(path.parent)
            if old is not None:
                _remove(old)
                old = None
    except BaseException:

        def clean() -> None:
            nonlocal tmp, old
            if not swapped:
                if old is not None and not os.path.lexists(path):
                    with contextlib.suppress(OSError):
                        os.rename(old, path)  # put the old folder back
                        old = None
                if tmp is not None:
                    _remove(tmp)
                    tmp = None
            if old is not None:
                _remove(old)
                old = None

        _until_done(clean)
        raise
    return path


def check_folder(path: str | os.PathLike[str], *, force: bool, probe: bool = True) -> None:
    """Raises :class:`OSError` (with a one-line message) if :func:`write_folder` could
    not write ``path``: it is a file, its parent is missing, not a folder or not
    writable, or it is a non-empty folder and ``force`` is false; or it is ``/`` or
    holds the current directory (which ``force`` would move away). Call it before any
    work. ``probe``: check that the parent is writable by creating and removing an
    empty hidden folder in it."""
    given, path = Path(path), Path(os.path.abspath(path))  # messages name the path as given
    if path == path.parent:
        raise IsADirectoryError(f"{given} is a root directory")
    try:
        cwd = Path(os.getcwd())
    except OSError:  # the current directory was removed
        cwd = None
    if cwd is not None and path.is_dir() and (cwd == path or path in cwd.parents):
        raise IsADirectoryError(f"{given} holds the current directory")
    parent = path.parent
    if os.path.lexists(path) and not path.is_dir():
        raise FileExistsError(f"{given} exists and is not a directory")
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        raise FileNotFoundError(f"the parent directory {given.parent} of {given} {what}")
    if probe:  # os.access does not see read-only file systems, ACLs or root's limits
        try:
            with _sigint_deferred():
                os.rmdir(tempfile.mkdtemp(dir=parent, prefix=f".{path.name}.", suffix=".probe"))
        except OSError as err:
            raise PermissionError(f"cannot write in {given.parent}: {err.strerror or err}") from None
    if path.is_dir() and not force:
        names = sorted(p.name for p in path.iterdir())
        if names:
            shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
            raise FileExistsError(
                f"{given} already exists and is not empty ({shown}); pass --force to replace it"
            )


def refuse_overwrite(paths: Iterable[Path], *, force: bool) -> None:
    """:class:`FileExistsError` naming those of ``paths`` that exist, unless ``force``."""
    existing = [str(p) for p in paths if p.exists()]
    if existing and not force:
        verb = "exists" if len(existing) == 1 else "exist"
        raise FileExistsError(f"{', '.join(existing)} already {verb}; pass --force to overwrite")
