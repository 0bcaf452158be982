"""The engine's verdicts committed in ``reports/tune``: read once, matched to a scene.

``solve`` prints the paper's c0 beside the practitioners' rules, but only a run of the
engine tells which of them keeps the compaction within a tolerance. ``c0tool tune``
writes one results file per case (format ``c0tool-tune/1``: ``case``, ``runs`` and, when
the search has finished, ``summary``, the ``--json`` document with one verdict per
tolerance in ``by_tolerance``). This module reads the finished ones
(:func:`load_studies`), and :func:`committed_case` picks the committed case nearest to a
scene (same kernel, alpha and k; the nearest N and Re, in log distance; the nearest
tolerance) and says whether it is the scene itself or only the nearest one. The report's
"Speed against error" section reads the same studies.

The committed study ships with the tool: a wheel holds ``reports/tune/*.json`` as the
package data ``c0tool/study/data/`` (pyproject.toml maps the folder, so the repository
keeps one copy), read from the package's folder; a clone or an editable install
reads ``reports/tune`` itself. ``$C0TOOL_TUNE_DIR`` names another folder.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path

from ..core.channel import reynolds

__all__ = ["TUNE_DIR", "TUNE_FORMAT", "TUNE_DIR_ENV", "Study", "load_studies", "folder_stamps", "committed_case", "scene_distance",
           "committed_name", "plain_setup", "scene_label", "setup_words", "scene_c0x", "unfinished_scan",
           "unfinished_scans"]

#: the repository's folder of the committed study, as users and the report name it
COMMITTED = "reports/tune"
#: the environment variable that names another folder of tune results
TUNE_DIR_ENV = "C0TOOL_TUNE_DIR"


def _committed_dir() -> Path:
    """The committed study: the package data of a wheel, else the repository's reports/tune."""
    # the package's own folder, as importlib.resources.files(__package__) gives it for an
    # installed package (pip installs files, never a zip); importing importlib.resources
    # cost a warm solve some 3 ms
    packaged = Path(__file__).resolve().parent / "data"
    if packaged.is_dir():  # an installed wheel: reports/tune/*.json copied in at build time
        return packaged
    return Path(__file__).resolve().parents[2] / COMMITTED


#: where committed tune results live: ``c0tool/study/data`` in a wheel, the repository's
#: reports/tune in a clone or an editable install; ``$C0TOOL_TUNE_DIR`` names another folder
TUNE_DIR = _committed_dir()


@dataclass(frozen=True)
class Study:
    """One finished tune case: its file, its parameters (``case``), its ``summary`` and the
    full record of every run (``runs``: :meth:`c0tool.engine.spec.RunResult.to_dict` each)."""

    source: str
    case: dict
    summary: dict
    runs: tuple = ()

    @functools.cached_property
    def results(self) -> tuple:
        """Every run as a :class:`c0tool.engine.spec.RunResult`, for its one pass rule."""
        from ..engine.spec import RunResult

        return tuple(RunResult.from_dict(r) for r in self.runs)

    def run_at(self, c0_over_U: float) -> dict | None:
        """The full record of the run at this c0 (U = 1 in the engine), or None."""
        return next((r for r in self.runs if math.isclose(r["params"]["c0"], c0_over_U, rel_tol=1e-12)), None)

    def result_at(self, c0_over_U: float):
        """The :class:`c0tool.engine.spec.RunResult` this scan ran at this c0 (to 1e-9: the same c0
        read back from another scan or a seed's, through the JSON), or None."""
        return next((r for r in self.results if math.isclose(r.c0, c0_over_U, rel_tol=1e-9)), None)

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


def _folder(folder) -> Path:
    if folder is not None:
        return Path(folder)
    explicit = os.environ.get(TUNE_DIR_ENV)
    if explicit and not Path(explicit).is_dir():  # as --tune-dir: a folder named that is not there is bad input
        from ..core.errors import InputError

        raise InputError(f"{TUNE_DIR_ENV}={explicit}: no such folder")
    return Path(explicit) if explicit else TUNE_DIR


def committed_name(path) -> str | None:
    """``reports/tune/NAME.json`` for a file of the committed study (wherever it is
    installed), else None."""
    try:
        Path(path).resolve().relative_to(_committed_root())
    except (ValueError, OSError):
        return None
    return f"{COMMITTED}/{Path(path).name}"


