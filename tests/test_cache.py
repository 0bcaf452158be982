"""The on-disk cache (c0tool.core.cache): a hit gives what a cold build gives, to the bit; a
stale, corrupt or misplaced entry is rebuilt, never trusted; an unusable cache folder
is silently ignored; a warm `solve --json` needs neither sympy nor scipy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from c0tool.core import cache
from c0tool.core.compaction import layer_stats
from c0tool.core.kernels import Kernel, builtin_spec, KernelSpec
from c0tool.core.solve import Problem, solve

BUILTINS = ["monaghan", "morris", "wendland-c2", "wendland-c4"]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(folder))
    monkeypatch.delenv("C0TOOL_CACHE", raising=False)
    return folder


def _entries(folder: Path, kind: str) -> list[Path]:
    return sorted(folder.glob(f"{kind}-*.json"))


def _same_kernel(a: Kernel, b: Kernel) -> None:
    q = np.linspace(0.0, 1.05 * a.R, 20001)
    assert a.R == b.R and a.sigma == b.sigma and a.breakpoints == b.breakpoints
    assert np.array_equal(a.f(q), b.f(q)) and np.array_equal(a.df(q), b.df(q))
    assert a.formula() == b.formula()
    assert a.fingerprint == b.fingerprint


@pytest.mark.parametrize("name", BUILTINS)
def test_kernel_hit_is_bitwise_the_cold_build(cache_dir, name):
    cold = Kernel(builtin_spec(name), use_cache=False)
    assert not cache_dir.exists()  # use_cache=False neither reads nor writes
    first = Kernel(builtin_spec(name))  # miss: derives and stores
    assert len(_entries(cache_dir, "kernel")) == 1
    warm = Kernel(builtin_spec(name))  # hit
    assert warm._sym is None  # loaded without sympy
    _same_kernel(cold, first)
    _same_kernel(cold, warm)
    # the exact forms are rebuilt on demand from the same description
    assert warm.sigma_exact == cold.sigma_exact and warm.shape == cold.shape


def test_stats_and_solve_hit_equal_cold(cache_dir):
    K = Kernel(builtin_spec("monaghan"))
    compute = layer_stats.__wrapped__  # past the in-process lru_cache, to the disk cache
    cold = compute(K, 4, 12, 1.0)
    assert len(_entries(cache_dir, "stats")) == 1
    assert compute(K, 4, 12, 1.0) == cold  # dataclass equality: every float to the bit
    P = Problem(kernel=K, layers=12, eps0=0.01)
    first = solve(P).as_dict()
    assert len(_entries(cache_dir, "equation")) == 1
    warm = solve(P).as_dict()
    assert json.dumps(warm) == json.dumps(first)


def _corrupt_and_check(cache_dir, damage):
    spec = builtin_spec("wendland-c2")
    cold = Kernel(spec, use_cache=False)
    Kernel(spec)
    (path,) = _entries(cache_dir, "kernel")
    damage(path)
    rebuilt = Kernel(spec)
    assert rebuilt._sym is not None  # derived again, not loaded
    _same_kernel(cold, rebuilt)
    # and the entry was overwritten with a good one
    assert Kernel(spec)._sym is None


def test_garbage_file_is_rebuilt(cache_dir):
    _corrupt_and_check(cache_dir, lambda p: p.write_bytes(b"\x00not json{"))


def test_truncated_file_is_rebuilt(cache_dir):
    _corrupt_and_check(cache_dir, lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]))


def test_tampered_payload_fails_its_checksum(cache_dir):
    def tamper(p):
        entry = json.loads(p.read_bytes())
        entry["payload"]["sigma"] *= 1.0 + 1e-15  # one ulp-ish: still a plausible number
        p.write_text(json.dumps(entry))

    _corrupt_and_check(cache_dir, tamper)


def test_wrong_key_is_rebuilt(cache_dir):
    """A well-formed entry of another kernel under this kernel's file name is not used."""
    spec_a, spec_b = builtin_spec("wendland-c2"), builtin_spec("wendland-c4")
    Kernel(spec_a)
    (path_a,) = _entries(cache_dir, "kernel")
    Kernel(spec_b)
    (path_b,) = [p for p in _entries(cache_dir, "kernel") if p != path_a]
    path_b.write_bytes(path_a.read_bytes())  # valid checksum, wrong key
    got = Kernel(spec_b)
    assert got._sym is not None
    _same_kernel(Kernel(spec_b, use_cache=False), got)


def test_stale_code_version_misses(cache_dir, monkeypatch):
    spec = builtin_spec("monaghan")
    Kernel(spec)
    monkeypatch.setattr(cache, "code_hash", lambda: "another version of the code")
    assert Kernel(spec)._sym is not None  # a different code hash is a different key
    assert len(_entries(cache_dir, "kernel")) == 2


def test_malformed_stats_payload_is_recomputed(cache_dir):
    K = Kernel(builtin_spec("monaghan"))
    compute = layer_stats.__wrapped__
    cold = compute(K, 4, 12, 1.0)
    (path,) = _entries(cache_dir, "stats")
    entry = json.loads(path.read_bytes())
    del entry["payload"]["eps_max"]
    entry["checksum"] = __import__("hashlib").sha256(cache._canonical(entry["payload"])).hexdigest()
    path.write_text(json.dumps(entry))
    assert compute(K, 4, 12, 1.0) == cold


def test_unwritable_cache_folder_falls_back_silently(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(blocker / "cache"))  # cannot be created
    spec = builtin_spec("monaghan")
    got = Kernel(spec)  # filterwarnings=error: any warning would fail here
    _same_kernel(Kernel(spec, use_cache=False), got)
    assert cache.load("kernel", {"shape": spec.shape, "support": spec.support}) is None


