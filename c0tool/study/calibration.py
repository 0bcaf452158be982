"""The engine's verdicts committed in ``reports/tune``: read once, matched to a scene.

``solve`` prints the paper's c0 beside the practitioners' rules, but only a run of the
engine tells which of them keeps the compaction within a tolerance. ``c0tool tune``
writes one results file per case (format ``c0tool-tune/1``: ``case``, ``runs`` and, when
the search has finished, ``summary``, the ``--json`` document with one verdict per
tolerance in ``by_tolerance``). This module reads the finished ones
(:func:`load_studies`), and :func:`engine_verdict` picks the committed case nearest to a
scene (same kernel, alpha and k; the nearest N and Re, in log distance; the nearest
tolerance) and says whether it is the scene itself or only the nearest one. The report's
"Speed against error" section reads the same studies.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

from ..core.channel import reynolds
from ..engine.spec import TUNE_FORMAT

__all__ = ["TUNE_DIR", "TUNE_FORMAT", "Study", "load_studies", "engine_verdict"]

#: where committed tune results live: the repository's reports/tune (a clone or an editable
#: install); ``$C0TOOL_TUNE_DIR`` names another folder
TUNE_DIR = Path(__file__).resolve().parents[2] / "reports" / "tune"


@dataclass(frozen=True)
class Study:
    """One finished tune case: its file, its parameters (``case``), its ``summary`` and the
    full record of every run (``runs``: :meth:`c0tool.engine.spec.RunResult.to_dict` each)."""

    source: str
    case: dict
    summary: dict
    runs: tuple = ()

    def run_at(self, c0_over_U: float) -> dict | None:
        """The full record of the run at this c0 (U = 1 in the engine), or None."""
        return next((r for r in self.runs if math.isclose(r["params"]["c0"], c0_over_U, rel_tol=1e-12)), None)

    @property
    def ideal(self) -> bool:
        """The paper's set-up: summation scheme, ideal lattice start, mass from rho0."""
        c = self.case
        return (c.get("scheme") == "summation" and not c.get("jitter") and c.get("mass") == "rho0"
                and c.get("reference", "rho0") == "rho0")

    @property
    def re(self) -> float:
        s = self.summary
        if s.get("re") is not None:
            return float(s["re"])
        return reynolds(float(s["nu"]), s["layers"])  # U = d = 1

    def verdict(self, eps_tol: float) -> dict:
        """The verdict for the committed tolerance nearest to ``eps_tol`` (log distance)."""
        return min(self.summary["by_tolerance"], key=lambda v: abs(math.log(v["eps_tol"] / eps_tol)))


def _folder(folder) -> Path:
    if folder is not None:
        return Path(folder)
    explicit = os.environ.get("C0TOOL_TUNE_DIR")
    return Path(explicit) if explicit else TUNE_DIR


def _shown(path: Path) -> str:
    """A results file as a user can find it: relative to the repository for the committed ones."""
    try:
        return str(path.resolve().relative_to(TUNE_DIR.parent.parent))
    except ValueError:
        return str(path)


def load_studies(folder=None) -> list[Study]:
    """Every finished tune case in ``folder`` (default :data:`TUNE_DIR`), in file-name order.

    Files that are not tune results, or whose search has not finished (no ``summary``),
    are skipped: a half-done case gives no verdict.
    """
    try:
        files = sorted(_folder(folder).glob("*.json"))
    except OSError:
        return []
    out = []
    for path in files:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not (isinstance(doc, dict) and doc.get("format") == TUNE_FORMAT
                and isinstance(doc.get("summary"), dict) and isinstance(doc.get("case"), dict)
                and doc["summary"].get("by_tolerance")):
            continue
        runs = tuple(r for r in doc.get("runs", []) if isinstance(r, dict) and isinstance(r.get("params"), dict))
        out.append(Study(_shown(path), doc["case"], doc["summary"], runs))
    return out


def _close(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return False


def engine_verdict(kernel: str, N: int, re: float, alpha: float, k: float, eps0: float,
                   folder: Path | None = None) -> dict | None:
    """The committed engine verdict for the scene, or for the nearest committed case.

    Parameters
    ----------
    kernel : str
        Kernel name (``monaghan``, ``morris``, ``wendland-c2``).
    N : int
        Rows in the half channel.
    re, alpha, k : float
        Reynolds number U B / nu, artificial viscosity coefficient, smoothing ratio h/d.
    eps0 : float
        The tolerance on max(rho/rho0 - 1).
    folder : Path, optional
        Where to look (default ``$C0TOOL_TUNE_DIR``, else :data:`TUNE_DIR`).

    Returns
    -------
    dict or None
        None when no ideal-lattice case of this kernel, alpha and k is committed. Else
        ``source`` (the file), ``exact`` (the case is this N, Re and tolerance), ``case``
        (its ``layers``, ``re``, ``alpha``, ``k``, ``scheme``, ``window_periods``),
        ``eps_tol`` (the committed tolerance used), ``cheapest`` (``c0``, ``c0_over_U``,
        ``steps``, ``eps_max``, ``u_err_l2`` of the cheapest feasible run, or None),
        ``feasible_ranges`` (in units of U), ``same_cost_c0_over_U`` (the feasible c0 that
        cost as few steps as the cheapest: the viscous limit binds there), ``runs`` and ``criteria`` (``paper``,
        ``rule_10U``, ``morris1997``: ``c0_over_U``, ``feasible``, ``steps_vs_cheapest``).
    """
    studies = [s for s in load_studies(folder) if s.ideal and s.summary.get("kernel") == kernel
               and _close(s.summary.get("alpha"), alpha) and _close(s.summary.get("k"), k)]
    if not studies:
        return None
    best = min(studies, key=lambda s: (abs(math.log(s.summary["layers"] / N)) + abs(math.log(s.re / re)),
                                       s.source))
    v = best.verdict(eps0)
    exact = best.summary["layers"] == N and _close(best.re, re) and _close(v["eps_tol"], eps0)
    s = best.summary
    return {"source": best.source, "exact": bool(exact),
            "case": {"layers": s["layers"], "re": best.re, "alpha": s["alpha"], "k": s["k"],
                     "scheme": s.get("scheme"), "window_periods": s.get("window_periods")},
            "eps_tol": v["eps_tol"], "cheapest": v["cheapest"], "feasible_ranges": v["feasible_ranges"],
            "same_cost_c0_over_U": v.get("same_cost_c0_over_U", []),
            "runs": s.get("runs_used", len(s.get("runs", []))), "criteria": v["criteria"]}
