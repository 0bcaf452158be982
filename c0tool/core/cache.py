"""A small on-disk cache of results that are costly to derive and cheap to store.

What is cached (each entry is one JSON file):

* ``kernel``: a kernel's numeric description (support R, sigma, breakpoints, the
  piecewise polynomial coefficients of f(q), the formula text), so that a warm start
  does not need sympy to rebuild it from the shape;
* ``stats``: the period statistics of eps_rho for one layer (kernel, n, N, k), so that a
  warm ``solve`` does not need the period search (nor scipy);
* ``equation``: the text of F_A - F_B = 0 assembled symbolically from the two
  arrangements (sympy).

Every entry is keyed by a SHA-256 hash of everything it depends on: the inputs (named
by the caller), the c0tool version, this file's ``FORMAT_VERSION``, a hash of the
source of the core (every ``c0tool/core/**/*.py`` found on disk, :data:`CORE_FOLDER`:
a new or split core module is hashed without anyone listing it), and the versions of the libraries that compute them. An entry whose stored key differs from the one asked
for, whose checksum does not match its payload, or that cannot be read or parsed is
treated as missing: the caller rebuilds it and overwrites it. Writes are atomic
(:func:`c0tool.core.fileio.atomic_write_bytes`), so a reader never sees half a file. Any failure to read or write the cache (no home folder, a
read-only disk) silently falls back to computing: the cache is never a reason to fail.

Location: ``$C0TOOL_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/c0tool``, else
``~/.cache/c0tool``. ``C0TOOL_CACHE=off`` disables it. Clearing it means deleting the
folder; nothing else refers to it.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

from .. import __version__
from .fileio import atomic_write_bytes

#: bumped whenever the layout of an entry changes
FORMAT_VERSION = 1
#: the folder of the package whose source is in every key: the core (c0tool/core/) computes
#: everything the cache stores; the layers above it (engine, study, report, cli) compute
#: nothing it stores, so editing them keeps the user's cache. A new core module is found by
#: listing, not by a hand-written list.
CORE_FOLDER = "core"


_switched_off = 0


@contextmanager
def disabled():
    """Within this block the cache is neither read nor written (for cold measurements)."""
    global _switched_off
    _switched_off += 1
    try:
        yield
    finally:
        _switched_off -= 1


def cache_dir() -> Path | None:
    """The cache folder (not created here), or None when caching is switched off."""
    if _switched_off or os.environ.get("C0TOOL_CACHE", "").strip().lower() in ("off", "0", "no", "false"):
        return None
    explicit = os.environ.get("C0TOOL_CACHE_DIR")
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and os.path.isabs(xdg):  # the XDG spec ignores relative paths
        return Path(xdg) / "c0tool"
    try:
        return Path.home() / ".cache" / "c0tool"
    except (RuntimeError, KeyError, OSError):  # no home folder: no cache
        return None


def _package_root() -> Path:
    return Path(__file__).resolve().parent.parent  # c0tool/, this file being c0tool/core/cache.py


def core_sources(package: Path | None = None) -> list[Path]:
    """The core's source files, found by listing: every ``*.py`` under the package's
    :data:`CORE_FOLDER` (recursively, sorted)."""
    root = Path(package) if package is not None else _package_root()
    return [path for path in sorted((root / CORE_FOLDER).rglob("*.py"))
            if "__pycache__" not in path.relative_to(root).parts]


def source_hash(package: Path | None = None) -> str:
    """SHA-256 over the core's source files, each with its path relative to the package."""
    root = Path(package) if package is not None else _package_root()
    h = hashlib.sha256()
    files = core_sources(root)
    if not files:  # source not shipped: fall back on the version alone
        h.update(b"no-source")
    for path in files:
        rel = path.relative_to(root).as_posix().encode()
        try:
            h.update(rel + b"\0" + path.read_bytes() + b"\0")
        except OSError:
            h.update(rel + b"\0?\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def code_hash() -> str:
    """SHA-256 of the core's source (:func:`source_hash`): a code change invalidates every entry."""
    return source_hash()


@lru_cache(maxsize=None)
def library_version(name: str) -> str:
    """What identifies the installed library ``name`` (a top-level package), cheaply.

    The location, size and modification time of its ``__init__.py``, which an upgrade or
    reinstall changes, found without importing it (sympy and scipy cost a quarter of a
    second). The same whether or not the library is imported yet, so that a key made
    before a cold build equals the one made after it. (Reading the package metadata
    with importlib.metadata instead costs some 10-30 ms at every start.)
    """
    try:
        spec = importlib.util.find_spec(name)
        origin = spec.origin if spec is not None else None
        if not origin:
            return "absent"
        st = os.stat(origin)
        return f"{origin}:{st.st_size}:{st.st_mtime_ns}"
    except (ImportError, ValueError, OSError):
        return "unknown"


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def full_key(kind: str, parts: dict, libraries: tuple[str, ...] = ()) -> dict:
    """The complete key of an entry: the caller's inputs plus code, format and library versions."""
    key = {
        "kind": kind,
        "format": FORMAT_VERSION,
        "c0tool": __version__,
        "code": code_hash(),
        "libraries": {lib: library_version(lib) for lib in libraries},
        "inputs": parts,
    }
    # as it reads back from JSON (tuples become lists), so that a stored key compares equal
    return json.loads(_canonical(key))


def _path(kind: str, key: dict) -> tuple[Path | None, str]:
    digest = hashlib.sha256(_canonical(key)).hexdigest()
    folder = cache_dir()
    return (None if folder is None else folder / f"{kind}-{digest[:40]}.json"), digest


def load(kind: str, parts: dict, libraries: tuple[str, ...] = ()) -> dict | None:
    """The payload stored under this key, or None if missing, stale, corrupt or unreadable."""
    try:
        key = full_key(kind, parts, libraries)
    except (TypeError, ValueError):  # inputs that JSON cannot hold are not cached
        return None
    path, digest = _path(kind, key)
    if path is None:
        return None
    try:
        entry = json.loads(path.read_bytes())
        payload = entry["payload"]
        if (entry.get("format") != FORMAT_VERSION or entry.get("digest") != digest or entry.get("key") != key
                or entry.get("checksum") != hashlib.sha256(_canonical(payload)).hexdigest()):
            return None
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    return payload if isinstance(payload, dict) else None


def store(kind: str, parts: dict, payload: dict, libraries: tuple[str, ...] = ()) -> bool:
    """Write an entry atomically; False (and nothing else) if the cache cannot be written."""
    try:
        key = full_key(kind, parts, libraries)
    except (TypeError, ValueError):
        return False
    path, digest = _path(kind, key)
    if path is None:
        return False
    try:
        entry = {"format": FORMAT_VERSION, "digest": digest, "key": key, "payload": payload,
                 "checksum": hashlib.sha256(_canonical(payload)).hexdigest()}
        atomic_write_bytes(path, _canonical(entry), make_parents=True)
        return True
    except (OSError, ValueError, TypeError):
        return False