@functools.lru_cache(maxsize=1)
def _committed_root() -> Path:
    return TUNE_DIR.resolve()


def _shown(path: Path) -> str:
    """A results file as a user can find it: ``reports/tune/NAME.json`` for the committed
    ones (the same name in a wheel), the path itself for others."""
    return committed_name(path) or str(path)


def load_studies(folder=None) -> list[Study]:
    """Every finished tune case in ``folder`` (default :data:`TUNE_DIR`), in file-name order.

    Files that are not tune results, or whose search has not finished (no ``summary``),
    are skipped: a half-done case gives no verdict.
    """
    return list(_studies(*folder_stamps(folder)))


def folder_stamps(folder=None) -> tuple[str, tuple[tuple[str, int, int], ...]]:
    """The folder :func:`load_studies` reads (``folder``, else ``$C0TOOL_TUNE_DIR``, else
    :data:`TUNE_DIR`) and its results files as ``(path, mtime_ns, size)``, in name order:
    what the studies read from it are a function of (a file that changes changes its stamp)."""
    where = _folder(folder)
    try:
        files = sorted(where.glob("*.json"))
    except OSError:
        return str(where), ()
    stamps = []
    for path in files:
        try:
            st = path.stat()
        except OSError:
            continue
        stamps.append((str(path), st.st_mtime_ns, st.st_size))
    return str(where), tuple(stamps)


@functools.lru_cache(maxsize=4)
def _docs(folder: str, stamps: tuple) -> dict:
    """The folder's parsed files, read once per process for both the finished studies and
    the unfinished scans (each load of the index unpickles every file; loaded once for
    each, it took about a third of the engine's answer to a new question)."""
    from .index import parsed

    return parsed(folder, stamps)


@functools.lru_cache(maxsize=16)
def _studies(folder: str, stamps: tuple) -> tuple[Study, ...]:
    """The studies of these files as they are now: one solve asks for them several times
    (its case, the model, the alpha lever), and a file is parsed again only when it
    changes (:mod:`c0tool.study.index` keeps the parsed files between runs). Callers must
    not modify what they get (it is shared)."""
    from ..engine.spec import TUNE_FORMAT  # here, not at the top: a solve answered from its memo needs only the stamps

    docs = _docs(folder, stamps)
    out = []
    for path, *_ in stamps:
        doc = docs[path]
        if not (isinstance(doc, dict) and doc.get("format") == TUNE_FORMAT
                and isinstance(doc.get("summary"), dict) and isinstance(doc.get("case"), dict)
                and doc["summary"].get("by_tolerance")):
            continue
        runs = tuple(r for r in doc.get("runs", []) if isinstance(r, dict) and isinstance(r.get("params"), dict))
        out.append(Study(_shown(Path(path)), doc["case"], doc["summary"], runs))
    return tuple(out)


def unreadable_files(folder=None) -> list[str]:
    """The results files of the folder (:func:`folder_stamps`) that could not be read as JSON:
    skipped by every reader here, so an answer from the rest says so (a corrupt file in a
    ``$C0TOOL_TUNE_DIR`` of one's own otherwise left solve answering from the 10 U rule, silently)."""
    folder, stamps = folder_stamps(folder)
    docs = _docs(folder, stamps)
    return [_shown(Path(path)) for path, *_ in stamps if docs.get(path) is None]


def unfinished_scans(folder=None) -> tuple[Study, ...]:
    """Every tune results file of the folder whose search has not finished, with its runs
    (:func:`unfinished_scan` finds a scene's)."""
    return _unfinished(*folder_stamps(folder))


def unfinished_scan(kernel: str, N: int, re: float, alpha: float, k: float, folder=None, mass: str = "rho0",
                    scheme: str = "summation") -> Study | None:
    """This lattice-start scene's results file whose search has not finished (no ``summary``),
    or None: the runs an interrupted tune or study left, committed so that ``c0tool study``
    resumes them. Its runs are measurements of this very scene; no verdict is (the ``summary``
    of the Study returned holds the scene only: kernel, layers, re, alpha, k, nu, and the
    ``tune_wall_time_s`` its sessions took so far)."""
    return next((s for s in unfinished_scans(folder)
                 if s.case.get("kernel") == kernel and s.case.get("N") == N and _close(_case_re(s.case), re)
                 and _close(s.case.get("alpha"), alpha) and _close(s.case.get("k"), k)
                 and s.case.get("scheme") == scheme and not s.case.get("jitter") and s.case.get("mass") == mass
                 and s.case.get("metric", "max") == "max" and s.case.get("reference", "rho0") == "rho0"), None)


