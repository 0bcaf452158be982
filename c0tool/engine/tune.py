"""The cheapest c0 that meets a tolerance, measured in the engine: scan, then refine every crossing.

For one case (kernel, scheme, N, Re or nu, alpha, k, jitter, mass) and one or more
compaction tolerances, :func:`tune` runs the engine over

1. a log-spaced scan of c0 from below the paper's c0 (eq. 34 for the smallest tolerance)
   to above the largest of the practitioners' rules (``points`` values), together with
   the c0 of each criterion (the paper's, the 10 U rule ``U/sqrt(eps0)`` and Morris,
   Fox & Zhu 1997 with L = B and F = p, for every tolerance): those are runs of the same
   set, so their verdicts are measured, not inferred;
2. rounds of refinement: wherever two neighbouring runs (in c0) differ in pass/fail for
   any tolerance, the geometric mean of the two is run, until every such bracket is
   within ``rel_tol`` (5 %) in c0. The measured compaction is not monotone in c0 (a band
   near 0.2-2 U compresses far more than either end at Re = 100), so the search refines
   every crossing the scan shows instead of bisecting the whole range.

A run passes a tolerance eps_tol when it is stable, not truncated, max(rho/rho_ref - 1)
<= eps_tol (rho_ref = rho0, or the rest lattice's own summation density with
``reference="rest"``) and, if ``u_err_tol`` is given, its velocity error <= u_err_tol.
The feasible set is the union of the c0 intervals whose runs pass; the cheapest feasible
c0 is the passing run with the fewest steps per unit simulated time (1/dt with the real
rule :func:`c0tool.core.timestep.time_step`). When the viscous limit binds, several c0 cost
the same: then the one with the smallest max eps is taken, and the result says so.

Each finished run is written at once (atomically) to the case's results file; a rerun of
the same case reads it back and skips every run it holds (keyed by
:meth:`RunParams.key`), so an interrupted tune loses nothing. Runs go to an engine
callable (``engine(params, *, build_dir=None, initial_state=None, return_state=False)
-> RunResult``), one at a time, in ``jobs`` local processes, or on a Dask distributed
cluster; all three give the same runs, and so the same answer. With ``warm_start``
each refinement run starts from the final state of the nearest c0 run in an earlier
round (the rounds fix which, so this too is the same however the runs are spread); the
states are kept beside the results file, so a resumed tune starts its runs as the first
did. This module prints nothing.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import importlib
import json
import math
import multiprocessing
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence

import numpy as np

from ..core.criteria import CRITERIA, RULE_OF_THUMB_EPS, morris1997, rule_10U
from ..core.errors import InputError
from ..core.jsonable import finite_or_none as _num
from ..core.fileio import atomic_write_bytes, atomic_write_text
from ..core.channel import driving_force_of, half_width, reynolds, viscosity
from ..core.timestep import time_step
from .pysph_run import shared_build
from .results import versions
from .spec import TUNE_FORMAT as RESULTS_FORMAT
from .spec import DEFAULT_WINDOW_PERIODS, MASS_CHOICES, SCHEMES, RunParams, RunResult

__all__ = [
    "REFERENCES", "CRITERIA", "RESULTS_FORMAT", "ENGINE_ENV",
    "TuneCase", "ToleranceVerdict", "TuneResult", "ResultsFile",
    "engine_from_env", "default_engine", "check_engine", "engine_kernels", "pysph_available", "paper_c0", "scan_points", "criteria_c0", "brackets",
    "feasible_ranges", "steps_per_time", "tune", "versions",
]

#: what compaction is measured against: ``rho0`` (the paper's) or ``rest`` (the undisturbed
#: lattice's own summation density, what a user who sets the mass from the initial
#: summation sees)
REFERENCES = ("rho0", "rest")
#: the criteria run beside the scan, in the order of the results
#: the schema tag of a tune results file
#: environment variable that selects the engine: ``fake`` (:mod:`c0tool.engine.fake`) or
#: ``module:callable``; unset: the PySPH engine
ENGINE_ENV = "C0TOOL_TUNE_ENGINE"
#: the velocity scale of the engine's units (d = U = rho0 = 1)
U = 1.0
#: runs whose cost per unit time differs by less than this (relative) cost the same
#: (the viscous limit h^2/(8 nu) does not depend on c0)
SAME_COST = 1e-9
#: c0 values closer than this (relative) are one run
SAME_C0 = 1e-9
#: refinement rounds at most (each halves every open bracket in log c0)
MAX_ROUNDS = 40


# ------------------------------------------------------------------------------ the case
@dataclass(frozen=True)
class TuneCase:
    """One scene and its tolerances: what ``c0tool tune`` is asked (units d = U = rho0 = 1).

    ``eps_tols`` are the compaction tolerances (one scan serves all; the first is the
    headline one), ``u_err_tol`` the optional tolerance on the relative L2 velocity
    error. ``re`` or ``nu`` sets the viscosity (nu = U B / re, B = N sqrt(3)/2 d), the
    driving force is p = 2 nu U / B^2 (9). ``points`` log-spaced values of c0 between
    ``c0_min`` and ``c0_max`` (default: half the paper's c0 and 1.25 x the largest
    criterion); brackets are refined until hi/lo <= 1 + ``rel_tol``.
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
    rel_tol: float = 0.05
    c0_min: Optional[float] = None
    c0_max: Optional[float] = None
    window_periods: float = DEFAULT_WINDOW_PERIODS  # the engine's measured rule (docs/engine-convergence.md)
    ncols: Optional[int] = None
    t_settle: Optional[float] = None
    max_steps: Optional[int] = None

    def __post_init__(self):
        object.__setattr__(self, "eps_tols", tuple(float(e) for e in self.eps_tols))
        if self.nu is not None:
            object.__setattr__(self, "re", None)

    # -- checks, each naming the option of ``c0tool tune``
    def validate(self) -> "TuneCase":
        """Raise :class:`InputError` naming the option if a parameter is out of range."""
        def positive(value, option):
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"{option} must be a positive finite number, got {value}")

        if not self.eps_tols:
            raise InputError("--eps: give at least one tolerance")
        for e in self.eps_tols:
            if not (math.isfinite(e) and 0 < e < 1):
                raise InputError(f"--eps must be a number in (0, 1), got {e:g}")
        if len(set(self.eps_tols)) != len(self.eps_tols):
            raise InputError("--eps: a tolerance is given twice")
        positive(self.u_err_tol, "--u-err")
        if self.scheme not in SCHEMES:
            raise InputError(f"--scheme must be one of {', '.join(SCHEMES)}, got {self.scheme!r}")
        if self.mass not in MASS_CHOICES:
            raise InputError(f"--mass must be one of {', '.join(MASS_CHOICES)}, got {self.mass!r}")
        if self.reference not in REFERENCES:
            raise InputError(f"--reference must be one of {', '.join(REFERENCES)}, got {self.reference!r}")
        if not (isinstance(self.N, int) and self.N >= 2):
            raise InputError(f"--layers must be an integer >= 2, got {self.N}")
        if self.re is None and self.nu is None:
            raise InputError("give --re or --nu")
        positive(self.re, "--re")
        positive(self.nu, "--nu")
        if not (math.isfinite(self.alpha) and self.alpha >= 0):
            raise InputError(f"--alpha must be a finite number >= 0, got {self.alpha}")
        positive(self.k, "--k")
        if not (math.isfinite(self.jitter) and 0 <= self.jitter < 0.5):
            raise InputError(f"--jitter must be in [0, 0.5) (a fraction of d), got {self.jitter}")
        if not (isinstance(self.points, int) and self.points >= 3):
            raise InputError(f"--points must be an integer >= 3, got {self.points}")
        if not (math.isfinite(self.rel_tol) and 0 < self.rel_tol < 1):
            raise InputError(f"--bracket must be in (0, 1), got {self.rel_tol}")
        positive(self.c0_min, "--c0-min")
        positive(self.c0_max, "--c0-max")
        if self.c0_min is not None and self.c0_max is not None and not self.c0_min < self.c0_max:
            raise InputError(f"--c0-min ({self.c0_min:g}) must be below --c0-max ({self.c0_max:g})")
        positive(self.window_periods, "--window")
        positive(self.t_settle, "--t-settle")
        if self.ncols is not None and not (isinstance(self.ncols, int) and self.ncols >= 1):
            raise InputError(f"--columns must be a positive integer, got {self.ncols}")
        if self.max_steps is not None and not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise InputError(f"--max-steps must be a positive integer, got {self.max_steps}")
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

    def params(self, c0: float) -> RunParams:
        """The engine run of this case at sound speed c0."""
        return RunParams(kernel=self.kernel, c0=float(c0), scheme=self.scheme, N=self.N,
                         re=self.re, nu=self.nu, alpha=self.alpha, k=self.k, ncols=self.ncols,
                         jitter=self.jitter, seed=self.seed, mass=self.mass, t_settle=self.t_settle,
                         window_periods=self.window_periods, max_steps=self.max_steps)

    def name(self) -> str:
        """The results file's stem: every parameter that changes the runs.

        >>> TuneCase("monaghan", re=10.0).name()
        'monaghan_summation_N16_re10_a0.1_k1_j0_mrho0'
        """
        visc = f"re{self.re:g}" if self.nu is None else f"nu{self.nu:g}"
        parts = [self.kernel, self.scheme, f"N{self.N}", visc, f"a{self.alpha:g}", f"k{self.k:g}",
                 f"j{self.jitter:g}" + (f"s{self.seed}" if self.jitter and self.seed else ""),
                 f"m{self.mass}"]
        if self.window_periods != DEFAULT_WINDOW_PERIODS:
            parts.append(f"w{self.window_periods:g}")
        if self.ncols is not None:
            parts.append(f"c{self.ncols}")
        if self.t_settle is not None:
            parts.append(f"ts{self.t_settle:g}")
        if self.max_steps is not None:
            parts.append(f"max{self.max_steps}")
        return "_".join(parts)

    def passes(self, res: RunResult, eps_tol: float) -> bool:
        return res.passes(eps_tol, self.u_err_tol, reference=self.reference)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["eps_tols"] = list(self.eps_tols)
        return d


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
    """The first round: ``points`` log-spaced c0 and every criterion's c0, sorted, distinct.

    ``criteria`` maps each tolerance to :func:`criteria_c0`. The range runs from half the
    smallest paper's c0 (or 0.02 U if the paper gives none) to 1.25 x the largest
    criterion (at least 10 U), unless ``c0_min``/``c0_max`` are given.
    """
    named = [c for crit in criteria.values() for c in crit.values() if c]
    papers = [crit["paper"] for crit in criteria.values() if crit["paper"]]
    lo = case.c0_min if case.c0_min is not None else 0.5 * min(papers, default=0.04)
    hi = case.c0_max if case.c0_max is not None else 1.25 * max(named + [rule_10U(U, RULE_OF_THUMB_EPS)])
    if not lo < hi:
        raise InputError(f"--c0-min ({lo:g}) must be below --c0-max ({hi:g})")
    return _distinct(list(np.geomspace(lo, hi, case.points)) + named)


