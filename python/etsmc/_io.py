"""Writing output files safely: all or nothing, and never over a file by accident."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["refuse_overwrite", "write_atomic"]


def write_atomic(path: str | os.PathLike[str], writer: Callable[[Path], object]) -> Path:
    """Writes ``path`` all at once: ``writer(tmp)`` fills a temporary file in the same
    directory, which then replaces ``path`` (:func:`os.replace`, atomic on POSIX and
    Windows within one file system).

    A reader sees either the old file or the complete new one, never a partial file; if
    ``writer`` fails (or Ctrl-C arrives) the temporary file is removed and ``path`` is
    left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "hello.txt"
    >>> _ = write_atomic(p, lambda tmp: tmp.write_text("hello"))
    >>> p.read_text(), sorted(q.name for q in p.parent.iterdir())
    ('hello', ['hello.txt'])
    """
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        writer(tmp)
        with open(tmp, "rb+") as fh:  # the data on disk before the name points at it
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path


def refuse_overwrite(paths: Iterable[Path], *, force: bool) -> None:
    """:class:`FileExistsError` naming those of ``paths`` that exist, unless ``force``."""
    existing = [str(p) for p in paths if p.exists()]
    if existing and not force:
        verb = "exists" if len(existing) == 1 else "exist"
        raise FileExistsError(f"{', '.join(existing)} already {verb}; pass --force to overwrite")
