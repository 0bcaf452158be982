"""The engine's answer to one ``solve``, and its memo on disk.

After the paper's c0, ``solve`` answers from the committed study: the committed case that
answers for the scene (:func:`committed_verdict`), the one c0 to type
(:func:`c0tool.study.recommend.recommend`) and the paper's c0 as the engine computes it
(:func:`paper_engine`). :func:`engine_answer` gives the three together.

They are a pure function of four things: the solve's result (its ``as_dict()``, with the
scheme), the velocity tolerance, the results files of the tune folder, and c0tool's own
code. Reading and matching the study is most of what a warm ``solve`` does after its
imports, so the three are kept in the cache folder (:func:`c0tool.core.cache.cache_dir`,
``answers/``), one pickle per question, under a key of all four:

- the solve's result and the tolerance, as canonical JSON;
- the tune folder (:func:`c0tool.study.calibration.folder_stamps`: its path and each
  results file's modification time and size, so a new or changed run is a new key);
- every ``c0tool/**/*.py`` file's relative path, size and modification time, c0tool's
  version and Python's (an edit to any layer is a new key; the core cache keys on the
  core alone, because nothing above the core computes what it stores).

At most :data:`MAX_ENTRIES` are kept (the oldest written go first). The stored key is compared whole on reading; an entry that cannot be read, or holds
another key, is computed again and overwritten (atomically). A failure to read or write
falls back on computing: the memo is never a reason to fail, nor a reason for another
answer (``tests/test_answer.py`` checks a warm answer against a computed one). A kernel
given by its expression is not memoised (its name, ``user``, does not say which).
It is a pickle, so it is read only from the user's own cache folder, as the study's
index is (:mod:`c0tool.study.index`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
import sys
from pathlib import Path
from typing import Optional

from .. import __version__
from ..core.cache import cache_dir
from ..core.fileio import atomic_write_bytes
from ..core.kernels import builtin_names
from .calibration import folder_stamps, unreadable_files

__all__ = ["committed_verdict", "paper_engine", "engine_answer"]

#: bumped whenever the layout of an entry changes
FORMAT_VERSION = 1
#: the most entries kept (about 10 to 30 kB each): a script that sweeps eps0 over thousands of
#: values asks as many questions, and the oldest written are removed beyond this
MAX_ENTRIES = 1000


def snap_to_committed(out: dict) -> tuple[dict, list[str]]:
    """The solve's result with its Re, alpha, k and jitter replaced by a committed scene's where
    within :data:`c0tool.study.calibration.SAME_SCENE_RTOL` (of any kernel and N: the model and the
    nearest case read them too), and eps0 by a committed tolerance just below it (never above:
    that would loosen the user's tolerance), and one line per value replaced (the engine's answer
    is read for the committed value; the paper's c0 is for the value given)."""
    from .calibration import SAME_SCENE_RTOL, load_studies

    studies = load_studies()
    seen = {"re": {s.re for s in studies}, "alpha": {float(s.summary["alpha"]) for s in studies},
            "k": {float(s.summary["k"]) for s in studies}, "jitter": {float(s.case.get("jitter") or 0.0) for s in studies},
            "eps0": {float(v["eps_tol"]) for s in studies for v in s.summary["by_tolerance"]}}
    snapped, said = dict(out), []
    for key, values in seen.items():
        x = out.get(key)
        if not x:
            continue
        near = [v for v in values if v and v != x and abs(v / x - 1) <= SAME_SCENE_RTOL and (key != "eps0" or v < x)]
        if near:
            v = min(near, key=lambda v: abs(v / x - 1))
            snapped[key] = v
            name = {"re": "Re"}.get(key, key)
            said.append(f"{name} = {x:.7g} is read as the committed {name} = {v:g} (within {100 * SAME_SCENE_RTOL:g} %: "
                        "the same scene for the engine; the paper's c0 is computed for the value given)")
    return snapped, said


def committed_verdict(sol, scheme: str) -> dict | None:
    """The committed engine verdict for this solve (:func:`c0tool.study.calibration.committed_case`),
    None where the engine does not run the scene's kernel or EOS. ``sol`` is a solve result or its
    dict (as :func:`snap_to_committed` gives it)."""
    from ..engine.kernelmap import runs_eos
    from .calibration import committed_case

    get = sol.get if isinstance(sol, dict) else (lambda key: getattr(sol, key))
    if get("kernel") not in builtin_names(solvable=True) or not runs_eos(scheme, get("gamma")):
        return None  # the engine runs the built-in kernels, each scheme with its own EOS
    return committed_case(get("kernel"), get("layers"), get("re"), get("alpha"), get("k"), get("eps0"),
                          mass=get("mass"), scheme=scheme)


def paper_engine(problem, sol, verdict) -> dict | None:
    """The paper's c0 as the engine computes it (Laplacian ``morris``, its viscous term; what
    tune and verify compute), with the engine's verdict only where that c0 was measured.

    None when no engine verdict is shown: then there is nothing to attach it to.
    """
    import dataclasses

    from ..core.solve import SolveError, solve
    from ..engine.verify import ENGINE_LAPLACIAN
    from .recommend import paper_c0_measured

    if verdict is None:
        return None
    if sol.laplacian == ENGINE_LAPLACIAN:
        c0 = sol.c0
    else:
        try:
            c0 = solve(dataclasses.replace(problem, laplacian=ENGINE_LAPLACIAN), with_equation=False).c0
        except SolveError:  # (34) has no solution with the factor-2 Laplacian here
            c0 = None
    kappa = None if c0 is None else c0 / sol.U
    return {"c0": c0, "c0_over_U": kappa, "laplacian": ENGINE_LAPLACIAN,
            "what": "the paper's c0 (34) with the engine's viscous term (Laplacian morris), as tune and verify "
                    "compute it; verdict: the engine's, only where this c0 was measured in this scene",
            "verdict": paper_c0_measured(kappa, verdict, sol.eps0)}


def _computed(problem, sol, out: dict, u_err: Optional[float]) -> dict:
    from .recommend import recommend

    # a disordered start (--jitter) is answered by its own seeds: the lattice start's verdict is another scene's
    out, snapped = snap_to_committed(out) if out.get("kernel") in builtin_names(solvable=True) else (out, [])
    verdict = None if out.get("jitter") else committed_verdict(out, out["scheme"])
    rec = recommend(out, verdict, u_err_tol=u_err)
    rec["warnings"][:0] = snapped
    bad = unreadable_files()
    if bad:  # the answer is from the other files: said, not silent
        rec["warnings"].append(
            f"{len(bad)} results file{'s' if len(bad) != 1 else ''} of the tune folder could not be read as JSON and "
            f"{'were' if len(bad) != 1 else 'was'} skipped: {', '.join(bad[:3])}{', ...' if len(bad) > 3 else ''}; "
            "this answer is from the others.")
    return {"verdict": verdict, "recommendation": rec, "paper_engine": paper_engine(problem, sol, verdict)}


@functools.lru_cache(maxsize=1)
def _code_stamp() -> tuple:
    """Every source file of the installed package as (relative path, size, mtime_ns)."""
    root = Path(__file__).resolve().parents[1]
    stamps = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                try:
                    st = os.stat(path)
                except OSError:
                    continue
                stamps.append((os.path.relpath(path, root), st.st_size, st.st_mtime_ns))
    return (__version__, sys.version, tuple(stamps))


def _key(out: dict, u_err: Optional[float]) -> Optional[bytes]:
    try:
        question = json.dumps({"solve": out, "u_err": u_err}, sort_keys=True, separators=(",", ":"), allow_nan=True)
    except (TypeError, ValueError):  # a result JSON cannot hold: not memoised
        return None
    return pickle.dumps((FORMAT_VERSION, _code_stamp(), folder_stamps(), question), protocol=pickle.HIGHEST_PROTOCOL)


def engine_answer(problem, sol, out: dict, u_err: Optional[float] = None) -> dict:
    """The engine's answer to a solve: ``verdict`` (:func:`committed_verdict`), ``recommendation``
    (:func:`c0tool.study.recommend.recommend`) and ``paper_engine`` (:func:`paper_engine`), from
    the memo when this question was answered before with the same study and code.

    ``out`` is ``sol.as_dict()`` with the engine's ``scheme``; ``u_err`` the velocity tolerance
    (None: the recommendation's default). Callers must not modify what they get."""
    root = cache_dir()
    key = _key(out, u_err) if root is not None and out.get("kernel") in builtin_names(solvable=True) else None
    if key is None:
        return _computed(problem, sol, out, u_err)
    path = root / "answers" / (hashlib.sha256(key).hexdigest()[:40] + ".pickle")
    try:
        held = pickle.loads(path.read_bytes())
        if isinstance(held, dict) and held.get("key") == key and isinstance(held.get("answer"), dict):
            return held["answer"]
    except Exception:  # missing, truncated, or another key: computed again
        pass
    answer = _computed(problem, sol, out, u_err)
    try:
        atomic_write_bytes(path, pickle.dumps({"key": key, "answer": answer}, protocol=pickle.HIGHEST_PROTOCOL),
                           make_parents=True)
        _prune(path.parent)
    except Exception:  # a read-only or full disk: computed again next time
        pass
    return answer


def _prune(folder: Path) -> None:
    """Keep the :data:`MAX_ENTRIES` most recently written entries of the memo."""
    entries = [e for e in os.scandir(folder) if e.name.endswith(".pickle")]
    if len(entries) <= MAX_ENTRIES:
        return
    entries.sort(key=lambda e: e.stat().st_mtime_ns)
    for e in entries[:len(entries) - MAX_ENTRIES]:
        try:
            os.unlink(e.path)
        except OSError:  # removed by another process meanwhile
            pass