def _distinct(values: Iterable[float]) -> list[float]:
    out: list[float] = []
    for v in sorted(float(x) for x in values):
        if not out or v > out[-1] * (1.0 + SAME_C0):
            out.append(v)
    return out


def brackets(results: Sequence[RunResult], case: TuneCase) -> list[tuple[float, float]]:
    """Neighbouring runs (in c0) that differ in pass/fail for some tolerance and are
    more than ``rel_tol`` apart: the brackets still to refine."""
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


# ------------------------------------------------------------------------------ engines
def default_engine() -> Callable:
    """The PySPH engine's entry point, :func:`c0tool.engine.pysph_run.run`."""
    from .pysph_run import run

    return run


def check_engine(engine: Callable, case: "TuneCase", warm_start: bool = False) -> None:
    """Refuse, before any work, what the engine cannot run (the PySPH engine runs every case
    a :class:`TuneCase` accepts; the hook stays for engines with narrower limits)."""


def engine_kernels() -> tuple:
    """The kernels the PySPH engine maps to PySPH classes."""
    from .kernelmap import KERNELS

    return tuple(KERNELS)


def pysph_available() -> bool:
    """True if PySPH can be imported (without importing it when it cannot)."""
    from .pysph_run import pysph_available as available

    return available()


def paper_c0(case: "TuneCase", eps_tol: float) -> Optional[float]:
    """The paper's c0 (34) for the engine's problem (Morris Laplacian), or None if (34) has none."""
    from .verify import paper_c0 as _verify_paper_c0

    nu, _ = case.viscosity
    try:
        sol = _verify_paper_c0(case.kernel, case.N, nu=nu, k=case.k, alpha=case.alpha, eps0=eps_tol)
    except ValueError:  # no solution of (34) for this input: the criterion gives no c0
        return None
    return sol.c0


