"""The cheapest c0 that meets a tolerance, measured in the engine, with as few runs as it takes.

For one case (kernel, scheme, N, Re or nu, alpha, k, jitter, mass) and one or more
compaction tolerances (and, optionally, a velocity-error tolerance), :func:`tune` runs
the engine where the search of :mod:`c0tool.engine.search` asks:

* ``find="cheapest"`` (the default): the top of the viscous plateau c0x first, where
  one exists; then, for the tolerances it fails, a scan upwards in cost that stops at the
  first passing point of each, and the bracket below it refined;
* ``find="smallest"``: also the lower end of every feasible range (the whole scan);
* ``find="map"``: every pass/fail crossing of the whole scan (the search of earlier
  versions).

Before any run it refuses a scene the machine has not the memory for. A tolerance at or
below the lattice's own (kinematic) compaction (:func:`lattice_floor`) is searched like any
other and marked: the paper's lattice cannot meet it, but the engine's particles relax
from the lattice, and committed runs compressed as little as half of it. The
criteria (the 10 U rule by default; ``criteria="all"`` adds the paper's c0 and Morris
1997) are run beside the search, after it where workers are short: the answer is
reported (``on_answer``) and saved as soon as the search is complete.

A run passes a tolerance eps_tol when it is stable, not truncated, ran its whole window,
max(rho/rho_ref - 1) <= eps_tol (rho_ref = rho0, or the rest lattice's own summation
density with ``reference="rest"``) and, with ``u_err_tol``, its velocity error <=
u_err_tol. The cheapest feasible c0 is the passing run with the fewest steps per unit
simulated time (1/dt with the real rule :func:`c0tool.core.timestep.time_step`); among runs of
equal cost (the plateau) the one with the smallest joint margin max(eps/eps_tol,
u_err/u_err_tol). The search's runs that fail every tolerance are stopped as soon as
their window shows it (``RunParams.stop_eps``), except with ``map``.

Each finished run is written at once (atomically) to the case's results file; a rerun of
the same case reads it back and uses every run it holds (keyed by :meth:`RunParams.key`),
so an interrupted tune loses only the runs in flight. SIGTERM and SIGINT end the workers,
record the session and raise :class:`c0tool.engine.runner.Interrupted`. This module
prints nothing.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence

import numpy as np

from ..core.channel import driving_force_of, half_width, reynolds, viscosity
from ..core.criteria import CRITERIA, RULE_OF_THUMB_EPS, morris1997, rule_10U
from ..core.errors import InputError
from ..core.jsonable import finite_or_none as _num
from ..core.fileio import atomic_write_bytes, atomic_write_text
from ..core.timestep import time_step
from . import search
from .pysph_run import physics, shared_build
from .results import versions
from .spec import TUNE_FORMAT as RESULTS_FORMAT
from .runner import Interrupted, Job, Runner, deferred_signals, interruptible
from .search import GOALS, Oracle, Request, SearchSpec
from .spec import (DEFAULT_WINDOW_PERIODS, MASS_CHOICES, REFINE_REL_TOL, METRICS, RUNNING_MAX_BOUNDS, SCHEMES, RunParams, RunResult,
                   below_lattice_floor, lattice_bounds)

__all__ = [
    "REFERENCES", "CRITERIA", "CRITERIA_CHOICES", "GOALS", "RESULTS_FORMAT", "ENGINE_ENV",
    "TuneCase", "Criterion", "ToleranceVerdict", "TuneResult", "ResultsFile", "Interrupted",
    "engine_from_env", "default_engine", "check_engine", "engine_kernels", "pysph_available", "paper_c0",
    "criteria_c0", "scan_points", "search_spec", "lattice_floor", "brackets", "feasible_ranges",
    "steps_per_time", "session_wall_time", "tune", "versions",
]

#: what compaction is measured against: ``rho0`` (the paper's) or ``rest`` (the undisturbed
#: lattice's own summation density, what a user who sets the mass from the initial
#: summation sees)
REFERENCES = ("rho0", "rest")
#: which criteria a tune runs: the 10 U rule (what a user would otherwise type), all
#: three, or none
CRITERIA_CHOICES = {"10U": ("rule_10U",), "all": CRITERIA, "none": ()}
#: the schema tag of a tune results file
#: environment variable that selects the engine: ``fake`` (:mod:`c0tool.engine.fake`),
#: ``replay:DIR`` (:mod:`c0tool.engine.replay`) or ``module:callable``; unset: PySPH
ENGINE_ENV = "C0TOOL_TUNE_ENGINE"
#: the velocity scale of the engine's units (d = U = rho0 = 1)
U = 1.0
#: runs whose cost per unit time differs by less than this (relative) cost the same
#: (the viscous limit h^2/(8 nu) does not depend on c0)
SAME_COST = 1e-9
SAME_C0 = search.SAME_C0


def _refuse(quantity: str, detail: str) -> InputError:
    """An :class:`InputError` about one quantity (named as :data:`c0tool.cli.common.OPTION_OF`
    knows it: ``eps_tol``, ``layers``, ``bracket`` ...; the command line words its option)."""
    return InputError.about(quantity, detail)


# ------------------------------------------------------------------------------ the case
@dataclass(frozen=True)
class TuneCase:
    """One scene and its tolerances: what ``c0tool tune`` is asked (units d = U = rho0 = 1).

    ``eps_tols`` are the compaction tolerances (one search serves all; the first is the
    headline one), ``u_err_tol`` the optional tolerance on the relative L2 velocity
    error. ``re`` or ``nu`` sets the viscosity (nu = U B / re, B = N sqrt(3)/2 d), the
    driving force is p = 2 nu U / B^2 (9). The scan has ``points`` log-spaced values of
    c0 between ``c0_min`` and ``c0_max`` (default: half the smallest paper's c0 and
    1.25 x the largest criterion); brackets are refined until hi/lo <= 1 + ``rel_tol``.
    ``find`` is the goal (:data:`c0tool.engine.search.GOALS`) and ``criteria`` which
    criteria are run (:data:`CRITERIA_CHOICES`); neither changes a run.
    """

    kernel: str
    eps_tols: tuple = (0.01,)
    u_err_tol: Optional[float] = None
    scheme: str = "summation"
    N: int = 16
    re: Optional[float] = 10.0
    nu: Optional[float] = None
    alpha: float = 0.1
    k: float = 1.0
    jitter: float = 0.0
    seed: int = 0
    mass: str = "rho0"
    reference: str = "rho0"
    points: int = 12
    rel_tol: float = REFINE_REL_TOL
    c0_min: Optional[float] = None
    c0_max: Optional[float] = None
    window_periods: float = DEFAULT_WINDOW_PERIODS  # the engine's measured rule (docs/engine-convergence.md)
    ncols: Optional[int] = None
    t_settle: Optional[float] = None
    max_steps: Optional[int] = None
    find: str = "cheapest"
    criteria: str = "10U"
    metric: str = "max"  # the compaction the tolerances bound (c0tool.engine.spec.METRICS); changes no run

    def __post_init__(self):
        object.__setattr__(self, "eps_tols", tuple(float(e) for e in self.eps_tols))
        if self.nu is not None:
            object.__setattr__(self, "re", None)

    def validate(self) -> "TuneCase":
        """Raise :class:`InputError` naming the quantity if a parameter is out of range."""
        if not self.eps_tols:
            raise _refuse("eps_tol", "is missing: give at least one tolerance")
        for e in self.eps_tols:
            if not (math.isfinite(e) and 0 < e < 1):
                raise _refuse("eps_tol", f"must be a number in (0, 1), got {e:g}")
        if len(set(self.eps_tols)) != len(self.eps_tols):
            raise _refuse("eps_tol", "is given twice")
        for name, allowed in (("scheme", SCHEMES), ("mass", MASS_CHOICES), ("reference", REFERENCES),
                              ("find", GOALS), ("criteria", tuple(CRITERIA_CHOICES)), ("metric", tuple(METRICS))):
            if getattr(self, name) not in allowed:
                raise _refuse(name, f"must be one of {', '.join(allowed)}, got {getattr(self, name)!r}")
        if self.metric != "max" and self.reference != "rho0":
            raise InputError(f"{{0}} {self.metric} bounds the compaction against rho0; {{1}} rest is for the max only",
                             "metric", "reference")
        if not (isinstance(self.N, int) and self.N >= 2):
            raise _refuse("layers", f"must be an integer >= 2, got {self.N}")
        if self.re is None and self.nu is None:
            raise InputError("give {0} or {1}", "re", "nu")
        for name in ("re", "nu", "k", "c0_min", "c0_max", "window_periods", "t_settle", "u_err_tol"):
            _positive(getattr(self, name), name)
        if not (math.isfinite(self.alpha) and self.alpha >= 0):
            raise _refuse("alpha", f"must be a finite number >= 0, got {self.alpha}")
        if not (math.isfinite(self.jitter) and 0 <= self.jitter < 0.5):
            raise _refuse("jitter", f"must be in [0, 0.5) (a fraction of d), got {self.jitter}")
        if not (isinstance(self.points, int) and self.points >= 3):
            raise _refuse("points", f"must be an integer >= 3, got {self.points}")
        if not (math.isfinite(self.rel_tol) and 0 < self.rel_tol < 1):
            raise _refuse("bracket", f"must be in (0, 1), got {self.rel_tol}")
        if self.c0_min is not None and self.c0_max is not None and not self.c0_min < self.c0_max:
            raise InputError(f"{{0}} ({self.c0_min:g}) must be below {{1}} ({self.c0_max:g})", "c0_min", "c0_max")
        for name in ("ncols", "max_steps"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and v >= 1):
                raise _refuse(name, f"must be a positive integer, got {v}")
        return self

    # -- the physics of the case
    @property
    def B(self) -> float:
        """Half width B = N sqrt(3)/2 d."""
        return half_width(self.N)

    @property
    def viscosity(self) -> tuple[float, float]:
        """(nu, p): nu = U B / re (or as given), p = 2 nu U / B^2 (9)."""
        nu = self.nu if self.nu is not None else viscosity(self.re, self.N, U=U)
        return nu, driving_force_of(nu, self.N, U=U)

    @property
    def h(self) -> float:
        return self.k  # h = k d, d = 1

    @property
    def c0x(self) -> Optional[float]:
        """The top of the viscous plateau, 2 nu/h - U (None: the CFL limit always binds)."""
        return search.plateau_end(self.h, self.viscosity[0], U)

    def params(self, c0: float, stop: bool = False) -> RunParams:
        """The engine run of this case at sound speed c0; ``stop`` asks it to end as soon as
        its window fails every tolerance (the stop fields are not part of its key)."""
        p = RunParams(kernel=self.kernel, c0=float(c0), scheme=self.scheme, N=self.N,
                      re=self.re, nu=self.nu, alpha=self.alpha, k=self.k, ncols=self.ncols,
                      jitter=self.jitter, seed=self.seed, mass=self.mass, t_settle=self.t_settle,
                      window_periods=self.window_periods, max_steps=self.max_steps)
        if stop:  # the running max bounds max and abs from below: p99 and mean are not stopped on it
            p = p.replace(stop_eps=max(self.eps_tols) if self.metric in RUNNING_MAX_BOUNDS else None,
                          stop_u_err=self.u_err_tol, stop_reference=self.reference)
        return p

    def name(self) -> str:
        """The results file's stem: every parameter that changes the runs.

        >>> TuneCase("monaghan", re=10.0).name()
        'monaghan_summation_N16_re10_a0.1_k1_j0_mrho0'
        """
        visc = f"re{self.re:g}" if self.nu is None else f"nu{self.nu:g}"
        parts = [self.kernel, self.scheme, f"N{self.N}", visc, f"a{self.alpha:g}", f"k{self.k:g}",
                 f"j{self.jitter:g}" + (f"s{self.seed}" if self.jitter and self.seed else ""),
                 f"m{self.mass}"]
        for value, tag in ((self.window_periods if self.window_periods != DEFAULT_WINDOW_PERIODS else None, "w"),
                           (self.ncols, "c"), (self.t_settle, "ts"), (self.max_steps, "max")):
            if value is not None:
                parts.append(f"{tag}{value:g}")
        return "_".join(parts)

    def passes(self, res: RunResult, eps_tol: float) -> bool:
        return res.passes(eps_tol, self.u_err_tol, reference=self.reference, metric=self.metric)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["eps_tols"] = list(self.eps_tols)
        return d


def _positive(value, name: str) -> None:
    if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise _refuse(name, f"must be a positive finite number, got {value}")


def paper_c0(case: TuneCase, eps_tol: float) -> Optional[float]:
    """The paper's c0 (34) for the engine's problem (Morris Laplacian), or None if (34) has none."""
    from .verify import paper_c0 as _verify_paper_c0

    nu, _ = case.viscosity
    try:
        sol = _verify_paper_c0(case.kernel, case.N, nu=nu, k=case.k, alpha=case.alpha, eps0=eps_tol)
    except ValueError:  # no solution of (34) for this input: the criterion gives no c0
        return None
    return sol.c0


def criteria_c0(case: TuneCase, eps_tol: float) -> dict:
    """The c0 of each criterion for tolerance eps_tol (units of U; ``None``: no c0).

    ``paper``: eq. (34) solved for this case (:func:`paper_c0`: Morris Laplacian, the
    engine's viscous term) with eps0 = eps_tol; ``rule_10U``: U/sqrt(eps_tol);
    ``morris1997``: Morris, Fox & Zhu (1997) with L = B and F = p.
    """
    nu, p = case.viscosity
    return {"paper": paper_c0(case, eps_tol), "rule_10U": rule_10U(U, eps_tol),
            "morris1997": morris1997(U, nu, case.B, p, eps_tol)}


def scan_points(case: TuneCase, criteria: dict) -> list[float]:
    """The scan grid: ``points`` log-spaced c0, ascending.

    ``criteria`` maps each tolerance to :func:`criteria_c0` (all three criteria, run or
    not, so the grid does not depend on which are run). The range runs from half the
    smallest paper's c0 (that of the largest tolerance; 0.02 U if the paper gives none)
    to 1.25 x the largest criterion (at least 10 U), unless ``c0_min``/``c0_max`` are given.
    """
    named = [c for crit in criteria.values() for c in crit.values() if c]
    papers = [crit["paper"] for crit in criteria.values() if crit["paper"]]
    lo = case.c0_min if case.c0_min is not None else 0.5 * min(papers, default=0.04)
    hi = case.c0_max if case.c0_max is not None else 1.25 * max(named + [rule_10U(U, RULE_OF_THUMB_EPS)])
    if not lo < hi:
        raise InputError(f"{{0}} ({lo:g}) must be below {{1}} ({hi:g})", "c0_min", "c0_max")
    return search.distinct(np.geomspace(lo, hi, case.points))


def search_spec(case: TuneCase, criteria: dict, eps_tols: Optional[Sequence[float]] = None) -> SearchSpec:
    """The :class:`~c0tool.engine.search.SearchSpec` of a case (``eps_tols``: the tolerances
    the search serves, default all)."""
    grid = scan_points(case, criteria)
    c0x = case.c0x
    if c0x is not None:
        c0x = None if c0x < grid[0] * (1 - SAME_C0) else min(c0x, grid[-1])
    extra = [crit[n] for crit in criteria.values() for n in CRITERIA_CHOICES[case.criteria] if crit[n]]
    return SearchSpec(eps_tols=tuple(case.eps_tols if eps_tols is None else eps_tols), u_err_tol=case.u_err_tol,
                      reference=case.reference, grid=tuple(grid), c0x=c0x, rel_tol=case.rel_tol,
                      goal=case.find, extra=tuple(search.distinct(extra)), metric=case.metric)


def lattice_floor(case: TuneCase) -> Optional[float]:
    """The compaction of the undisturbed lattice's own motion, against the case's reference:
    the kinematic max of eps_rho over T (what ``c0tool solve`` prints as eps_kinematic)
    of the layers the paper's criterion uses, or None where it is no reference for the engine
    (a jittered start; the ``wcsph`` scheme, whose density is not a summation).

    It bounds the paper's lattice, not the engine: a running simulation's particles relax from
    the lattice. wendland-c2 with mass rho0 (2.955 %) stayed close to it in every committed
    run, but monaghan at h/d = 1.3, N = 10, Re = 100 (0.588 %) measured 0.293 % at 14.1 U, so a
    tolerance below it is searched, not refused (tests/test_floor.py reads the committed runs).
    """
    if not lattice_bounds(case.scheme, case.jitter, case.metric):
        return None
    from ..core.compaction import layer_stats
    from ..core.kernels import get_kernel
    from ..core.solve import layers_to_solve
    from .geometry import lattice_density

    K = get_kernel(case.kernel)
    layers, _ = layers_to_solve(K, case.k, case.N)
    eps = max(layer_stats(K, n, case.N, case.k).eps_max for n in layers)
    if case.mass == "lattice" or case.reference == "rest":  # against the rest lattice's own density
        eps = (1.0 + eps) / lattice_density(case.kernel, case.k) - 1.0
    return float(eps)


def brackets(results: Sequence[RunResult], case: TuneCase) -> list[tuple[float, float]]:
    """Neighbouring runs (in c0) that differ in pass/fail for some tolerance and are
    more than ``rel_tol`` apart: the brackets a full map would still refine."""
    runs = sorted(results, key=lambda r: r.c0)
    out = []
    for a, b in zip(runs, runs[1:]):
        if b.c0 <= a.c0 * (1.0 + case.rel_tol):
            continue
        if any(case.passes(a, e) != case.passes(b, e) for e in case.eps_tols):
            out.append((a.c0, b.c0))
    return out


def feasible_ranges(results: Sequence[RunResult], ok: Callable[[RunResult], bool]) -> list[list[float]]:
    """Maximal blocks of neighbouring passing runs, as [lowest, highest] c0/U of each."""
    out: list[list[float]] = []
    prev_ok = False
    for r in sorted(results, key=lambda r: r.c0):
        good = ok(r)
        if good and prev_ok:
            out[-1][1] = r.c0 / U
        elif good:
            out.append([r.c0 / U, r.c0 / U])
        prev_ok = good
    return out


def steps_vs_10U(case: TuneCase, r: RunResult) -> float:
    """Steps per unit time of run ``r`` against those of c0 = 10 U in this scene (the real rule)."""
    nu, _ = case.viscosity
    ten = time_step(rule_10U(U, RULE_OF_THUMB_EPS), U, case.h, nu).steps_per_time()
    return steps_per_time(case, r) / ten


def recommendation_json(case: TuneCase, r: Optional[RunResult]) -> Optional[dict]:
    """The answer as ``solve`` states it (issue 17's contract): the cheapest feasible c0 of
    the headline tolerance, measured in this scene, with its Mach number U/c0, compaction,
    velocity error and steps per unit time against 10 U; None where no c0 met it."""
    if r is None:
        return None
    return {"c0_over_U": r.c0 / U, "source": "this scene, measured",
            "mach": U / r.c0, "eps_max": _num(r.eps_max), "u_err_l2": _num(r.u_err_l2),
            "steps_vs_10U": steps_vs_10U(case, r)}


def steps_per_time(case: TuneCase, r: RunResult) -> float:
    """Steps per unit simulated time, 1/dt with the real rule (:func:`c0tool.core.timestep.time_step`):
    the user's cost, without the settling phase and without the engine's shortening of dt
    to end on a whole step (which differs from run to run by parts in 10^4 and would break
    the ties of the viscous limit)."""
    nu, _ = case.viscosity
    return time_step(r.c0, U, case.h, nu).steps_per_time()


# ------------------------------------------------------------------------------ engines
def default_engine() -> Callable:
    """The PySPH engine's entry point, :func:`c0tool.engine.pysph_run.run`."""
    from .pysph_run import run

    return run


def available_memory() -> Optional[float]:
    """Bytes of memory this machine has free (MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _bytes(x: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if x >= scale:
            return f"{x / scale:.3g} {unit}"
    return f"{x:.0f} B"


def check_engine(engine: Callable, case: TuneCase, jobs: int = 1, scheduler: Optional[str] = None) -> None:
    """Refuse, before any work, a case the engine cannot run here: with the engine's
    ``memory_estimate`` (the PySPH engine has one), a run whose memory, times the local
    jobs that run at once, exceeds what this machine has free."""
    estimate = getattr(engine, "memory_estimate", None)
    if estimate is None or scheduler:
        return
    need = float(estimate(case.params(1.0))) * max(1, jobs)
    have = available_memory()
    if have is not None and need > have:
        per = f" ({jobs} runs at once)" if jobs > 1 else ""
        raise _refuse("layers", f"{case.N}: a run needs about {_bytes(need / max(1, jobs))} of memory{per} "
                                f"(its density checks sum every particle pair), more than the {_bytes(have)} "
                                f"this machine has free")


def engine_kernels() -> tuple:
    """The kernels the PySPH engine maps to PySPH classes."""
    from .kernelmap import KERNELS

    return tuple(KERNELS)


def pysph_available() -> bool:
    """True if PySPH can be imported (without importing it when it cannot)."""
    from .pysph_run import pysph_available as available

    return available()


def engine_from_env() -> Optional[Callable]:
    """The engine that ``C0TOOL_TUNE_ENGINE`` selects (``fake``, ``replay:DIR`` or
    ``module:callable``), or None."""
    spec = os.environ.get(ENGINE_ENV, "").strip()
    if not spec:
        return None
    if spec == "fake":
        from .fake import run as fake_run

        return fake_run
    if spec.startswith("replay:"):
        from .replay import ReplayEngine

        return ReplayEngine(spec[len("replay:"):])
    module, _, attr = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), attr or "run")
    except (ImportError, AttributeError) as exc:
        raise InputError(f"{ENGINE_ENV}={spec}: cannot load the engine ({exc})") from None


# ------------------------------------------------------------------------------ results file
def _strip(res: RunResult) -> RunResult:
    """The run as stored: without a particle state (large, and not needed to resume)."""
    if "state" not in res.details:
        return res
    return dataclasses.replace(res, details={k: v for k, v in res.details.items() if k != "state"})


def session_wall_time(sessions: Sequence[dict], runs_wall: float) -> float:
    """What the whole search cost in wall time, over every session that worked on a file.

    A session records its wall time, its jobs and the summed wall time of its new runs;
    it counts max(wall, runs' wall / jobs), so that no total is below what its runs took
    spread over the jobs that ran them. Sessions from before that was recorded (one may
    have no wall time at all) count together as max(their wall times, the remaining
    runs' wall / the largest jobs seen).
    """
    new = [s for s in sessions if isinstance(s.get("runs_wall_time_s"), (int, float))]
    old = [s for s in sessions if s not in new]
    jobs = max([int(s.get("jobs") or 1) for s in sessions] + [1])
    rest = max(0.0, runs_wall - sum(s["runs_wall_time_s"] for s in new))
    old_wall = sum(s["wall_time_s"] for s in old if isinstance(s.get("wall_time_s"), (int, float)))
    total = max(old_wall, rest / jobs) if (old or rest > 0) else 0.0
    for s in new:
        total += max(float(s.get("wall_time_s") or 0.0), s["runs_wall_time_s"] / max(1, int(s.get("jobs") or 1)))
    return total


class ResultsFile:
    """One case's results file: every finished run, rewritten atomically after each one.

    Layout (``format`` ``c0tool-tune/1``): ``case`` (all parameters), ``command``,
    ``versions``, ``runs`` (one :meth:`RunResult.to_dict` per run, with its ``key``:
    :meth:`RunParams.key`, followed by ``+<key of the source run>`` for a run started
    from another run's state), ``sessions`` (one per tune that worked on the file: its
    wall time, jobs, new runs and their wall time, and whether a signal ended it),
    ``runs_wall_time_s`` and, once a search is complete, ``summary`` (the ``--json``
    document). With ``--warm-start`` the final particle states sit beside it in
    ``<stem>.states/<key>.npz``, so that a resumed tune starts its runs as the first did.
    """

    def __init__(self, path, case: TuneCase, command: str):
        self.path = Path(path)
        self.case, self.command = case, command
        self.runs: dict[str, RunResult] = {}
        self.summary: Optional[dict] = None
        self.sessions: list[dict] = []
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        try:
            doc = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{self.path}: not a readable tune results file ({exc})") from None
        if not isinstance(doc, dict) or doc.get("format") != RESULTS_FORMAT:
            raise InputError(f"{self.path}: not a c0tool tune results file (format {RESULTS_FORMAT!r})")
        for rec in doc.get("runs", []):
            res = RunResult.from_dict(rec)
            self.runs[rec.get("key") or res.params.key()] = res
        self.sessions = list(doc.get("sessions", []))
        if not self.sessions and isinstance(doc.get("summary"), dict):  # a file from before sessions
            self.sessions = [{"wall_time_s": doc["summary"].get("tune_wall_time_s"), "new_runs": None,
                              "note": "from the summary of a file written before sessions were kept"}]

    def get(self, key: str) -> Optional[RunResult]:
        return self.runs.get(key)

    def add(self, key: str, res: RunResult) -> None:
        self.runs[key] = _strip(res)
        self.write()

    @property
    def runs_wall_time_s(self) -> float:
        return sum(r.wall_time_s for r in self.runs.values() if math.isfinite(r.wall_time_s))

    @property
    def states_dir(self) -> Path:
        """Final particle states of the runs (``--warm-start``), one ``<key>.npz`` each."""
        return self.path.with_name(self.path.stem + ".states")

    def save_state(self, key: str, state: dict) -> None:
        import io

        flat = {f"{part}/{name}": np.asarray(v) for part, arrays in state.items() for name, v in arrays.items()}
        buf = io.BytesIO()
        np.savez_compressed(buf, **flat)
        atomic_write_bytes(self.states_dir / f"{key}.npz", buf.getvalue(), make_parents=True)

    def load_state(self, key: str) -> Optional[dict]:
        path = self.states_dir / f"{key}.npz"
        if not path.exists():
            return None
        state: dict = {}
        with np.load(path) as data:
            for name in data.files:
                part, _, prop = name.partition("/")
                state.setdefault(part, {})[prop] = data[name]
        return state

    def write(self) -> None:
        doc = {"format": RESULTS_FORMAT, "command": self.command, "versions": versions(),
               "case": self.case.to_dict(),
               "runs": [{"key": k, **r.to_dict()} for k, r in
                        sorted(self.runs.items(), key=lambda kv: (kv[1].c0, kv[0]))]}
        if self.sessions:
            doc["sessions"] = self.sessions
        doc["runs_wall_time_s"] = self.runs_wall_time_s
        if self.summary is not None:
            doc["summary"] = self.summary
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
        with deferred_signals():  # a SIGTERM now waits until the file is whole
            atomic_write_text(self.path, text, make_parents=True)


# ------------------------------------------------------------------------------ the verdicts
@dataclass(frozen=True)
class Criterion:
    """One criterion's c0 for one tolerance and, where it was run, its run and standing."""

    name: str
    c0: Optional[float]
    run: Optional[RunResult]
    feasible: Optional[bool]  # None: not run
    steps_vs_cheapest: Optional[float]


@dataclass(frozen=True)
class ToleranceVerdict:
    """What the runs say for one compaction tolerance: the verdict type of the engine layer."""

    eps_tol: float
    feasible: tuple  # one bool per run, in the order of TuneResult.runs
    ranges: list
    cheapest: Optional[RunResult]
    same_cost: tuple  # c0 of the passing runs that cost as much as the cheapest
    closest: Optional[RunResult]  # the run nearest to passing (always set if any run is stable)
    criteria: dict  # name -> Criterion
    below_floor: bool = False  # at or below the lattice's own compaction: the paper's lattice cannot meet it


def _verdict(case: TuneCase, runs: tuple, eps_tol: float, crit_c0: dict, measured: Iterable[str],
             floor: Optional[float]) -> ToleranceVerdict:
    ok = tuple(case.passes(r, eps_tol) for r in runs)
    passing = [r for r, good in zip(runs, ok) if good]
    margin = lambda r: search.margin(r, eps_tol, case.u_err_tol, case.reference, case.metric)  # noqa: E731
    cheapest, same = None, ()
    if passing:
        best = min(steps_per_time(case, r) for r in passing)
        tied = [r for r in passing if steps_per_time(case, r) <= best * (1.0 + SAME_COST)]
        cheapest = min(tied, key=lambda r: (margin(r), r.u_err_l2 if math.isfinite(r.u_err_l2) else math.inf, r.c0))
        same = tuple(r.c0 for r in tied)
    stable = [r for r in runs if math.isfinite(margin(r))]
    closest = min(stable, key=lambda r: (margin(r), steps_per_time(case, r))) if stable else None
    by_c0 = {r.c0: r for r in runs}
    crits = {}
    for name in CRITERIA:
        c0 = crit_c0[name]
        # a criterion not asked for still has its verdict where a run sits at its c0 (Morris
        # 1997 is 10 U at Re = 10): what the engine measured there, and nothing where it did not
        run = by_c0.get(c0) if c0 is not None else None
        feas = None if run is None else bool(case.passes(run, eps_tol))
        ratio = None
        if run is not None and cheapest is not None:
            ratio = steps_per_time(case, run) / steps_per_time(case, cheapest)
        crits[name] = Criterion(name, c0, run, feas, ratio)
    return ToleranceVerdict(eps_tol, ok, feasible_ranges(runs, lambda r: case.passes(r, eps_tol)),
                            cheapest, same, closest, crits, below_lattice_floor(eps_tol, floor))


@dataclass(frozen=True)
class TuneResult:
    """A tune's runs, its verdicts and what the search cost."""

    case: TuneCase
    runs: tuple  # RunResult, sorted by c0: every run the answer rests on
    verdicts: tuple  # ToleranceVerdict, one per case.eps_tols
    runs_new: int  # runs made by this session (also those made ahead of need and not used)
    rounds: int
    tune_wall_time_s: float
    command: str
    versions: dict
    results_path: Optional[str] = None
    runs_reused: int = 0
    steps_simulated: int = 0
    time_to_answer_s: Optional[float] = None
    lattice_floor: Optional[float] = None
    criteria_run: tuple = ()
    complete: bool = True  # False: the answer only (the criteria still to run)

    @property
    def headline(self) -> ToleranceVerdict:
        return self.verdicts[0]

    def to_json(self) -> dict:
        """The ``--json`` document (the contract other tools read; see the README)."""
        case = self.case
        nu, p = case.viscosity
        head = self.headline
        settle_run = head.cheapest or head.closest
        cols = ({r.details.get("ncols") for r in self.runs} - {None}) if case.ncols is None else {case.ncols}
        return {
            "kernel": case.kernel, "scheme": case.scheme, "layers": case.N,
            "re": case.re if case.re is not None else reynolds(nu, case.N, U=U), "nu": nu, "p": p,
            "alpha": case.alpha, "k": case.k, "eps_tol": head.eps_tol, "u_err_tol": case.u_err_tol,
            "runs": [_run_json(r, ok) for r, ok in zip(self.runs, head.feasible)],
            "feasible_ranges": head.ranges,
            "cheapest": _cheapest_json(head.cheapest),
            "recommendation": recommendation_json(case, head.cheapest),
            "criteria": _criteria_json(head.criteria),
            "window_periods": case.window_periods,
            "width_columns": min(cols) if len(cols) == 1 else (sorted(cols) or None),
            "t_settle": _num(settle_run.t_settle) if settle_run else None,
            "runs_used": len(self.runs),
            "tune_wall_time_s": self.tune_wall_time_s,
            "command": self.command,
            "versions": self.versions,
            "by_tolerance": [_verdict_json(v) for v in self.verdicts],
            "find": case.find, "metric": case.metric, "c0x": case.c0x, "lattice_floor": self.lattice_floor,
            "criteria_run": list(self.criteria_run), "time_to_answer_s": self.time_to_answer_s,
            "runs_made": self.runs_new, "runs_reused": self.runs_reused,
            "steps_simulated": self.steps_simulated, "complete": self.complete,
        }


def _run_json(r: RunResult, feasible: bool) -> dict:
    return {"c0": r.c0, "c0_over_U": r.c0 / U, "eps_max": _num(r.eps_max), "eps_p99": _num(r.eps_p99),
            "compaction_mean": _num(r.compaction_mean), "u_err_l2": _num(r.u_err_l2),
            "flow_rate_ratio": _num(r.flow_rate_ratio), "steps": int(r.steps), "dt": _num(r.dt),
            "dt_limit": r.dt_limit, "stable": bool(r.stable and not r.truncated),
            "feasible": bool(feasible), "wall_time_s": _num(r.wall_time_s),
            "stopped_early": r.stopped_early,
            "interpolated": bool((r.details.get("replay") or {}).get("interpolated", False))}


def _cheapest_json(r: Optional[RunResult]):
    if r is None:
        return None
    return {"c0": r.c0, "c0_over_U": r.c0 / U, "steps": int(r.steps), "eps_max": _num(r.eps_max),
            "u_err_l2": _num(r.u_err_l2)}


def _criteria_json(crit: dict) -> dict:
    return {name: {"c0_over_U": None if v.c0 is None else v.c0 / U, "feasible": v.feasible,
                   "steps_vs_cheapest": v.steps_vs_cheapest, "measured": v.run is not None}
            for name, v in crit.items()}


def _verdict_json(v: ToleranceVerdict) -> dict:
    return {"eps_tol": v.eps_tol, "feasible": list(v.feasible), "feasible_ranges": v.ranges,
            "cheapest": _cheapest_json(v.cheapest),
            "same_cost_c0_over_U": [c / U for c in v.same_cost],
            "closest": _cheapest_json(v.closest),
            "criteria": _criteria_json(v.criteria),
            "below_lattice_floor": v.below_floor}


# ------------------------------------------------------------------------------ the search
Progress = Optional[Callable[[int, int, str], None]]


def tune(case: TuneCase, *, engine: Optional[Callable] = None, jobs: int = 1,
         scheduler: Optional[str] = None, out_dir=None, build_dir=None, command: str = "",
         warm_start: bool = False, progress: Progress = None,
         on_answer: Optional[Callable[[TuneResult], None]] = None, runner=None) -> TuneResult:
    """Search c0 for ``case.find``, run the criteria, and return the verdicts.

    Parameters
    ----------
    case : TuneCase
        The scene, its tolerances and the goal (validated here).
    engine : callable, optional
        ``engine(params, *, build_dir=None, initial_state=None, return_state=False)
        -> RunResult`` (``(RunResult, state)`` with ``return_state``); default
        :func:`engine_from_env` or else the PySPH engine (:func:`default_engine`).
        Optional attributes: ``prepare(params, build_dir)`` compiles once before the
        workers start, ``memory_estimate(params)`` lets :func:`check_engine` refuse a
        scene too large for the machine, ``preload()`` runs in each worker at start.
    jobs : int
        Local worker processes (1: every run in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler that runs them instead.
    out_dir : path, optional
        Folder of the results file ``<case.name()>.json`` (created; a file already there
        is resumed). None: no file, nothing resumed.
    build_dir : path, optional
        PySPH build folder shared by the runs (default: a temporary one, removed on
        every exit, a signal included).
    command : str
        The command line, stored with the results.
    warm_start : bool
        Start each refinement run from the final state of the nearest c0 run the
        refinement started from (the scan starts every run on the lattice and (7)).
    progress : callable, optional
        ``progress(done, planned, text)`` after each finished run and each new plan.
    on_answer : callable, optional
        Called once with the answer (a :class:`TuneResult` with ``complete`` False) as
        soon as the search is complete, before the criteria runs that remain.
    runner : optional
        A runner to use instead of :class:`c0tool.engine.runner.Runner` (a context
        manager with ``capacity``, ``busy``, ``free``, ``start``, ``wait`` and
        ``prepare``; and ``clock()`` for a simulated one).

    Returns
    -------
    TuneResult
        Every run the answer rests on (sorted by c0) and one verdict per tolerance.

    Raises
    ------
    InputError
        A bad case (naming the quantity), a scene too large for the
        machine, or tolerances all at or below the lattice's own compaction.
    Interrupted
        SIGTERM or SIGINT: the finished runs are kept, the session recorded.
    """
    session = _Session(case, engine, jobs, scheduler, out_dir, command, warm_start, progress, on_answer, runner)
    return session.run(build_dir)


class _Session:
    """One call of :func:`tune`: the search replayed after each finished run, the runs
    started as workers free up, the accounting of what this call made."""

    def __init__(self, case, engine, jobs, scheduler, out_dir, command, warm_start, progress, on_answer, runner):
        case.validate()
        if not (isinstance(jobs, int) and jobs >= 1):
            raise _refuse("jobs", f"must be a positive integer, got {jobs}")
        self.case, self.jobs, self.scheduler, self.command = case, jobs, scheduler, command
        self.engine = engine or engine_from_env() or default_engine()
        check_engine(self.engine, case, jobs, scheduler)
        self.floor = lattice_floor(case)
        self.crit = {e: criteria_c0(case, e) for e in case.eps_tols}
        # the c0 of the criteria this tune runs (at every tolerance), each once
        self.crit_c0 = search.distinct(c[n] for c in self.crit.values() for n in CRITERIA_CHOICES[case.criteria] if c[n])
        self.spec = search_spec(case, self.crit)
        self.store = ResultsFile(Path(out_dir) / f"{case.name()}.json", case, command) if out_dir is not None else None
        self.warm_start, self.on_answer, self.runner = warm_start, on_answer, runner
        self.progress = progress or (lambda done, planned, text: None)
        self.known: dict[str, RunResult] = {}  # this session's finished runs, by key
        self.key_of: dict[float, str] = {}  # c0 -> key of the run the search used there
        self.states: dict[str, dict] = {}
        self.priors = self._priors()
        self.clock = time.perf_counter
        self.t0 = self.clock()
        self.answer_time: Optional[float] = None
        self.new_runs: list[RunResult] = []

    # -- what is known
    def _priors(self) -> list[float]:
        """c0 of the runs an earlier session left for this very case (usable ones only)."""
        if self.store is None:
            return []
        return [r.c0 for key, r in self.store.runs.items()
                if key == self.case.params(r.c0).key() and self._usable(r)]

    def _usable(self, r: RunResult) -> bool:
        c = self.case
        return r.stopped_early is None or r.fails_for_sure(c.eps_tols, c.u_err_tol, reference=c.reference,
                                                            metric=c.metric)

    def _job(self, req: Request, kind: str) -> Job:
        # a point of the search that is also a criterion's c0 is run in full, as the criterion
        # is: stopped early for the search, or run in full first by a spare worker for the
        # criterion, the search read it two ways (it bisects beside a stopped run and
        # interpolates beside a full one), so with several workers the crossing it located moved
        # within rel_tol with the order runs finished (a failing one stopped early cost fewer steps)
        stop = kind == "search" and self.case.find != "map" and not self._criterion_point(req.c0)
        params = self.case.params(req.c0, stop=stop)
        cost = float(physics(params).n_steps)  # the steps it will take: the longest start first
        src = self.key_of.get(req.warm_from) if (self.warm_start and req.warm_from is not None) else None
        state = self._state_of(src) if src else None
        if state is not None:
            return Job(f"{params.key()}+{src}", params, state, src, True, kind, cost)
        return Job(params.key(), params, keep_state=self.warm_start, kind=kind, cost=cost)

    def _criterion_point(self, c0: float) -> bool:
        """Whether c0 is the c0 of a criterion this tune runs (at any of its tolerances)."""
        return any(math.isclose(c, c0, rel_tol=1e-12) for c in self.crit_c0)

    def _state_of(self, key: str) -> Optional[dict]:
        if key not in self.states and self.store is not None:
            loaded = self.store.load_state(key)
            if loaded is not None:
                self.states[key] = loaded
        return self.states.get(key)

    def _lookup(self, req: Request, kind: str = "search") -> Optional[RunResult]:
        job = self._job(req, kind)
        res = self.known.get(job.key)
        if res is None and self.store is not None:
            res = self.store.get(job.key)
            if res is not None and not self._usable(res):
                res = None
        if res is not None:
            self.key_of.setdefault(req.c0, job.key)
        return res

    def _plan(self):
        """Replay the search; add the criteria; (plan, criteria requests still missing)."""
        oracle = Oracle(self._lookup, self.priors)
        p = search.plan(self.spec, oracle, self.warm_start)
        missing, found = [], {}
        for c0 in self.crit_c0:
            r = self._lookup(Request(c0), "criterion")
            if r is None:
                missing.append(Request(c0))
            else:
                found[c0] = r
        p.criteria = found
        return p, missing

    # -- the loop
    def run(self, build_dir) -> TuneResult:
        try:
            with interruptible(), shared_build(build_dir) as folder:
                runner = self.runner or Runner(self.engine, self.jobs, self.scheduler, folder)
                with runner:
                    self.clock = getattr(runner, "clock", self.clock)
                    self.t0 = self.clock()
                    p = self._loop(runner)
        except Interrupted as exc:
            self._record_session(interrupted=exc)
            exc.runs_kept = len(self.store.runs) if self.store is not None else len(self.known)
            exc.new_runs = len(self.new_runs)
            exc.results_path = str(self.store.path) if self.store is not None else None
            raise
        return self._finish(p)

    def _loop(self, runner):
        prepared = False
        while True:
            p, crit_missing = self._plan()
            if p.done and self.answer_time is None:
                self._answer(p)
            todo = self._todo(p, crit_missing, runner)
            done = len({id(r) for r in (*p.used.values(), *p.criteria.values())})
            self.progress(done, done + len(p.needed) + len(crit_missing),
                          f"{len(self.new_runs)} runs made, {len(runner.busy)} running")
            if p.done and not crit_missing:
                return p
            if not prepared and todo:
                runner.prepare(getattr(self.engine, "prepare", None), todo[0].params)
                prepared = True
            while runner.free > 0 and todo:
                runner.start(todo.pop(0))
            if not runner.busy:
                raise RuntimeError("tune: nothing to run, yet the search is not complete")
            for job, res, state in runner.wait():
                self._finished(job, res, state)

    def _todo(self, p, crit_missing, runner) -> list[Job]:
        """The jobs to start, in order: what the search needs now (longest first), the
        criteria (longest first), then runs ahead of need; none already running."""
        running = {j.key for j in runner.busy}
        seen = set(running)
        out = []
        ahead = [r for r in p.ahead if self._lookup(r) is None]  # not asked for yet: maybe known already
        for reqs, kind in ((p.needed, "search"), (crit_missing, "criterion"), (ahead, "search")):
            jobs = sorted((self._job(r, kind) for r in reqs), key=lambda j: (-j.cost, j.params.c0))
            for j in jobs:
                if j.key not in seen and j.key not in self.known:
                    seen.add(j.key)
                    out.append(j)
        return out

    def _finished(self, job: Job, res: RunResult, final_state) -> None:
        if job.source is not None:
            res = dataclasses.replace(res, details={**res.details, "start": {
                "from_key": job.source, "from_c0": next((c for c, k in self.key_of.items() if k == job.source), None)}})
        self.known[job.key] = res
        self.new_runs.append(res)
        if final_state is not None:
            self.states[job.key] = final_state
            if self.store is not None:
                self.store.save_state(job.key, final_state)
        if self.store is not None:
            self.store.add(job.key, res)

    # -- the answer and the end
    def _result(self, p, complete: bool) -> TuneResult:
        runs = {id(r): r for r in (*p.used.values(), *p.criteria.values())}
        runs = tuple(sorted(runs.values(), key=lambda r: r.c0))
        measured = set(CRITERIA_CHOICES[self.case.criteria])
        verdicts = tuple(_verdict(self.case, runs, e, self.crit[e], measured, self.floor)
                         for e in self.case.eps_tols)
        new = {id(r) for r in self.new_runs}
        wall = self.clock() - self.t0
        if self.store is not None:
            wall = session_wall_time(self.store.sessions + [self._session_entry()], self.store.runs_wall_time_s)
        return TuneResult(case=self.case, runs=runs, verdicts=verdicts, runs_new=len(self.new_runs),
                          rounds=p.rounds, tune_wall_time_s=wall, command=self.command, versions=versions(),
                          results_path=str(self.store.path) if self.store else None,
                          runs_reused=sum(id(r) not in new for r in runs),
                          steps_simulated=int(sum(r.steps for r in self.new_runs)),
                          time_to_answer_s=self.answer_time, lattice_floor=self.floor,
                          criteria_run=CRITERIA_CHOICES[self.case.criteria], complete=complete)

    def _answer(self, p) -> None:
        self.answer_time = self.clock() - self.t0
        result = self._result(p, complete=False)
        if self.store is not None:
            self.store.summary = result.to_json()
            self.store.write()
        if self.on_answer is not None:
            self.on_answer(result)

    def _session_entry(self, interrupted: Optional[Interrupted] = None) -> dict:
        entry = {"wall_time_s": self.clock() - self.t0, "new_runs": len(self.new_runs), "jobs": self.jobs,
                 "runs_wall_time_s": sum(r.wall_time_s for r in self.new_runs if math.isfinite(r.wall_time_s)),
                 "find": self.case.find, "time_to_answer_s": self.answer_time}
        if interrupted is not None:
            entry["interrupted"] = signal_name(interrupted.signum)
        return entry

    def _record_session(self, interrupted: Optional[Interrupted] = None) -> None:
        if self.store is not None:
            self.store.sessions.append(self._session_entry(interrupted))
            self.store.write()

    def _finish(self, p) -> TuneResult:
        result = self._result(p, complete=True)
        self._record_session()
        if self.store is not None:
            result = dataclasses.replace(result, tune_wall_time_s=session_wall_time(
                self.store.sessions, self.store.runs_wall_time_s))
            self.store.summary = result.to_json()
            self.store.write()
        return result


def signal_name(signum: int) -> str:
    """SIGTERM, SIGINT, ... for a signal number."""
    import signal

    return signal.Signals(signum).name
