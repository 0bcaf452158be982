"""What one engine run is (:class:`RunParams`) and what it measured (:class:`RunResult`).

Units: d = U = rho0 = 1 throughout the engine layer, so c0 is c0/U and times are in
d/U. One period of the lattice motion is T = d N^2 / U (the paper's eq. 19).

Both are plain frozen dataclasses with ``to_dict``/``from_dict`` so that a results
file stores one record per run and a resumed study recognises a run it has done
(:meth:`RunParams.key`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Optional

from ..core.lattice import MASS_CHOICES as _MASS_CHOICES

__all__ = ["SCHEMES", "lattice_bounds", "below_lattice_floor", "MASS_CHOICES", "METRICS", "RUNNING_MAX_BOUNDS", "DEFAULT_WINDOW_PERIODS", "STOP_FIELDS", "REFINE_REL_TOL", "within_refinement", "RunParams", "RunResult"]

#: the SPH schemes the engine runs: ``summation`` (c0tool's set-up: summation density,
#: the paper's cut-off linear EOS, velocity Verlet) and ``wcsph`` (PySPH's standard
#: ``WCSPHScheme``: continuity density, Tait EOS, its wall equations and integrator)
SCHEMES = ("summation", "wcsph")


def lattice_bounds(scheme: str, jitter: float = 0.0, metric: str = "max") -> bool:
    """Whether the undisturbed lattice's own kinematic compaction (the c0 -> infinity limit
    of the paper's summation density) is a reference for a run: only where the density is a
    kernel summation over particles that start on the lattice, for the max metric (and
    ``abs``, which is never below it). It bounds the paper's lattice, not the run, whose
    particles relax from the lattice (:func:`below_lattice_floor`).
    PySPH's WCSPHScheme integrates the continuity equation instead (its runs met tolerances
    below that compaction), and a disordered start has another one."""
    return scheme == "summation" and not jitter and metric in RUNNING_MAX_BOUNDS


def below_lattice_floor(eps_tol: float, floor: Optional[float]) -> bool:
    """Whether ``eps_tol`` is at or below the lattice's own compaction ``floor`` (None or NaN:
    there is none), which the paper's lattice cannot get below: tune marks such a tolerance,
    solve warns on it; neither refuses it (the engine's particles relax from the lattice).

    >>> below_lattice_floor(0.01, 0.02955), below_lattice_floor(0.01, None)
    (True, False)
    """
    return floor is not None and math.isfinite(floor) and eps_tol <= floor * (1 + 1e-12)

#: the particle mass: ``rho0`` (m = sqrt(3)/2 d^2 rho0, the paper's eq. 11, so the
#: undisturbed lattice sums to rho0 (1 + eps_rho(0))) or ``lattice`` (m chosen so that
#: the undisturbed lattice sums to exactly rho0, what a user who sets the mass from the
#: initial summation gets)
MASS_CHOICES = _MASS_CHOICES  # the core's tuple: one list of choices
#: the window, in periods T, that the engine's studies measure by default (``verify``'s
#: ``--periods``): over 3 periods the max compaction is within 3 % of its 10-period value
#: where it saturates (wcsph; summation without the cut-off), and in the summation
#: scheme with the cut-off (13), where it keeps growing, it has reached 85 % of it
#: (docs/engine-convergence.md); ``eps_max_by_period`` shows which case a run is
DEFAULT_WINDOW_PERIODS = 3.0
#: the compaction a tolerance bounds -> the run's field: the max over the interior particles
#: and the window (the default, the paper's quantity), its 99th percentile, the mean
#: |rho/rho0 - 1|, or the max of |rho/rho0 - 1| (``abs``: rarefaction too, which the
#: paper's one-sided measure does not see and the cut-off EOS (13) does not resist). On a
#: disordered start the max is set by a few particles; p99 and mean are what a user who
#: cares about the bulk bounds. Only ``max`` has a rest-lattice twin.
METRICS = {"max": "eps_max", "p99": "eps_p99", "mean": "compaction_mean", "abs": "compaction_max"}
#: the metrics that the running max of rho/rho0 - 1 bounds from below (|eps| >= eps), so that
#: a run stopped early on it fails them for sure, and the lattice's own compaction is theirs too
RUNNING_MAX_BOUNDS = ("max", "abs")
#: tune refines a crossing of the tolerance until its bracket is hi/lo <= 1 + this (the default
#: of ``--bracket``): a committed run within it of a c0 is as close as the study samples, so it
#: stands for that c0 (:func:`within_refinement`; the hold-out check and the warnings read it so)
REFINE_REL_TOL = 0.05


def within_refinement(c0: float, of: float) -> bool:
    """Whether a run at ``c0`` lies within :data:`REFINE_REL_TOL` of ``of`` (relative to ``of``).

    >>> within_refinement(3.157, 3.01), within_refinement(3.2, 3.01)
    (True, False)
    """
    return abs(c0 / of - 1.0) <= REFINE_REL_TOL


#: the fields of :class:`RunParams` that only stop a failing run early (not in its key)
STOP_FIELDS = ("stop_eps", "stop_u_err", "stop_reference")


def check_scene(*, scheme: str, mass: str, jitter: float, alpha: float) -> None:
    """The one check of a scene's choices shared by every engine entry point (a run,
    verify, tune): scheme, mass, start jitter and alpha. InputError naming the quantity."""
    from ..core.errors import InputError

    if scheme not in SCHEMES:
        raise InputError.about("scheme", f"must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    if mass not in MASS_CHOICES:
        raise InputError.about("mass", f"must be one of {', '.join(MASS_CHOICES)}, got {mass!r}")
    if not (math.isfinite(jitter) and 0 <= jitter < 0.5):
        raise InputError.about("jitter", f"must be in [0, 0.5) (a fraction of d), got {jitter}")
    if not (math.isfinite(alpha) and alpha >= 0):
        raise InputError.about("alpha", f"must be a finite number >= 0, got {alpha}")


#: the results-file format of ``c0tool tune`` (written by engine.tune, read by study.calibration)
TUNE_FORMAT = "c0tool-tune/1"


@dataclass(frozen=True)
class RunParams:
    """Everything that defines one engine run of the channel (units d = U = rho0 = 1).

    Viscosity: ``nu`` if given, else ``nu = U B / re`` with B = N sqrt(3)/2 d; the
    driving force is always p = 2 nu U / B^2 (9), so that u = U (1 - y^2/B^2) (7) is
    the steady solution. ``ncols`` None is the narrowest periodic width the kernel
    allows; ``t_settle`` None is the engine's default settling rule; the measurement
    window is ``window_periods`` periods T after ``t_settle``.
    """

    kernel: str
    c0: float
    scheme: str = "summation"
    N: int = 16
    re: Optional[float] = 10.0
    nu: Optional[float] = None
    alpha: float = 0.1
    k: float = 1.0
    ncols: Optional[int] = None
    jitter: float = 0.0  # random displacement amplitude, as a fraction of d
    seed: int = 0
    mass: str = "rho0"
    t_settle: Optional[float] = None
    window_periods: float = 1.0
    max_steps: Optional[int] = None
    # added by the engine (defaults keep every earlier run's meaning): a factor on the
    # rule's dt (< 1 to test the integrator's time error) and the paper's EOS cut-off
    # (summation scheme; False lets rho < rho0 carry negative pressure, as Tait does)
    dt_scale: float = 1.0
    cutoff: bool = True
    # opt-in early stop (``tune`` sets them, ``verify`` never does): end the window once
    # the running max of eps (against ``stop_reference``: rho0 or the rest lattice)
    # exceeds ``stop_eps``, or once the velocity error can no longer come below
    # ``stop_u_err`` (see :func:`c0tool.engine.pysph_run.stop_reason`). They decide only
    # how long a failing run lasts, not what it measures, so they are not part of
    # :meth:`key` (a run's key is the same with or without them).
    stop_eps: Optional[float] = None
    stop_u_err: Optional[float] = None
    stop_reference: str = "rho0"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "RunParams":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})

    def key(self) -> str:
        """A stable hash of the parameters: the identity of a run in a results file.

        The early-stop fields (:data:`STOP_FIELDS`) are left out, so that the key of
        every run written before they existed is unchanged.
        """
        # kept on the (frozen) instance: a search asks for the key of the same run thousands of
        # times while it replans, and asdict + json + sha256 cost 0.1 ms each (a fifth of the
        # default suite's tune tests)
        got = self.__dict__.get("_key")
        if got is None:
            data = {k: v for k, v in self.to_dict().items() if k not in STOP_FIELDS}
            text = json.dumps(data, sort_keys=True, separators=(",", ":"))
            got = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
            object.__setattr__(self, "_key", got)
        return got

    def replace(self, **changes) -> "RunParams":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class RunResult:
    """What one run measured. Compaction is of the interior fluid particles.

    ``eps_max`` is max(rho/rho0 - 1) over the window (the paper's reference density);
    ``eps_max_rest`` the same against the rest lattice's own summation density
    rho_rest = rho0 (1 + eps_lattice). ``eps_p99`` is the 99th percentile, over the
    interior particles, of each particle's own max of rho/rho0 - 1 over the window (NaN in
    results made before it was recorded). ``eps_max_by_period`` is the maximum in each
    whole period of the window, so that growth or saturation can be read off.
    ``u_err_l2`` is ||u_mean - u_(7)||_2 / ||u_(7)||_2 over the fluid particles, u_mean
    the window-mean velocity; ``flow_rate_ratio`` is sum u_mean / sum u_(7).
    Cost: ``dt`` from :func:`c0tool.core.timestep.time_step` (``dt_limit`` names the binding
    limit), ``steps`` the steps taken in all, ``steps_per_time`` = 1/dt the cost per
    unit simulated time. An unstable or truncated run has ``stable`` False or
    ``truncated`` True and counts as failing any tolerance.
    """

    params: RunParams
    stable: bool
    truncated: bool
    eps_max: float
    eps_max_rest: float
    eps_min: float
    eps_mean: float
    compaction_max: float
    compaction_mean: float
    eps_lattice: float
    eps_max_by_period: tuple = ()
    u_err_l2: float = math.nan
    u_err_max: float = math.nan
    flow_rate_ratio: float = math.nan
    flow_rate_drift: float = math.nan
    dt: float = math.nan
    dt_cfl: float = math.nan
    dt_visc: float = math.nan
    dt_limit: str = "cfl"
    steps: int = 0
    steps_per_time: float = math.nan
    T: float = math.nan
    t_settle: float = math.nan
    t_end: float = math.nan
    wall_time_s: float = math.nan
    compile_time_s: float = math.nan
    run_time_s: float = math.nan
    details: dict = field(default_factory=dict)  # checks and diagnostics, JSON-able
    #: None for a run that ran its whole window; else why and when it was stopped:
    #: ``{"t": simulated time, "reason": "eps" | "u_err", "eps_max": running max at the
    #: stop, "u_err_bound": lower bound on the final velocity error (u_err stops)}``
    stopped_early: Optional[dict] = None
    eps_p99: float = math.nan

    @property
    def c0(self) -> float:
        return self.params.c0

    def fails_for_sure(self, eps_tols, u_err_tol: Optional[float] = None, *,
                       reference: str = "rho0", metric: str = "max") -> bool:
        """True if the run fails every tolerance in ``eps_tols`` whatever the rest of its
        window would have shown: unstable, capped, or stopped early with a running max
        above each tolerance (or a velocity-error bound above ``u_err_tol``).

        A run stopped early is usable for exactly these tolerances; for a larger one it
        has to be run again in full. The running max says nothing for sure about ``p99`` or
        ``mean`` (a few particles set it), so a run stopped on it fails those only by its
        velocity error.
        """
        if not self.stable or self.truncated:
            return True
        if self.stopped_early is None:
            if not math.isfinite(self.compaction(reference, metric)):
                return False  # not recorded (eps_p99 came after the first committed runs): unknown
            return not any(self.passes(e, u_err_tol, reference=reference, metric=metric) for e in eps_tols)
        bound = self.stopped_early.get("u_err_bound")
        if u_err_tol is not None and bound is not None and bound > u_err_tol:
            return True
        if metric not in RUNNING_MAX_BOUNDS:
            return False
        eps = self.compaction(reference)
        return math.isfinite(eps) and all(eps > e for e in eps_tols)

    def fails(self, eps_tol: float, u_err_tol: Optional[float] = None, *,
              reference: str = "rho0", metric: str = "max") -> bool:
        """True if the run fails this tolerance pair for sure (:meth:`fails_for_sure` of one
        tolerance). Not the negation of :meth:`passes`: a run stopped early once its running
        max passed 2 % neither meets nor fails 5 % (its window did not show it)."""
        return self.fails_for_sure((eps_tol,), u_err_tol, reference=reference, metric=metric)

    def compaction(self, reference: str = "rho0", metric: str = "max") -> float:
        """The compaction a tolerance bounds: ``metric`` (:data:`METRICS`) against
        ``reference`` (``rho0``; ``rest``, the rest lattice's own density, for ``max`` only)."""
        if reference == "rest":
            return self.eps_max_rest
        return getattr(self, METRICS[metric])

    @property
    def complete(self) -> bool:
        """The run went to the end of its window: stable, not truncated, not stopped early (its
        numbers are the whole window's)."""
        return bool(self.stable and not self.truncated and self.stopped_early is None)

    def passes(self, eps_tol: float, u_err_tol: Optional[float] = None, *,
               reference: str = "rho0", metric: str = "max") -> bool:
        """True if the run is complete and meets the tolerances.

        The compaction is :meth:`compaction` (``reference`` ``rho0`` and ``metric`` ``max``:
        ``eps_max``; ``rest``: ``eps_max_rest``; ``p99``, ``mean``: ``eps_p99``,
        ``compaction_mean``), the velocity error ``u_err_l2``.
        """
        if not self.complete:
            return False  # unknown past the stop, or failed (see fails)
        eps = self.compaction(reference, metric)
        if not (math.isfinite(eps) and eps <= eps_tol):
            return False
        if u_err_tol is not None and not (math.isfinite(self.u_err_l2) and self.u_err_l2 <= u_err_tol):
            return False
        return True

    def to_dict(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "params":
                v = v.to_dict()
            elif isinstance(v, tuple):  # a run stopped early has NaN for the periods it did not reach
                v = [None if isinstance(x, float) and not math.isfinite(x) else x for x in v]
            elif isinstance(v, float) and not math.isfinite(v):
                v = None
            out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "RunResult":
        names = {f.name: f for f in dataclasses.fields(cls)}
        kw = {}
        for k, v in data.items():
            if k not in names:
                continue
            if k == "params":
                v = RunParams.from_dict(v)
            elif k == "eps_max_by_period":
                v = tuple(math.nan if x is None else x for x in v)
            elif v is None and k not in ("details", "stopped_early"):
                v = math.nan
            kw[k] = v
        return cls(**kw)
