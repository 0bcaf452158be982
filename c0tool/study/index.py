"""The parsed results files of a tune folder, kept on disk between runs.

A warm ``c0tool solve`` reads every committed results file for the verdicts in it (this
scene's, the nearest case, the model between scenes, the alpha lever). The committed
study was 1.8 MB of JSON in 18 files when this index was written (2.8 MB in 32 now), and
parsing it took about a fifth of a warm solve;
the parsed documents, pickled in one file, load in about a third of that time.

One index per folder, in the tool's cache folder (:func:`c0tool.core.cache.cache_dir`,
``studies/``), holding per file its modification time, size and parsed document, and the
Python and c0tool versions that wrote it. A file whose time or size differs from the
index's is parsed again, and the index rewritten (atomically); an index that cannot be
read, or was written by another Python or c0tool, counts as empty. A failure to read or
write it falls back on parsing: the index is never a reason to fail. It is a pickle, so
it is only read from the user's own cache folder (as the interpreter's own ``.pyc``
files are).
"""

from __future__ import annotations

import hashlib
import json
import pickle
import sys
from pathlib import Path
from typing import Optional

from .. import __version__
from ..core.cache import cache_dir
from ..core.fileio import atomic_write_bytes

__all__ = ["parsed"]

#: bumped whenever the layout of an index changes
FORMAT_VERSION = 1


def _key() -> tuple:
    return (FORMAT_VERSION, __version__, sys.version)


def _where(folder: str) -> Optional[Path]:
    root = cache_dir()
    if root is None:
        return None
    return root / "studies" / (hashlib.sha256(folder.encode()).hexdigest()[:24] + ".pickle")


def _load(path: Optional[Path]) -> dict:
    if path is None:
        return {}
    try:
        doc = pickle.loads(path.read_bytes())
    except Exception:  # missing, truncated, or from another version: an empty index
        return {}
    if not isinstance(doc, dict) or doc.get("key") != _key() or not isinstance(doc.get("files"), dict):
        return {}
    return doc["files"]


def _parse(path: str):
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def parsed(folder: str, stamps: tuple[tuple[str, int, int], ...]) -> dict[str, object]:
    """Each file's parsed JSON (None where unreadable), by path, for files given as
    ``(path, mtime_ns, size)``: from the folder's index where the file is unchanged,
    parsed otherwise (and the index rewritten)."""
    where = _where(folder)
    held = _load(where)
    out, fresh = {}, False
    for path, mtime_ns, size in stamps:
        entry = held.get(path)
        if entry is not None and entry[0] == mtime_ns and entry[1] == size:
            out[path] = entry[2]
        else:
            out[path] = _parse(path)
            fresh = True
    if where is not None and (fresh or len(held) != len(stamps)):
        files = {p: (m, s, out[p]) for p, m, s in stamps}
        try:
            atomic_write_bytes(where, pickle.dumps({"key": _key(), "files": files}, protocol=pickle.HIGHEST_PROTOCOL),
                               make_parents=True)
        except Exception:  # a read-only or full disk: parse again next time
            pass
    return out