def engine_from_env() -> Optional[Callable]:
    """The engine that ``C0TOOL_TUNE_ENGINE`` selects (``fake`` or ``module:callable``), or None."""
    spec = os.environ.get(ENGINE_ENV, "").strip()
    if not spec:
        return None
    if spec == "fake":
        from .fake import run as fake_run

        return fake_run
    module, _, attr = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), attr or "run")
    except (ImportError, AttributeError) as exc:
        raise InputError(f"{ENGINE_ENV}={spec}: cannot load the engine ({exc})") from None


@dataclass(frozen=True)
class _Job:
    """One run to do: its identity in the results file, its parameters and its start.

    ``state`` None starts on the lattice and the exact profile (7); otherwise the run
    starts from that particle state (the final state of run ``source``). ``keep_state``
    asks the engine for the run's own final state.
    """

    key: str
    params: RunParams
    state: Optional[dict] = field(default=None, repr=False)
    source: Optional[str] = None
    keep_state: bool = False


def _call(engine, job: _Job, build_dir) -> tuple:
    """One run (module level, so that a process pool or a Dask worker can receive it):
    (job, result, final state or None)."""
    kw = {"build_dir": build_dir}
    if job.state is not None:
        kw["initial_state"] = job.state
    if job.keep_state:
        res, state = engine(job.params, return_state=True, **kw)
        return job, res, state
    return job, engine(job.params, **kw), None


