"""solve's answers checked against committed scenes it was not allowed to read.

For each finished lattice-start scene of the study and each of its committed tolerances,
``benchmarks/holdout_check.py`` asks ``c0tool solve`` that scene's question with the tune
folder holding every other results file, and judges the c0 it gives against the held-out
scene's own runs (:func:`judge`), and where it gives the rule beside a nearest case's c0, that
c0 too. The record, by basis (``model``, ``rule``, ``none``), is committed beside the results files as ``holdout.json`` (format
:data:`HOLDOUT_FORMAT`) with the study it was measured on (:func:`study_stamp`), so that
``solve`` can say how often an answer of its kind met the tolerance of a scene it had not
seen (:func:`record`), and a test can say when the record is older than the study.

A c0 is judged as a user who ran it would see it: the held-out runs within 5 % of it
(:func:`c0tool.engine.spec.within_refinement`) all met the tolerance (``met``), all failed it (``failed``), or both
(``between``); where no run is that close, the nearest run below and the nearest above
(both met, both failed, or one each: ``between``); ``above_scan`` or ``below_scan`` where it
lies beyond the scan (above a scan whose top run met, a c0 most likely meets it too; below
the lowest run, nothing says). The pass rule is the engine's (:meth:`c0tool.engine.spec.RunResult.passes`).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Optional

from ..engine.spec import within_refinement
from .calibration import Study, folder_stamps, load_studies

__all__ = ["HOLDOUT_FORMAT", "HOLDOUT_NAME", "VERDICTS", "held_out_scenes", "judge", "record",
           "committed", "study_stamp"]

HOLDOUT_FORMAT = "c0tool-holdout/1"
HOLDOUT_NAME = "holdout.json"
VERDICTS = ("met", "failed", "between", "above_scan", "below_scan")


def held_out_scenes(folder=None) -> list[Study]:
    """The scenes the check holds out in turn: finished, lattice start, compaction against rho0
    with the max metric (what ``solve`` answers for), in file order."""
    return sorted((s for s in load_studies(folder)
                   if not s.case.get("jitter") and s.case.get("reference", "rho0") == "rho0"
                   and s.case.get("metric", "max") == "max"), key=lambda s: s.source)


def study_stamp(folder=None) -> list[list]:
    """What a record was measured on: every finished results file's name, run count and a digest
    of its runs' keys (a scene run again with as many runs is another study)."""
    return [list(x) for x in _stamp(*folder_stamps(folder))]


@functools.lru_cache(maxsize=4)
def _stamp(where: str, stamps: tuple) -> tuple:
    """:func:`study_stamp` of a folder as its files are now (``stamps``: their paths, times and
    sizes, :func:`c0tool.study.calibration.folder_stamps`), computed once per state of the folder,
    as its studies are: solve reads the record twice (the answer's basis, a quoted nearest case)."""
    import hashlib

    return tuple(sorted((Path(s.source).name, len(s.runs),
                         hashlib.sha256(repr(sorted(str(r.get("key")) for r in s.runs)).encode()).hexdigest()[:16])
                        for s in load_studies(where)))


def judge(study: Study, c0_over_U: float, eps_tol: float, u_err_tol: Optional[float] = None) -> str:
    """How a c0 fared in a committed scene's runs, one of :data:`VERDICTS`.

    >>> class R:  # three runs: 1 U failed, 2 and 4 U met 1 %
    ...     def __init__(self, c0, ok): self.c0, self.ok = c0, ok
    ...     def passes(self, eps, u, reference="rho0", metric="max"): return self.ok
    >>> class S: results, case = (R(1.0, False), R(2.0, True), R(4.0, True)), {}
    >>> judge(S, 3.0, 0.01), judge(S, 1.5, 0.01), judge(S, 1.02, 0.01), judge(S, 8.0, 0.01), judge(S, 0.5, 0.01)
    ('met', 'between', 'failed', 'above_scan', 'below_scan')
    >>> class T: results, case = (R(1.0, False), R(1.04, True), R(2.0, True)), {}   # both within 5 % of 1.02
    >>> judge(T, 1.02, 0.01)
    'between'
    """
    reference = study.case.get("reference", "rho0")
    runs = sorted(study.results, key=lambda r: r.c0)

    def ok(r):
        return r.passes(eps_tol, u_err_tol, reference=reference)

    near = [ok(r) for r in runs if within_refinement(r.c0, c0_over_U)]
    if not near:
        below = [r for r in runs if r.c0 < c0_over_U]
        above = [r for r in runs if r.c0 > c0_over_U]
        if not below or not above:
            return "below_scan" if not below else "above_scan"
        near = [ok(below[-1]), ok(above[0])]
    return "met" if all(near) else "failed" if not any(near) else "between"


def committed(folder=None) -> Optional[dict]:
    """The folder's committed record as written (``by_basis``, ``rows``, ``study``, ...), with
    ``current`` (measured on the folder's study as it is now) and ``file``; None without one."""
    where, stamps = folder_stamps(folder)
    path = Path(where) / HOLDOUT_NAME
    if not any(p == str(path) for p, *_ in stamps):
        return None
    from .calibration import _docs, _shown

    doc = _docs(where, stamps).get(str(path))
    if not (isinstance(doc, dict) and doc.get("format") == HOLDOUT_FORMAT and isinstance(doc.get("by_basis"), dict)
            and isinstance(doc.get("rows"), list)):
        return None
    return {**doc, "current": doc.get("study") == study_stamp(folder), "file": _shown(path)}


def record(basis: str, folder=None) -> Optional[dict]:
    """The committed record of answers of this basis held out against the tune folder's
    scenes: ``answers``, the count of each of :data:`VERDICTS` (the c0 given, on the compaction
    alone), or for ``none`` ``none_right`` and ``none_wrong`` (no run of the held-out scene met
    the tolerance, or one did), ``file``, and ``current`` (measured on the folder's study as it is now). None where the folder
    holds no record, or none of this basis."""
    doc = committed(folder)
    got = None if doc is None else doc["by_basis"].get(basis)
    if not got or not got.get("answers"):
        return None
    # a "none" answer gives no c0 to judge: only whether none was right
    keys = ("answers", "none_right", "none_wrong") if basis == "none" else ("answers",) + VERDICTS
    return {**{k: int(got.get(k, 0)) for k in keys}, "file": doc["file"], "current": doc["current"]}
