"""Atomic file writes: a reader never sees half a file, a failure leaves nothing behind.

The one place that writes a file into a folder the user sees (figures, reports, results
files, the cache): the bytes go to a temporary file in the target folder, which is then
moved into place with :func:`os.replace` (atomic on POSIX within one file system).
"""

from __future__ import annotations

import contextlib
import os
import tempfile

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_writer"]


def _usual_mode() -> int:
    # mkstemp makes files 0600; a written file should be as readable as any other
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_writer(path, *, make_parents: bool = False):
    """Yield a binary file handle whose content replaces ``path`` when the block ends.

    If the block raises, the temporary file is removed and ``path`` is untouched.
    ``make_parents`` creates missing folders first (otherwise a missing folder is an
    ``OSError`` from the caller's point of view, before anything is written).

    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.txt"
    >>> with atomic_writer(p) as fh:
    ...     _ = fh.write(b"done")
    >>> p.read_bytes()
    b'done'
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if make_parents:
        os.makedirs(folder, exist_ok=True)
    base = os.path.basename(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{base}-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
        os.chmod(tmp, _usual_mode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path, data: bytes, *, make_parents: bool = False) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_writer`)."""
    with atomic_writer(path, make_parents=make_parents) as fh:
        fh.write(data)


def atomic_write_text(path, text: str, *, make_parents: bool = False) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"), make_parents=make_parents)