def _call_on_worker(engine, job: _Job) -> tuple:
    """One run on a Dask worker: the build folder is the worker machine's own, shared by
    its runs (PySPH's compiler locks it while it builds)."""
    folder = os.path.join(tempfile.gettempdir(), f"c0tool-tune-build-{os.getuid()}")
    return _call(engine, job, folder)


class _Runner:
    """Runs a batch of jobs: serially, in a process pool, or on a Dask cluster.

    The first run of a tune is run alone, so that PySPH compiles the case's code once
    into the shared build folder before several processes read it.
    """

    def __init__(self, engine, jobs: int, scheduler: Optional[str], build_dir: str):
        self.engine, self.jobs, self.scheduler, self.build_dir = engine, jobs, scheduler, build_dir
        self._pool = None
        self._client = None
        self._compiled = False

    def __enter__(self):
        if self.scheduler:
            try:
                from distributed import Client
            except ImportError:
                raise InputError("--scheduler needs the optional extra: pip install '.[dask]'") from None
            try:
                self._client = Client(self.scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"--scheduler {self.scheduler}: cannot connect ({exc})") from None
        elif self.jobs > 1:
            self._pool = cf.ProcessPoolExecutor(max_workers=self.jobs,
                                                mp_context=multiprocessing.get_context("spawn"))
        return self

    def __exit__(self, *exc):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        if self._client is not None:
            self._client.close()
        return False

    def _one(self, job: _Job) -> tuple:
        if self._client is not None:
            return self._client.submit(_call_on_worker, self.engine, job, pure=False).result()
        return _call(self.engine, job, self.build_dir)

    def run(self, batch: list, done: Callable[..., None]) -> None:
        """Run every job of ``batch``; ``done(job, result, state)`` as each one finishes."""
        batch = list(batch)
        if batch and not self._compiled:
            done(*self._one(batch.pop(0)))
            self._compiled = True
        if self._client is not None:
            from distributed import as_completed

            futures = [self._client.submit(_call_on_worker, self.engine, j, pure=False) for j in batch]
            for fut in as_completed(futures):
                done(*fut.result())
        elif self._pool is not None:
            futures = [self._pool.submit(_call, self.engine, j, self.build_dir) for j in batch]
            try:
                for fut in cf.as_completed(futures):
                    done(*fut.result())
            finally:  # on an error or an interrupt, start no further run
                for fut in futures:
                    fut.cancel()
        else:
            for j in batch:
                done(*self._one(j))


# ------------------------------------------------------------------------------ results file
def _strip(res: RunResult) -> RunResult:
    """The run as stored: without a particle state (large, and not needed to resume)."""
    if "state" not in res.details:
        return res
    return dataclasses.replace(res, details={k: v for k, v in res.details.items() if k != "state"})