def _case_re(case: dict) -> float | None:
    if case.get("re") is not None:
        return float(case["re"])
    return reynolds(float(case["nu"]), case["N"]) if case.get("nu") is not None and case.get("N") else None


@functools.lru_cache(maxsize=16)
def _unfinished(folder: str, stamps: tuple) -> tuple[Study, ...]:
    """The tune results files of this folder whose search has not finished, with their runs."""
    from ..engine.spec import TUNE_FORMAT

    docs = _docs(folder, stamps)
    out = []
    for path, *_ in stamps:
        doc = docs[path]
        if not (isinstance(doc, dict) and doc.get("format") == TUNE_FORMAT and isinstance(doc.get("case"), dict)):
            continue
        if isinstance(doc.get("summary"), dict) and doc["summary"].get("by_tolerance"):
            continue  # finished: load_studies has it
        runs = tuple(r for r in doc.get("runs", []) if isinstance(r, dict) and isinstance(r.get("params"), dict))
        c, re = doc["case"], _case_re(doc["case"])
        if runs and re is not None:
            from ..core.channel import viscosity
            from ..engine.tune import session_wall_time

            # what its sessions took so far, by the rule a finished summary's tune_wall_time_s sums
            sessions = [x for x in doc.get("sessions", []) if isinstance(x, dict)]
            spent = session_wall_time(sessions, sum(float(r.get("wall_time_s") or 0.0) for r in runs))
            # the scene, as a finished summary gives it (no verdict: by_tolerance is what it lacks)
            scene = {"kernel": c.get("kernel"), "layers": c.get("N"), "re": re, "alpha": c.get("alpha"),
                     "k": c.get("k"), "nu": c["nu"] if c.get("nu") is not None else viscosity(re, c["N"]),
                     "tune_wall_time_s": spent}
            out.append(Study(_shown(Path(path)), c, scene, runs))
    return tuple(out)


def scene_c0x(N: int, re: float, k: float) -> float | None:
    """c0x = 2 nu/h - U of a scene (units U = d = 1, h = k d), None where it has no viscous plateau."""
    from ..core.channel import viscosity
    from ..core.timestep import viscous_crossover

    return viscous_crossover(1.0, k, viscosity(re, N))


def _has_plateau(N: int, re: float, k: float) -> bool:
    """Whether the scene has a viscous plateau, c0x = 2 nu/h - U > 0."""
    return scene_c0x(N, re, k) is not None


#: how close (relative) a scene's Re, alpha, k, jitter or eps0 must be to a committed scene's to
#: be read as that scene (:func:`c0tool.study.answer.snap_to_committed`): a user who gives nu
#: (PySPH's parameter) rounded to 4 digits lands some 1e-5 off the committed Re, and was sent to
#: re-measure a committed scene; a 0.1 % change of any of them moves nothing the engine resolves
SAME_SCENE_RTOL = 1e-3