def test_cache_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setenv("C0TOOL_CACHE", "off")
    Kernel(builtin_spec("monaghan"))
    assert not (tmp_path / "c").exists()


def test_cache_location(monkeypatch, tmp_path):
    monkeypatch.delenv("C0TOOL_CACHE", raising=False)
    monkeypatch.setenv("C0TOOL_CACHE_DIR", str(tmp_path / "explicit"))
    assert cache.cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("C0TOOL_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "c0tool"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")  # ignored, as the XDG spec says
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "c0tool"


def test_user_polynomial_kernel_is_cached_other_kernels_are_not(cache_dir):
    poly = Kernel(KernelSpec(name="user", shape="(1-q)**4*(1+4*q)", support="1"))
    assert poly.fingerprint is not None and len(_entries(cache_dir, "kernel")) == 1
    smooth = Kernel(KernelSpec(name="user", shape="exp(-q**2)", support="2"))
    assert smooth.fingerprint is None and len(_entries(cache_dir, "kernel")) == 1
    assert smooth.f(np.array([0.0]))[0] == 1.0


_PROBE = textwrap.dedent("""
    import sys
    sys.argv = ["c0tool"] + sys.argv[1:]
    from c0tool.cli import main
    code = main()
    heavy = sorted(m for m in ("sympy", "scipy", "matplotlib", "rich", "mpmath") if m in sys.modules)
    sys.stderr.write("IMPORTED:" + ",".join(heavy) + "\\n")
    sys.exit(code)
""")


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_warm_solve_json_imports_no_sympy_or_scipy(cache_dir):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    args = [sys.executable, "-c", _PROBE, "solve", "--kernel", "morris", "--eps", "0.01", "--json"]
    cold = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
    assert cold.returncode == 0, cold.stderr
    assert "sympy" in cold.stderr  # the probe does see a cold start's imports
    warm = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
    assert warm.returncode == 0, warm.stderr
    assert warm.stderr.strip().splitlines()[-1] == "IMPORTED:"
    assert json.loads(warm.stdout) == json.loads(cold.stdout)


def test_library_identity_does_not_depend_on_whether_it_is_imported():
    """A key made before a cold build (sympy not yet imported) must equal the one made
    after it (sympy imported), or a cache entry would never be found again."""
    code = ("from c0tool.core import cache; a = cache.library_version('sympy'); cache.library_version.cache_clear(); "
            "import sympy; b = cache.library_version('sympy'); print(a == b, a != 'absent')")
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert out.stdout.split() == ["True", "True"], out.stderr


def test_inputs_json_cannot_hold_are_not_cached(cache_dir):
    assert cache.store("stats", {"n": np.int64(3)}, {"x": 1.0}) is False
    assert cache.load("stats", {"n": np.int64(3)}) is None
    assert not cache_dir.exists()
    assert cache.store("stats", {"n": 3}, {"x": 1.0}) and cache.load("stats", {"n": 3}) == {"x": 1.0}


# -- the key follows the code (issue 10): the core's sources are found by listing -----------------

def _package_copy(tmp_path: Path) -> Path:
    import shutil

    import c0tool

    dst = tmp_path / "pkg" / "c0tool"
    shutil.copytree(Path(c0tool.__file__).resolve().parent, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def test_editing_any_core_module_changes_the_code_hash(tmp_path):
    pkg = _package_copy(tmp_path)
    core = cache.core_sources(pkg)
    names = {p.relative_to(pkg).as_posix() for p in core}
    # the modules that compute cached values are all found without a hand-written list
    assert {f"core/{m}.py" for m in ("kernels", "lattice", "compaction", "assembly", "solve", "cache")} <= names
    assert not names & {"cli/__init__.py", "report/build.py", "report/plots.py", "study/bench.py"}
    before = cache.source_hash(pkg)
    for path in core:
        original = path.read_bytes()
        path.write_bytes(original + b"\n# an edit\n")
        assert cache.source_hash(pkg) != before, path.name
        path.write_bytes(original)
    assert cache.source_hash(pkg) == before
    # a module split off the core (a new file, a new subpackage) is hashed as well
    (pkg / "core" / "newcore").mkdir()
    (pkg / "core" / "newcore" / "part.py").write_text("X = 1\n")
    assert cache.source_hash(pkg) != before
    # the application layer is not: editing the command line keeps the user's cache
    (pkg / "core" / "newcore" / "part.py").unlink()
    (pkg / "cli" / "__init__.py").write_bytes((pkg / "cli" / "__init__.py").read_bytes() + b"\n# ui only\n")
    assert cache.source_hash(pkg) == before


def test_an_entry_made_by_other_code_is_not_used(cache_dir, monkeypatch):
    assert cache.store("equation", {"x": 1}, {"text": "old"})
    assert cache.load("equation", {"x": 1}) == {"text": "old"}
    monkeypatch.setattr(cache, "code_hash", lambda: "0" * 64)  # as after editing a core module
    assert cache.load("equation", {"x": 1}) is None


def test_store_writes_atomically_through_fileio(cache_dir, monkeypatch):
    from c0tool.core import fileio

    calls = []
    real = fileio.atomic_write_bytes
    monkeypatch.setattr(cache, "atomic_write_bytes", lambda *a, **kw: calls.append(a[0]) or real(*a, **kw))
    assert cache.store("equation", {"y": 2}, {"text": "t"})
    assert len(calls) == 1 and Path(calls[0]).parent == cache_dir
    assert [p.name for p in cache_dir.iterdir() if p.name.endswith(".tmp")] == []