class ResultsFile:
    """One case's results file: every finished run, rewritten atomically after each one.

    Layout (``format`` ``c0tool-tune/1``): ``case`` (all parameters), ``command``,
    ``versions``, ``runs`` (one :meth:`RunResult.to_dict` per run, with its ``key``:
    :meth:`RunParams.key`, followed by ``+<key of the source run>`` for a run started
    from another run's state) and, once a tune has finished, ``summary`` (the ``--json``
    document). With ``--warm-start`` the final particle states sit beside it in
    ``<stem>.states/<key>.npz``, so that a resumed tune starts its runs as the first did.
    """

    def __init__(self, path, case: TuneCase, command: str):
        self.path = Path(path)
        self.case, self.command = case, command
        self.runs: dict[str, RunResult] = {}
        self.summary: Optional[dict] = None
        #: one entry per tune that worked on this file (wall time, new runs): a resumed tune's
        #: cost is the sum of its sessions, not the last one's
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
        doc["runs_wall_time_s"] = sum(r.wall_time_s for r in self.runs.values() if math.isfinite(r.wall_time_s))
        if self.summary is not None:
            doc["summary"] = self.summary
        atomic_write_text(self.path, json.dumps(doc, indent=1, allow_nan=False) + "\n", make_parents=True)


# ------------------------------------------------------------------------------ the verdicts
@dataclass(frozen=True)
class CriterionVerdict:
    name: str
    c0: Optional[float]
    run: Optional[RunResult]
    feasible: bool
    steps_vs_cheapest: Optional[float]


@dataclass(frozen=True)
class ToleranceVerdict:
    """What the runs say for one compaction tolerance."""

    eps_tol: float
    feasible: tuple  # one bool per run, in the order of TuneResult.runs
    ranges: list
    cheapest: Optional[RunResult]
    same_cost: tuple  # c0 of the passing runs that cost as much as the cheapest
    closest: Optional[RunResult]  # the run nearest to passing (always set if any run is stable)
    criteria: dict  # name -> CriterionVerdict


@dataclass(frozen=True)
class TuneResult:
    case: TuneCase
    runs: tuple  # RunResult, sorted by c0
    verdicts: tuple  # ToleranceVerdict, one per case.eps_tols
    runs_new: int
    rounds: int
    tune_wall_time_s: float
    command: str
    versions: dict
    results_path: Optional[str] = None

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
            "kernel": case.kernel,
            "scheme": case.scheme,
            "layers": case.N,
            "re": case.re if case.re is not None else reynolds(nu, case.N, U=U),
            "nu": nu,
            "p": p,
            "alpha": case.alpha,
            "k": case.k,
            "eps_tol": head.eps_tol,
            "u_err_tol": case.u_err_tol,
            "runs": [_run_json(r, ok) for r, ok in zip(self.runs, head.feasible)],
            "feasible_ranges": head.ranges,
            "cheapest": _cheapest_json(head.cheapest),
            "criteria": _criteria_json(head.criteria),
            "window_periods": case.window_periods,
            "width_columns": min(cols) if len(cols) == 1 else (sorted(cols) or None),
            "t_settle": _num(settle_run.t_settle) if settle_run else None,
            "runs_used": len(self.runs),
            "tune_wall_time_s": self.tune_wall_time_s,
            "command": self.command,
            "versions": self.versions,
            "by_tolerance": [_verdict_json(v) for v in self.verdicts],
        }


def _run_json(r: RunResult, feasible: bool) -> dict:
    return {"c0": r.c0, "c0_over_U": r.c0 / U, "eps_max": _num(r.eps_max),
            "compaction_mean": _num(r.compaction_mean), "u_err_l2": _num(r.u_err_l2),
            "flow_rate_ratio": _num(r.flow_rate_ratio), "steps": int(r.steps), "dt": _num(r.dt),
            "dt_limit": r.dt_limit, "stable": bool(r.stable and not r.truncated),
            "feasible": bool(feasible), "wall_time_s": _num(r.wall_time_s)}


def _cheapest_json(r: Optional[RunResult]):
    if r is None:
        return None
    return {"c0": r.c0, "c0_over_U": r.c0 / U, "steps": int(r.steps), "eps_max": _num(r.eps_max),
            "u_err_l2": _num(r.u_err_l2)}


def _criteria_json(crit: dict) -> dict:
    return {name: {"c0_over_U": None if v.c0 is None else v.c0 / U, "feasible": v.feasible,
                   "steps_vs_cheapest": v.steps_vs_cheapest} for name, v in crit.items()}