def _close(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return False


def scene_label(kernel: str, N: int, re: float, *, alpha: float = 0.1, k: float = 1.0, scheme: str = "summation",
                jitter: float = 0.0, mass: str = "rho0", seed: int | None = None) -> str:
    """A scene as the report names it: kernel, N and Re, then what differs from the ideal set-up
    (with ``seed``, the one disordered start; without, the scene of every seed).

    >>> scene_label("morris", 10, 1.0)
    'morris, N 10, Re 1'
    >>> scene_label("monaghan", 16, 10.0, k=1.3, scheme="wcsph", jitter=0.02)
    'monaghan, N 16, Re 10, k 1.3 (wcsph, jitter 0.02 d)'
    >>> scene_label("monaghan", 16, 10.0, jitter=0.02, seed=2)
    'monaghan, N 16, Re 10 (jitter 0.02 d, seed 2)'
    """
    extra = ([scheme] if scheme != "summation" else []) + setup_words(jitter=jitter, mass=mass, seed=seed)
    head = (f"{kernel}, N {N}, Re {re:g}" + ("" if math.isclose(alpha, 0.1) else f", alpha {alpha:g}")
            + ("" if math.isclose(k, 1.0) else f", k {k:g}"))
    return head + (f" ({', '.join(extra)})" if extra else "")


def setup_words(*, jitter: float = 0.0, mass: str = "rho0", seed: int | None = None) -> list[str]:
    """How a scene's start differs from the ideal lattice, in the words every label and title uses.

    >>> setup_words(jitter=0.02, seed=3, mass="lattice")
    ['jitter 0.02 d, seed 3', 'mass lattice']
    """
    out = [f"jitter {jitter:g} d" + ("" if seed is None else f", seed {seed}")] if jitter else []
    return out + ([f"mass {mass}"] if mass != "rho0" else [])


def scene_distance(N: int, re: float, N_case: int, re_case: float) -> float:
    """How far a committed case is from a scene: |ln(N/N_case)| + |ln(Re/Re_case)|.

    >>> round(scene_distance(16, 100.0, 16, 10.0), 4)   # Re ten times the case's
    2.3026
    """
    return abs(math.log(N / N_case)) + abs(math.log(re / re_case))


def plain_setup(s: Study, mass: str, scheme: str = "summation") -> bool:
    """The engine set-up solve answers for (lattice start, compaction against rho0) with this
    particle mass and scheme (``summation``, the paper's; ``wcsph``, PySPH's WCSPHScheme)."""
    c = s.case
    return (c.get("scheme") == scheme and not c.get("jitter") and c.get("mass", "rho0") == mass
            and c.get("metric", "max") == "max"
            and c.get("reference", "rho0") == "rho0")


def _tolerance(study: Study, eps0: float) -> tuple[dict, bool]:
    """The committed verdict a tolerance eps0 may use, and whether it covers eps0.

    The largest committed tolerance not above eps0 (a c0 that met a stricter tolerance
    meets eps0: the verdict covers it); without one, the smallest committed tolerance,
    which does not cover eps0.
    """
    tols = sorted(study.summary["by_tolerance"], key=lambda v: v["eps_tol"])
    below = [v for v in tols if v["eps_tol"] <= eps0 * (1 + 1e-9)]
    return (below[-1], True) if below else (tols[0], False)


def committed_case(kernel: str, N: int, re: float, alpha: float, k: float, eps0: float,
                   folder: Path | None = None, mass: str = "rho0", scheme: str = "summation") -> dict | None:
    """The committed case that answers for the scene: this scene's, or the nearest one
    (same kernel, alpha, k, mass and scheme), with its answer at the tolerance.

    The study layer's verdict type is :class:`c0tool.study.speed.SceneVerdict` (a scene at
    a tolerance, for the report); this is the plain dict ``solve`` reads.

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
    mass : str
        The particle mass (``rho0`` or ``lattice``): only cases run with it count.
    scheme : str
        The engine's scheme (``summation`` or ``wcsph``): only cases run with it count.

    Returns
    -------
    dict or None
        None when no ideal-lattice case of this kernel, alpha, k, mass and scheme is committed. Else
        ``source`` (the file), ``exact`` (the case is this N, Re and tolerance), ``case``
        (its ``layers``, ``re``, ``alpha``, ``k``, ``scheme``, ``window_periods``),
        ``eps_tol`` (the committed tolerance used), ``cheapest`` (``c0``, ``c0_over_U``,
        ``steps``, ``eps_max``, ``u_err_l2`` of the cheapest feasible run, or None),
        ``feasible_ranges`` (in units of U), ``same_cost_c0_over_U`` (the feasible c0 that
        cost as few steps as the cheapest: the viscous limit binds there), ``runs`` and ``criteria`` (``paper``,
        ``rule_10U``, ``morris1997``: ``c0_over_U``, ``feasible``, ``steps_vs_cheapest``, and
        ``eps_max``, ``u_err_l2`` of that criterion's run). Also ``this_scene`` (the case has
        this N and Re, whatever the tolerance), ``scene_distance`` (:func:`scene_distance`),
        ``runs_in_file`` (every run the results file holds: a search may have used fewer),
        ``covers`` (the committed tolerance used is not above eps0, so its verdict holds for
        eps0: the largest such is used, else the smallest committed one), ``mass``, and
        ``closest`` (the run nearest to passing, as ``cheapest``), ``scan_top`` (the largest
        c0/U run: a feasible range ending there means "and above"), and ``nearer_other_regime``
        (``layers``, ``re``, ``source``, ``scene_distance`` of a case nearer than this one but in
        the other time-step regime, else None).
    """
    studies = [s for s in load_studies(folder) if plain_setup(s, mass, scheme) and s.summary.get("kernel") == kernel
               and _close(s.summary.get("alpha"), alpha) and _close(s.summary.get("k"), k)]
    if not studies:
        return None
    # the nearest of the scene's own time-step regime first (docs/cli.md: a c0 measured in the other
    # regime is never carried over, so a nearer case there would only hide one that can answer)
    plateau = _has_plateau(N, re, k)
    best = min(studies, key=lambda s: (_has_plateau(s.summary["layers"], s.re, float(s.summary["k"])) != plateau,
                                       scene_distance(N, re, s.summary["layers"], s.re), s.source))
    # a case nearer than ``best`` but in the other regime: named beside it, so that "the nearest" is
    # never read as the nearest of all (monaghan N 12, Re 30 got N 10, Re 100, 1.39 away, while N 13,
    # Re 10 lay 1.18 away across the regime boundary)
    across = [x for x in studies if _has_plateau(x.summary["layers"], x.re, float(x.summary["k"])) != plateau]
    other = min(across, key=lambda x: (scene_distance(N, re, x.summary["layers"], x.re), x.source), default=None)
    nearer = (None if other is None or _has_plateau(best.summary["layers"], best.re, float(best.summary["k"])) != plateau
              or scene_distance(N, re, other.summary["layers"], other.re)
              >= scene_distance(N, re, best.summary["layers"], best.re) else
              {"layers": other.summary["layers"], "re": other.re, "source": other.source,
               "scene_distance": scene_distance(N, re, other.summary["layers"], other.re)})
    v, covers = _tolerance(best, eps0)
    this_scene = best.summary["layers"] == N and _close(best.re, re)
    exact = this_scene and _close(v["eps_tol"], eps0)
    s = best.summary
    criteria = {}
    for name, c in v["criteria"].items():
        run = best.run_at(c["c0_over_U"]) if c.get("c0_over_U") is not None else None
        criteria[name] = {**c, "eps_max": None if run is None else run.get("eps_max"),
                          "u_err_l2": None if run is None else run.get("u_err_l2"),
                          # how far its numbers go: a run that blew up has none, one stopped early a lower bound
                          "stable": None if run is None else bool(run.get("stable", True) and not run.get("truncated")),
                          "stopped_early": None if run is None else run.get("stopped_early") is not None}
    return {"source": best.source, "exact": bool(exact),
            "case": {"layers": s["layers"], "re": best.re, "alpha": s["alpha"], "k": s["k"],
                     "scheme": s.get("scheme"), "window_periods": s.get("window_periods"), "mass": mass},
            "eps_tol": v["eps_tol"], "cheapest": v["cheapest"], "feasible_ranges": v["feasible_ranges"],
            "same_cost_c0_over_U": v.get("same_cost_c0_over_U", []),
            "runs": s.get("runs_used", len(s.get("runs", []))), "runs_in_file": len(best.runs), "criteria": criteria,
            "this_scene": bool(this_scene), "scene_distance": scene_distance(N, re, s["layers"], best.re),
            "covers": bool(covers), "mass": mass, "closest": v.get("closest"), "nearer_other_regime": nearer,
            "scan_top": max((r["c0_over_U"] for r in s.get("runs", [])), default=None)}


def __getattr__(name: str):
    # TUNE_FORMAT is the engine's (c0tool.engine.spec), read lazily: importing it costs a warm
    # solve some 3 ms of dataclass creation, and one answered from its memo never needs it
    if name == "TUNE_FORMAT":
        from ..engine.spec import TUNE_FORMAT

        return TUNE_FORMAT
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