def _verdict_json(v: ToleranceVerdict) -> dict:
    return {"eps_tol": v.eps_tol, "feasible": list(v.feasible), "feasible_ranges": v.ranges,
            "cheapest": _cheapest_json(v.cheapest),
            "same_cost_c0_over_U": [c / U for c in v.same_cost],
            "closest": _cheapest_json(v.closest),
            "criteria": _criteria_json(v.criteria)}


def steps_per_time(case: TuneCase, r: RunResult) -> float:
    """Steps per unit simulated time, 1/dt with the real rule (:func:`c0tool.core.timestep.time_step`):
    the user's cost, without the settling phase and without the engine's shortening of dt
    to end on a whole step (which differs from run to run by parts in 10^4 and would break
    the ties of the viscous limit)."""
    nu, _ = case.viscosity
    return time_step(r.c0, U, case.h, nu).steps_per_time()


def _eps(case: TuneCase, r: RunResult) -> float:
    return r.eps_max if case.reference == "rho0" else r.eps_max_rest


def _miss(case: TuneCase, r: RunResult, eps_tol: float) -> float:
    """How far a run is from passing: max(eps/eps_tol, u_err/u_err_tol) (inf if unstable)."""
    if not r.stable or r.truncated or not math.isfinite(_eps(case, r)):
        return math.inf
    m = _eps(case, r) / eps_tol
    if case.u_err_tol is not None:
        m = max(m, r.u_err_l2 / case.u_err_tol if math.isfinite(r.u_err_l2) else math.inf)
    return m


def _verdict(case: TuneCase, runs: tuple, eps_tol: float, crit_c0: dict) -> ToleranceVerdict:
    ok = tuple(case.passes(r, eps_tol) for r in runs)
    passing = [r for r, good in zip(runs, ok) if good]
    cheapest, same = None, ()
    if passing:
        best = min(steps_per_time(case, r) for r in passing)
        tied = [r for r in passing if steps_per_time(case, r) <= best * (1.0 + SAME_COST)]
        cheapest = min(tied, key=lambda r: (_eps(case, r), r.u_err_l2 if math.isfinite(r.u_err_l2) else math.inf, r.c0))
        same = tuple(r.c0 for r in tied)
    stable = [r for r in runs if math.isfinite(_miss(case, r, eps_tol))]
    closest = min(stable, key=lambda r: (_miss(case, r, eps_tol), steps_per_time(case, r))) if stable else None
    by_c0 = {r.c0: r for r in runs}
    crits = {}
    for name in CRITERIA:
        c0 = crit_c0[name]
        run = by_c0.get(c0) if c0 is not None else None
        feas = bool(run is not None and case.passes(run, eps_tol))
        ratio = None
        if run is not None and cheapest is not None:
            ratio = steps_per_time(case, run) / steps_per_time(case, cheapest)
        crits[name] = CriterionVerdict(name, c0, run, feas, ratio)
    return ToleranceVerdict(eps_tol, ok, feasible_ranges(runs, lambda r: case.passes(r, eps_tol)),
                            cheapest, same, closest, crits)


# ------------------------------------------------------------------------------ the search
Progress = Optional[Callable[[int, int, str], None]]


def tune(case: TuneCase, *, engine: Optional[Callable] = None, jobs: int = 1,
         scheduler: Optional[str] = None, out_dir=None, build_dir=None, command: str = "",
         warm_start: bool = False, progress: Progress = None) -> TuneResult:
    """Scan c0, refine every crossing of every tolerance, and return the verdicts.

    Parameters
    ----------
    case : TuneCase
        The scene and its tolerances (validated here).
    engine : callable, optional
        ``engine(params, *, build_dir=None, initial_state=None, return_state=False)
        -> RunResult`` (``(RunResult, state)`` with ``return_state``); default
        :func:`engine_from_env` or else the PySPH engine (:func:`default_engine`).
    jobs : int
        Local worker processes for the runs of one round (1: in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler that runs them instead.
    out_dir : path, optional
        Folder of the results file ``<case.name()>.json`` (created; a file already there
        is resumed). None: no file, nothing resumed.
    build_dir : path, optional
        PySPH build folder shared by the runs (default: a temporary one, removed).
    command : str
        The command line, stored with the results.
    warm_start : bool
        Start each refinement run from the final state of the nearest c0 run in an
        earlier round (the scan starts every run on the lattice and (7)); the engine
        then settles only acoustically. Off by default (see the README for what it
        saves and changes).
    progress : callable, optional
        ``progress(done, planned, text)`` after each run and when a round is planned.

    Returns
    -------
    TuneResult
        Every run (sorted by c0) and one :class:`ToleranceVerdict` per tolerance.
    """
    t0 = time.perf_counter()
    case.validate()
    if not (isinstance(jobs, int) and jobs >= 1):
        raise InputError(f"--jobs must be a positive integer, got {jobs}")
    engine = engine or engine_from_env() or default_engine()
    check_engine(engine, case, warm_start)
    crit = {e: criteria_c0(case, e) for e in case.eps_tols}
    store = ResultsFile(Path(out_dir) / f"{case.name()}.json", case, command) if out_dir is not None else None
    known: dict[str, RunResult] = {}
    states: dict[str, dict] = {}
    progress = progress or (lambda done, planned, text: None)
    count = {"done": 0, "planned": 0, "new": 0}

    def finished(job: _Job, res: RunResult, final_state) -> None:
        if job.source is not None:
            src = used_keys.get(job.source)
            res = dataclasses.replace(res, details={**res.details, "start": {
                "from_key": job.source, "from_c0": src.c0 if src else None}})
        known[job.key] = res
        if final_state is not None:
            states[job.key] = final_state
            if store is not None:
                store.save_state(job.key, final_state)
        if store is not None:
            store.add(job.key, res)
        count["done"] += 1
        count["new"] += 1
        ok = "pass" if any(case.passes(res, e) for e in case.eps_tols) else "fail"
        progress(count["done"], count["planned"], f"c0 = {res.c0:.4g} U: {ok}")

    def state_of(key: str) -> Optional[dict]:
        if key not in states and store is not None:
            loaded = store.load_state(key)
            if loaded is not None:
                states[key] = loaded
        return states.get(key)

    def job_for(c0: float, first_round: bool) -> _Job:
        params = case.params(c0)
        if not warm_start or first_round:
            return _Job(params.key(), params, keep_state=warm_start)
        # the nearest c0 (in log) among the runs of earlier rounds that left a state
        sources = sorted(used_keys.items(), key=lambda kv: (abs(math.log(kv[1].c0 / c0)), kv[1].c0))
        for key, _ in sources:
            st = state_of(key)
            if st is not None:
                return _Job(f"{params.key()}+{key}", params, st, key, keep_state=True)
        return _Job(params.key(), params, keep_state=True)

    used: dict[float, str] = {}  # c0 -> key of its run
    used_keys: dict[str, RunResult] = {}
    c0s = scan_points(case, crit)
    rounds = 0
    with shared_build(build_dir) as folder, _Runner(engine, jobs, scheduler, folder) as runner:
        while c0s:
            rounds += 1
            todo = []
            for c0 in c0s:
                job = job_for(c0, rounds == 1)
                res = known.get(job.key) or (store.get(job.key) if store else None)
                if res is not None:
                    known[job.key] = res
                    count["done"] += 1
                else:
                    todo.append(job)
                used[c0] = job.key
            count["planned"] += len(c0s)
            progress(count["done"], count["planned"], f"round {rounds}: {len(todo)} runs")
            runner.run(todo, finished)
            used_keys.update({key: known[key] for key in used.values()})
            if rounds >= MAX_ROUNDS:
                break
            c0s = _distinct(math.sqrt(a * b) for a, b in brackets(list(used_keys.values()), case))
    runs = tuple(sorted(used_keys.values(), key=lambda r: r.c0))
    verdicts = tuple(_verdict(case, runs, e, crit[e]) for e in case.eps_tols)
    wall = time.perf_counter() - t0
    if store is not None:
        store.sessions.append({"wall_time_s": wall, "new_runs": count["new"], "jobs": jobs})
        wall = sum(x["wall_time_s"] for x in store.sessions if isinstance(x.get("wall_time_s"), (int, float)))
    result = TuneResult(case=case, runs=runs, verdicts=verdicts, runs_new=count["new"], rounds=rounds,
                        tune_wall_time_s=wall, command=command, versions=versions(),
                        results_path=str(store.path) if store else None)
    if store is not None:
        store.summary = result.to_json()
        store.write()
    return result
