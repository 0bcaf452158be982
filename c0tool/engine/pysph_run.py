"""One run of the channel in PySPH: :func:`run` (a :class:`RunParams` in, a :class:`RunResult` out).

Two schemes (``RunParams.scheme``), the same particles, N, Re, alpha, kernel and start:

``summation`` (c0tool's set-up, the paper's model; PySPH class names in brackets)
    density by summation over the *current* positions, rho_i = sum_j m W_ij
    [``SummationDensity``, fluid and wall, ghosts included]; linear EOS
    P = c0^2 (rho - rho0) with the paper's cut-off P = 0 for rho < rho0 (13)
    [``C0LinearEOS``, here]; momentum -sum m (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij) grad W
    with Monaghan's artificial viscosity Pi_ij = -alpha c0 h (v.x)/(r^2 + 0.01 h^2)/rho_ij
    (beta = 0) and the body force p in +x [``MomentumEquation``]; the Morris, Fox & Zhu
    (1997) viscous term [``LaminarViscosity``]; fixed wall rows (no stepper, u = 0) with
    summed density and the same EOS; kick-drift-kick velocity Verlet with one force
    evaluation per step [``C0KDKIntegrator``, here], so the density in the arrays after
    a step is the summation over the positions at its end (checked against a numpy
    summation at the start and the end of every run).
``wcsph``
    PySPH's own ``pysph.sph.scheme.WCSPHScheme`` as most PySPH users run it:
    continuity density (fluid from fluid and wall, wall from fluid), Tait EOS
    (gamma = 7) on fluid and wall, ``MomentumEquation`` with the same alpha and p,
    ``LaminarViscosity``, XSPH (eps = 0.5), and its default ``PECIntegrator`` with
    ``WCSPHStep`` for fluid and wall. The density starts at rho0; it is not a
    summation, so the run checks instead that PySPH's pressure is the Tait EOS of
    PySPH's density to round-off, and records how far the continuity density has
    drifted from a summation over the same positions.

Both: a fixed step dt <= :func:`c0tool.core.timestep.time_step` (shortened so that a whole
number of steps ends exactly at t_end), p and nu from :func:`c0tool.core.solve.driving_force`
(9), the period T = d N^2 / U from :func:`c0tool.core.lattice.period` (19). Units d = U =
rho0 = 1.

PySPH is optional: this module imports without it; :func:`run` raises
:class:`EngineUnavailable` then. PySPH generates and compiles Cython for the equations
at run time (~15-25 s per kernel and scheme); the build goes to ``build_dir`` (kept,
reused by later runs: see :func:`shared_build`) or to a temporary folder that is removed.
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..core.errors import InputError
from ..core.jsonable import jsonable as _jsonable
from ..core.channel import driving_force_of, half_width, period, reynolds, viscosity
from ..core.lattice import SQRT3_2
from ..core.timestep import TimeStep, time_step
from .geometry import (Particles, build_particles, continuity_rate, default_columns, lattice_density,
                       particle_mass, summation_density)
from .kernelmap import SCHEME_GAMMA, kernel_info
from .measure import WindowMeasure, profile_error
from .spec import DEFAULT_WINDOW_PERIODS, RunParams, RunResult, check_scene

__all__ = ["UNAVAILABLE_MESSAGE", "EngineUnavailable", "pysph_available", "Physics",
           "physics", "settle_time", "shared_build", "run", "EQUATIONS", "DEFAULT_WINDOW_PERIODS",
           "columns"]

UNAVAILABLE_MESSAGE = "PySPH is not installed: pip install '.[verify]'"


#: Tait exponent of the ``wcsph`` scheme (PySPH's default)
TAIT_GAMMA = SCHEME_GAMMA["wcsph"]

#: what each scheme runs, by PySPH class: written once at the top of a results file
EQUATIONS = {
    "summation": {
        "density": "pysph.sph.basic_equations.SummationDensity (fluid, wall; real=False)",
        "eos": "C0LinearEOS (c0tool.engine.pysph_run): P = c0^2 (rho - rho0), P = 0 for rho < rho0 (13)",
        "momentum": "pysph.sph.wc.basic.MomentumEquation (beta=0, gx=p): m (P_i/rho_i^2 + P_j/rho_j^2)"
                    " grad W, PySPH's symmetric form, not the paper's (12)",
        "artificial_viscosity": "-alpha c0 h (v.x)/(r^2 + 0.01 h^2) / rho_ij, beta = 0",
        "viscosity": "pysph.sph.wc.viscosity.LaminarViscosity (Morris et al. 1997, eta=0.01)",
        "integrator": "C0KDKIntegrator/C0KDKStep (c0tool.engine.pysph_run; velocity Verlet KDK)",
        "walls": "fixed rows |l| >= N, no stepper, u = 0, summed density, same EOS",
        "nnps": "pysph.base.nnps.LinkedListNNPS + DomainManager(periodic_in_x=True)",
    },
    "wcsph": {
        "scheme": "pysph.sph.scheme.WCSPHScheme(fluids=['fluid'], solids=['wall'], gamma=7,"
                  " alpha, beta=0, gx=p, nu; summation_density=False, delta_sph=False)",
        "density": "pysph.sph.basic_equations.ContinuityEquation (fluid from fluid+wall, wall from fluid)",
        "eos": "pysph.sph.wc.basic.TaitEOS: P = rho0 c0^2/7 ((rho/rho0)^7 - 1) (fluid and wall)",
        "momentum": "pysph.sph.wc.basic.MomentumEquation (alpha, beta=0, gx=p) + XSPHCorrection(eps=0.5)",
        "viscosity": "pysph.sph.wc.viscosity.LaminarViscosity",
        "integrator": "pysph.sph.integrator.PECIntegrator + WCSPHStep (fluid and wall), the scheme's default",
        "walls": "rows |l| >= N, stepped by WCSPHStep with zero acceleration (they stay put)",
        "nnps": "pysph.base.nnps.LinkedListNNPS + DomainManager(periodic_in_x=True)",
    },
}


class EngineUnavailable(RuntimeError):
    """PySPH, needed for an engine run, cannot be imported."""


def pysph_available() -> bool:
    """True if PySPH can be imported."""
    try:
        import pysph  # noqa: F401
        import pysph.sph.equation  # noqa: F401
    except ImportError:
        return False
    return True


def _require_pysph():
    try:
        import pysph
        import pysph.sph.equation  # noqa: F401
    except ImportError as exc:
        raise EngineUnavailable(UNAVAILABLE_MESSAGE) from exc
    return pysph


# --------------------------------------------------------------------------- the physics
@dataclass(frozen=True)
class Physics:
    """The c0-independent problem of a run and its time plan (units d = U = rho0 = 1)."""

    nu: float
    p: float
    B: float
    T: float  # period d N^2 / U (19)
    tau_visc: float  # decay time 4 B^2 / (pi^2 nu) of the slowest viscous mode
    step: TimeStep  # the rule's dt and both limits
    dt: float  # the step used: dt <= step.dt, a whole number of steps to t_end
    n_steps: int
    t_settle: float
    t_end: float
    n_periods: int  # whole periods in the window (eps_max_by_period has this many)


def settle_time(T: float, B: float, c0: float, tau_visc: float, *, restart: bool = False) -> float:
    """The default settling time before the window: max(0.1 T, 2 B / c0, 3 tau).

    Two acoustic crossings of the half channel and three decay times tau = 4 B^2 /
    (pi^2 nu) of the slowest viscous mode (to within e^-3 of the start). ``restart``
    gives the acoustic part only, max(0.1 T, 2 B / c0); measured, it is not enough for a
    restart at another c0 (the profile relaxes viscously to the new alpha c0 h), so
    :func:`run` does not use it by default.

    >>> settle_time(256.0, 13.9, 1.0, 10.0)
    30.0
    """
    acoustic = max(0.1 * T, 2.0 * B / c0)
    return acoustic if restart else max(acoustic, 3.0 * tau_visc)


def physics(params: RunParams, *, restart: bool = False) -> Physics:
    """nu and p from (9), the period, dt and the window of ``params`` (pure, no PySPH)."""
    d = U = 1.0
    nu = params.nu if params.nu is not None else viscosity(params.re, params.N, d, U)
    p = driving_force_of(nu, params.N, d, U)
    B = half_width(params.N, d)
    T = period(params.N, d, U)
    tau = 4.0 * B * B / (math.pi**2 * nu)
    t_settle = (settle_time(T, B, params.c0, tau, restart=restart) if params.t_settle is None
                else float(params.t_settle))
    t_end = t_settle + params.window_periods * T
    step = time_step(params.c0, U, params.k * d, nu)
    n_steps = max(1, int(math.ceil(t_end / (step.dt * params.dt_scale) * (1.0 - 1e-12))))
    return Physics(nu=nu, p=p, B=B, T=T, tau_visc=tau, step=step, dt=t_end / n_steps,
                   n_steps=n_steps, t_settle=t_settle, t_end=t_end,
                   n_periods=int(math.floor(params.window_periods * (1 + 1e-12))))


def columns(params: RunParams) -> int:
    """The periodic width of the run: ``params.ncols``, or the default rule
    (:func:`c0tool.engine.geometry.default_columns`) when it is None."""
    if params.ncols is not None:
        return int(params.ncols)
    re = params.re if params.nu is None else reynolds(params.nu, params.N)
    return default_columns(kernel_info(params.kernel)["R"] * params.k, re, params.jitter)


def _check(params: RunParams) -> None:
    kernel_info(params.kernel)
    check_scene(scheme=params.scheme, mass=params.mass, jitter=params.jitter, alpha=params.alpha)
    if not (math.isfinite(params.c0) and params.c0 > 0):
        raise InputError.about("c0", f"must be a positive finite number, got {params.c0}")
    if not (math.isfinite(params.dt_scale) and 0 < params.dt_scale <= 1):
        raise InputError(f"dt_scale must be in (0, 1], got {params.dt_scale}")
    if not (math.isfinite(params.window_periods) and params.window_periods > 0):
        raise InputError.about("window_periods", f"must be a positive finite number, got {params.window_periods}")
    if params.nu is None and not (params.re is not None and math.isfinite(params.re) and params.re > 0):
        raise InputError.about("re", f"must be a positive finite number, got {params.re}")


# --------------------------------------------------------------------------- PySPH pieces
@functools.lru_cache(maxsize=1)
def _pysph_classes():
    """The equation and integrator classes of the ``summation`` scheme (needs PySPH)."""
    _require_pysph()
    from pysph.sph.equation import Equation
    from pysph.sph.integrator import Integrator
    from pysph.sph.integrator_step import IntegratorStep

    class C0LinearEOS(Equation):
        """P = c0^2 (rho - rho0), and P = 0 for rho < rho0 if cutoff (paper's (13))."""

        def __init__(self, dest, sources, rho0, c0, cutoff=1.0):
            self.rho0 = float(rho0)
            self.c0 = float(c0)
            self.c02 = float(c0) * float(c0)
            self.cutoff = 1.0 if cutoff else 0.0
            super(C0LinearEOS, self).__init__(dest, sources)

        def loop(self, d_idx, d_rho, d_p, d_cs):
            d_p[d_idx] = self.c02 * (d_rho[d_idx] - self.rho0)
            if self.cutoff > 0.5:
                if d_p[d_idx] < 0.0:
                    d_p[d_idx] = 0.0
            d_cs[d_idx] = self.c0

    class C0KDKStep(IntegratorStep):
        """Kick-drift (stage 1), kick (stage 2); density is not integrated."""

        def initialize(self):
            pass

        def stage1(self, d_idx, d_x, d_y, d_u, d_v, d_au, d_av, dt):
            d_u[d_idx] += 0.5 * dt * d_au[d_idx]
            d_v[d_idx] += 0.5 * dt * d_av[d_idx]
            d_x[d_idx] += dt * d_u[d_idx]
            d_y[d_idx] += dt * d_v[d_idx]

        def stage2(self, d_idx, d_u, d_v, d_au, d_av, dt):
            d_u[d_idx] += 0.5 * dt * d_au[d_idx]
            d_v[d_idx] += 0.5 * dt * d_av[d_idx]

    class C0KDKIntegrator(Integrator):
        """Velocity Verlet: one force evaluation per step, at the new positions."""

        def one_timestep(self, t, dt):
            self.stage1()
            self.update_domain()
            self.do_post_stage(dt, 1)
            self.compute_accelerations()
            self.stage2()
            self.do_post_stage(dt, 2)

    return C0LinearEOS, C0KDKStep, C0KDKIntegrator


@contextlib.contextmanager
def _build_root(build_dir):
    """Point PySPH's code cache (normally ~/.pysph/source/...) at build_dir or a tempdir."""
    import pysph.sph.acceleration_eval_cython_helper as helper

    tmp = None
    if build_dir is None:
        tmp = tempfile.mkdtemp(prefix="c0tool-pysph-")
        root = tmp
    else:
        root = os.fspath(build_dir)
        os.makedirs(root, exist_ok=True)
    original = helper.expanduser

    def expand(path):
        if path == "~" or path.startswith("~" + os.sep):
            return root + path[1:]
        return original(path)

    helper.expanduser = expand
    try:
        yield root
    finally:
        helper.expanduser = original
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


@contextlib.contextmanager
def shared_build(build_dir=None):
    """One PySPH build folder for several runs (one compile per kernel and scheme, not per run).

    Yields ``build_dir`` if given (the caller owns it; made if missing), else a temporary
    folder removed at the end of the block.
    """
    if build_dir is not None:
        os.makedirs(build_dir, exist_ok=True)
        yield os.fspath(build_dir)
        return
    tmp = tempfile.mkdtemp(prefix="c0tool-pysph-study-")
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _arrays(parts: Particles, scheme: str, state: dict | None):
    """Fluid and wall particle arrays (from ``state`` when given), with an original index."""
    from pysph.base.utils import get_particle_array_wcsph

    nf, nw = parts.x_fluid.size, parts.x_wall.size
    f = dict(x=parts.x_fluid, y=parts.y_fluid, u=parts.u_fluid, v=np.zeros(nf), rho=np.full(nf, parts.rho0))
    w = dict(x=parts.x_wall, y=parts.y_wall, u=np.zeros(nw), v=np.zeros(nw), rho=np.full(nw, parts.rho0))
    if state is not None:
        for name, target, n in (("fluid", f, nf), ("wall", w, nw)):
            for key in target:
                if key in state[name]:
                    arr = np.asarray(state[name][key], dtype=float)
                    if arr.shape != (n,):
                        raise InputError(f"initial_state[{name!r}][{key!r}] has shape {arr.shape}, "
                                         f"the run has {n} {name} particles")
                    target[key] = arr
        if scheme == "summation":  # the density follows from the positions
            f["rho"], w["rho"] = np.full(nf, parts.rho0), np.full(nw, parts.rho0)
    fluid = get_particle_array_wcsph(name="fluid", m=np.full(nf, parts.m), h=np.full(nf, parts.h), **f)
    wall = get_particle_array_wcsph(name="wall", m=np.full(nw, parts.m), h=np.full(nw, parts.h), **w)
    return fluid, wall


def _name_groups(equations):
    # PySPH names each Group from a process-wide counter ('Group_<n>') and puts the name
    # into the generated code, so a second run in the same process would get a new code
    # hash and be compiled again; the name is only a profiling label.
    for i, group in enumerate(equations):
        group.name = f"C0Group_{i}"
    return equations


def _equations_summation(params: RunParams, parts: Particles, ph: Physics):
    from pysph.sph.basic_equations import SummationDensity
    from pysph.sph.equation import Group
    from pysph.sph.wc.basic import MomentumEquation
    from pysph.sph.wc.viscosity import LaminarViscosity

    C0LinearEOS, C0KDKStep, C0KDKIntegrator = _pysph_classes()
    both = ["fluid", "wall"]
    eos = dict(sources=None, rho0=parts.rho0, c0=params.c0, cutoff=bool(params.cutoff))
    equations = [
        Group(equations=[SummationDensity(dest="fluid", sources=both),
                         SummationDensity(dest="wall", sources=both)], real=False),
        Group(equations=[C0LinearEOS(dest="fluid", **eos), C0LinearEOS(dest="wall", **eos)], real=False),
        Group(equations=[MomentumEquation(dest="fluid", sources=both, c0=params.c0, alpha=params.alpha,
                                          beta=0.0, gx=ph.p),
                         LaminarViscosity(dest="fluid", sources=both, nu=ph.nu)]),
    ]
    return _name_groups(equations), C0KDKIntegrator(fluid=C0KDKStep())


def _equations_wcsph(params: RunParams, parts: Particles, ph: Physics, fluid, wall):
    from pysph.sph.integrator import PECIntegrator
    from pysph.sph.integrator_step import WCSPHStep
    from pysph.sph.scheme import WCSPHScheme

    scheme = WCSPHScheme(["fluid"], ["wall"], dim=2, rho0=parts.rho0, c0=params.c0, h0=parts.h,
                         hdx=params.k, gamma=TAIT_GAMMA, gx=ph.p, alpha=params.alpha, beta=0.0,
                         nu=ph.nu)
    scheme.setup_properties([fluid, wall], clean=False)
    return _name_groups(scheme.get_equations()), PECIntegrator(fluid=WCSPHStep(), wall=WCSPHStep())


def _setup(params: RunParams, parts: Particles, ph: Physics, state: dict | None):
    """Particle arrays, NNPS and the compiled integrator for one run."""
    from pysph.base import kernels as pk
    from pysph.base.nnps import DomainManager, LinkedListNNPS
    from pysph.sph.acceleration_eval import make_acceleration_evals
    from pysph.sph.sph_compiler import SPHCompiler

    fluid, wall = _arrays(parts, params.scheme, state)
    if params.scheme == "summation":
        equations, integrator = _equations_summation(params, parts, ph)
    else:
        equations, integrator = _equations_wcsph(params, parts, ph, fluid, wall)
    # original index, to follow particles through PySPH's re-ordering and ghosts
    fluid.add_property("idx0", type="int", data=np.arange(parts.x_fluid.size, dtype=np.int32))
    wall.add_property("idx0", type="int", data=np.arange(parts.x_wall.size, dtype=np.int32))
    kern = getattr(pk, kernel_info(params.kernel)["pysph_class"])(dim=2)
    span = (parts.first_wall + parts.n_wall + 2) * parts.dy
    domain = DomainManager(xmin=0.0, xmax=parts.L, ymin=-span, ymax=span, periodic_in_x=True)
    particles = [fluid, wall]
    nnps = LinkedListNNPS(dim=2, particles=particles, radius_scale=kern.radius_scale,
                          domain=domain, cache=True)
    a_evals = make_acceleration_evals(particles, equations, kern, mode="serial")
    compiler = SPHCompiler(a_evals, integrator)
    _quiet_compile(compiler)
    for ae in a_evals:
        ae.set_nnps(nnps)
    integrator.set_nnps(nnps)
    return fluid, wall, nnps, integrator


def _quiet_compile(compiler) -> None:
    """Compile with PySPH's build log swallowed, and the process's stdout and stderr intact.

    compyle's CaptureStream tells stdout from stderr by the identity of ``sys.stdout``
    and ``sys.stderr`` and redirects the file descriptors: with one sink object for both,
    it took both for stderr and restored fd 2 to its own temporary file, so every later
    message of the process (an error, the summary) was lost (issue 17's silent exits).
    Two sinks, and fds 1 and 2 saved and put back whatever happens.
    """
    saved = (os.dup(1), os.dup(2))
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            compiler.compile()
    finally:
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)


def _real(pa, *props):
    """Copies of the real particles' properties, in original-index order."""
    vals = pa.get("idx0", *props, only_real_particles=True)
    order = np.argsort(np.asarray(vals[0], dtype=int))
    return [np.array(v, dtype=float)[order] for v in vals[1:]]


# --------------------------------------------------------------------------- checks
def _density_check(params: RunParams, parts: Particles, fluid, wall) -> dict:
    """PySPH's density against a direct numpy summation over the same positions.

    ``summation``: the two must agree to round-off (fluid, and the wall rows that reach
    the fluid). ``wcsph``: the continuity density is not a summation; the difference is
    a diagnostic, and the checks are that PySPH's pressure is the Tait EOS of its density
    (``eos_rel``) and that its rate ``arho`` is the continuity equation's right side
    summed in numpy over the same positions and velocities (``arho_err``, beside the
    largest |arho|, ``arho_max``). Call it after ``compute_accelerations``.
    """
    xf, yf, rf, pf = _real(fluid, "x", "y", "rho", "p")
    xw, yw, rw = _real(wall, "x", "y", "rho")
    xs, ys = np.concatenate([xf, xw]), np.concatenate([yf, yw])
    df = summation_density(xf, yf, xs, ys, parts.m, params.kernel, parts.h, parts.L)
    dw = summation_density(xw, yw, xs, ys, parts.m, params.kernel, parts.h, parts.L)
    inner = np.abs(parts.row_wall) < parts.first_wall + parts.n_reach
    out = {"fluid": float(np.max(np.abs(rf - df))), "wall": float(np.max(np.abs(rw - dw)[inner]))}
    if params.scheme == "wcsph":
        c2 = params.c0 * params.c0
        tait = parts.rho0 * c2 / TAIT_GAMMA * ((rf / parts.rho0) ** TAIT_GAMMA - 1.0)
        out["eos_rel"] = float(np.max(np.abs(pf - tait)) / (parts.rho0 * c2))
        uf, vf, af = _real(fluid, "u", "v", "arho")
        uw, vw = _real(wall, "u", "v")
        us, vs = np.concatenate([uf, uw]), np.concatenate([vf, vw])
        ref = continuity_rate(xf, yf, uf, vf, xs, ys, us, vs, parts.m, params.kernel, parts.h, parts.L)
        out["arho_err"] = float(np.max(np.abs(af - ref)))
        out["arho_max"] = float(np.max(np.abs(ref)))
    return out


# --------------------------------------------------------------------------- the run
def _particles(params: RunParams) -> Particles:
    R = kernel_info(params.kernel)["R"]
    return build_particles(params.N, params.k, 1.0, 1.0, 1.0, R, ncols=columns(params),
                           jitter=params.jitter, seed=params.seed,
                           m=particle_mass(params.kernel, params.k, params.mass))


def prepare(params: RunParams, build_dir) -> float:
    """Generate and compile the PySPH code of a run like ``params`` into ``build_dir``,
    without running it; returns the seconds it took.

    The code depends on the kernel and the scheme only (c0, N and the other numbers are
    set at run time), so a study compiles once, before its runs start, and every run of
    it, in any process that uses the same ``build_dir``, finds the code built.
    """
    _check(params)
    _require_pysph()
    t0 = time.perf_counter()
    with _build_root(build_dir):
        _setup(params, _particles(params), physics(params), None)
    return time.perf_counter() - t0


#: resident memory of one run process before its arrays (Python, numpy, PySPH and the
#: compiled code), rounded up from the 0.07 GB measured for morris, N = 16 (ru_maxrss)
BASE_MEMORY = 0.2e9
#: bytes per (target, source) particle pair of the direct numpy density and continuity
#: checks (:func:`c0tool.engine.geometry.summation_density`): measured 97 B (monaghan,
#: N = 400, 4,055 particles: 1.66 GB peak), rounded up for wcsph's extra continuity check
PAIR_BYTES = 128
#: bytes per particle of PySPH's arrays, neighbour lists and c0tool's accumulators
PARTICLE_BYTES = 4096


def particle_counts(params: RunParams) -> tuple[int, int]:
    """(fluid, wall) particles of a run of ``params``, from the layout rule of
    :func:`c0tool.engine.geometry.build_particles`, without building them."""
    from ..core.kernels import SUPPORT_RTOL

    H = kernel_info(params.kernel)["R"] * params.k
    n_reach = int(math.floor(H / SQRT3_2 * (1.0 + SUPPORT_RTOL))) + 1
    ncols = columns(params)
    return (2 * int(params.N) - 1) * ncols, 2 * (2 * n_reach) * ncols


def memory_estimate(params: RunParams) -> float:
    """Bytes one run of ``params`` needs at its peak (an estimate, pure arithmetic).

    The direct density checks sum every (particle, particle) pair in numpy, so the peak
    grows as the square of the particle count: about 8 TB at N = 100000.
    """
    nf, nw = particle_counts(params)
    n = nf + nw
    return BASE_MEMORY + PAIR_BYTES * float(n) * float(n) + PARTICLE_BYTES * float(n)


@dataclass(frozen=True)
class _Simulation:
    """What the time stepping leaves for the record: the window's accumulators, the end
    state of both particle sets, the density checks and the times."""

    meas: WindowMeasure
    stable: bool
    steps: int
    stopped: Optional[dict]
    fluid_end: tuple  # x, y, u, v, rho
    wall_end: tuple
    xw0: np.ndarray
    yw0: np.ndarray
    rho_init: np.ndarray
    au0: np.ndarray
    m_fluid: np.ndarray
    m_wall: np.ndarray
    check_start: dict
    check_end: Optional[dict]
    compile_s: float
    run_s: float


def _simulate(params: RunParams, parts, ph: Physics, eps_lattice: float, n_steps: int, build_dir,
              initial_state) -> _Simulation:
    """Set up PySPH (compiling in the build folder), step to the end of the window and read
    the particles back: the part of :func:`run` that needs PySPH."""
    with _build_root(build_dir):
        t_c0 = time.perf_counter()
        fluid, wall, nnps, integrator = _setup(params, parts, ph, initial_state)
        compile_s = time.perf_counter() - t_c0
        t_r0 = time.perf_counter()
        nnps.update_domain()
        integrator.compute_accelerations()
        check_start = _density_check(params, parts, fluid, wall)
        rho_init, au0 = _real(fluid, "rho", "au")
        xw0, yw0 = _real(wall, "x", "y")
        meas = WindowMeasure(parts.interior, rho0=parts.rho0, eps_lattice=eps_lattice,
                             t_settle=ph.t_settle, T=ph.T, n_periods=ph.n_periods, B=ph.B, U=1.0)
        # a fluid particle past the outermost wall row has left the channel: the run flew apart
        y_max = float(np.max(np.abs(yw0))) + 1.0
        stable, steps, stopped = _loop(integrator, fluid, meas, ph, n_steps,
                                       stop_rule(params, ph, eps_lattice), y_max=y_max)
        check_end = None
        if stable:  # the arrays' p and arho of the last step are mid-step ones (wcsph): re-evaluate
            integrator.compute_accelerations()
            check_end = _density_check(params, parts, fluid, wall)
        fluid_end = _real(fluid, "x", "y", "u", "v", "rho")
        wall_end = _real(wall, "x", "y", "u", "v", "rho")
        m_fluid, = _real(fluid, "m")
        m_wall, = _real(wall, "m")
        run_s = time.perf_counter() - t_r0
    return _Simulation(meas, stable, steps, stopped, tuple(fluid_end), tuple(wall_end), xw0, yw0, rho_init, au0,
                       m_fluid, m_wall, check_start, check_end, compile_s, run_s)


def _details(s: dict, sim: _Simulation, parts, ph: Physics, initial_state, pysph) -> dict:
    """A run's checks and diagnostics (JSON-able after :func:`_jsonable`): the density
    checks, the masses, how far the walls moved, the start and end of the flow."""
    interior = parts.interior
    xf1, yf1, uf1, vf1, _ = sim.fluid_end
    xw1, yw1, uw1, vw1, _ = sim.wall_end
    dxw = (xw1 - sim.xw0 + 0.5 * parts.L) % parts.L - 0.5 * parts.L
    l2_end, mx_end, _ = profile_error(uf1, yf1, ph.B, 1.0) if sim.stable else (math.nan,) * 3
    return {
        **s["details"],
        "density_check": {"start": sim.check_start, "end": sim.check_end,
                          "what": "max |rho_PySPH - direct numpy summation over the current positions|"
                                  " (wall: the rows that reach the fluid); wcsph (continuity density, not a"
                                  " summation): eos_rel = max |P - Tait(rho)| / (rho0 c0^2), arho_err ="
                                  " max |arho_PySPH - numpy continuity sum|, arho_max = max |arho|"},
        "mass": {"expected": parts.m, "fluid": [float(sim.m_fluid.min()), float(sim.m_fluid.max())],
                 "wall": [float(sim.m_wall.min()), float(sim.m_wall.max())]},
        "wall_max_displacement": float(max(np.max(np.abs(dxw)), np.max(np.abs(yw1 - sim.yw0)))),
        "wall_max_speed": float(np.max(np.hypot(uw1, vw1))),
        "eps_initial": [float(sim.rho_init[interior].min() - 1.0), float(sim.rho_init[interior].max() - 1.0)],
        "au_initial_interior": [float(sim.au0[interior].min()), float(sim.au0[interior].max())],
        "u_err_l2_end": l2_end, "u_err_max_end": mx_end,
        "v_max_end": float(np.max(np.abs(vf1))) if sim.stable else math.nan,
        "tau_visc": ph.tau_visc, "nu": ph.nu, "p": ph.p, "B": ph.B, "ncols": parts.ncols,
        "n_fluid": int(parts.x_fluid.size), "n_interior": int(interior.sum()),
        "restart": initial_state is not None,
        "pysph_version": getattr(pysph, "__version__", "unknown"),
    }


def run(params: RunParams, *, build_dir=None, initial_state: dict | None = None,
        return_state: bool = False):
    """Run the channel in PySPH and measure it over the window.

    Parameters
    ----------
    params : RunParams
        The run (units d = U = rho0 = 1). ``t_settle`` None is :func:`settle_time`
        (also for a restart: the flow must relax to the new c0's artificial viscosity);
        the window is ``window_periods`` periods T = d N^2 / U after it.
    build_dir : path, optional
        PySPH's build folder, kept and reused (one compile per kernel and scheme).
    initial_state : dict, optional
        ``{"fluid": {"x", "y", "u", "v", "rho"}, "wall": {...}}`` of numpy arrays in the
        particles' original order, as returned with ``return_state=True``: the run starts
        there instead of on the lattice and (7) (for ``summation`` the density is summed
        again from the positions). Lets a study restart from a neighbouring c0's state.
    return_state : bool
        Return ``(result, state)`` instead of ``result``; the state stays out of the
        JSON-able result.

    Returns
    -------
    RunResult or (RunResult, dict)
        ``details`` holds the checks (``density_check`` at start and end, ``mass``,
        ``wall_max_displacement``, ``wall_max_speed``) and diagnostics, JSON-able.

    Raises
    ------
    InputError
        Bad parameters (before any PySPH work).
    EngineUnavailable
        PySPH cannot be imported.
    """
    t_wall0 = time.perf_counter()
    _check(params)
    # a restart settles as long as a fresh run: with the acoustic settling only, the
    # velocity error of c0 = 10 U restarted from c0 = 5 U was 2.15 % against 2.36 % fresh
    # (the profile had not relaxed to the new alpha c0 h; docs/engine-convergence.md)
    ph = physics(params)
    pysph = _require_pysph()
    parts = _particles(params)
    # the rest density: the undisturbed lattice's summation (summation scheme), rho0
    # for continuity density (it starts there and the lattice has no other rest value)
    if params.scheme == "summation":
        eps_lattice = lattice_density(params.kernel, params.k) * parts.m / SQRT3_2 - 1.0
    else:
        eps_lattice = 0.0
    n_steps, truncated = ph.n_steps, False
    if params.max_steps is not None and n_steps > int(params.max_steps):
        n_steps, truncated = int(params.max_steps), True

    sim = _simulate(params, parts, ph, eps_lattice, n_steps, build_dir, initial_state)
    meas, stable, steps, stopped = sim.meas, sim.stable, sim.steps, sim.stopped
    compile_s, run_s = sim.compile_s, sim.run_s

    s = meas.summary()
    details = _details(s, sim, parts, ph, initial_state, pysph)
    result = RunResult(
        params=params, stable=stable, truncated=truncated,
        **{k: s[k] for k in ("eps_max", "eps_max_rest", "eps_p99", "eps_min", "eps_mean", "compaction_max",
                             "compaction_mean", "eps_max_by_period", "u_err_l2", "u_err_max",
                             "flow_rate_ratio", "flow_rate_drift")},
        eps_lattice=eps_lattice, dt=ph.dt, dt_cfl=ph.step.dt_cfl, dt_visc=ph.step.dt_visc,
        dt_limit=ph.step.limit, steps=steps, steps_per_time=1.0 / ph.dt, T=ph.T,
        t_settle=ph.t_settle, t_end=ph.t_end, wall_time_s=time.perf_counter() - t_wall0,
        compile_time_s=compile_s, run_time_s=run_s, details=_jsonable(details),
        stopped_early=_jsonable(stopped),
    )
    if not return_state:
        return result
    keys = ("x", "y", "u", "v", "rho")
    state = {"fluid": {**dict(zip(keys, sim.fluid_end)), "row": parts.row_fluid.copy()},
             "wall": dict(zip(keys, sim.wall_end))}
    return result, state


def diverged(exc: BaseException) -> bool:
    """Whether PySPH raised ``exc`` because the particles flew apart: a run that diverges
    need not reach NaN first. With continuity density (``wcsph``) PySPH prints "Domain size
    has increased by a large amount" and its neighbour search then raises ``RuntimeError:
    LinkedListNNPS requires too many cells (...)``: the run is unstable, not our bug."""
    return isinstance(exc, RuntimeError) and "requires too many cells" in str(exc)


def flown_apart(fluid, y_max: float) -> bool:
    """Whether a fluid particle's position or velocity is not finite, or one has left the
    channel (|y| > ``y_max``). Asked after every step, before the next neighbour search: with
    such particles PySPH's linked-list search can segfault (monaghan N16 Re100 ``wcsph`` did,
    killing a worker and the study) instead of raising (:func:`diverged`)."""
    x, y, u, v = fluid.get("x", "y", "u", "v", only_real_particles=True)
    return not (np.isfinite(x).all() and np.isfinite(y).all() and np.isfinite(u).all() and np.isfinite(v).all()
                and np.abs(y).max() <= y_max)


def _loop(integrator, fluid, meas: WindowMeasure, ph: Physics, n_steps: int,
          stop=None, y_max: float = math.inf) -> tuple[bool, int, dict | None]:
    """Step to n_steps; every step at or after t_settle is a sample.

    ``stop(meas, t)`` (optional, :func:`stop_rule`) is asked after each sample; when it
    returns a record the loop ends there. Returns (stable, steps, stop record or None);
    a run whose particles flew apart (:func:`flown_apart`, after every step) or whose
    neighbour search gave up on it (:func:`diverged`) is not stable.
    """
    t, steps = 0.0, 0
    for step in range(1, n_steps + 1):
        try:
            integrator.step(t, ph.dt)
        except RuntimeError as exc:
            if not diverged(exc):
                raise
            return False, step, None
        if flown_apart(fluid, y_max):
            return False, step, None
        t, steps = step * ph.dt, step
        if t < ph.t_settle - 1e-9 * ph.dt:
            continue
        rho, u, y = _real(fluid, "rho", "u", "y")
        if not meas.add(t, rho, u, y):
            return False, steps, None
        if stop is not None:
            why = stop(meas, t)
            if why is not None:
                return True, steps, why
    return True, steps, None


def stop_rule(params: RunParams, ph: Physics, eps_lattice: float):
    """The early stop that ``params`` asks for, as ``stop(meas, t) -> record or None``
    (None when it asks for none: ``stop_eps`` and ``stop_u_err`` both None).

    * ``stop_eps``: the running max of eps over the window only grows, so once it exceeds
      ``stop_eps`` (against rho0, or the rest lattice with ``stop_reference="rest"``) the
      run fails that tolerance, and every smaller one, whatever follows. Exact.
    * ``stop_u_err``: the verdict is on the window-mean velocity, which the rest of the
      window can still move. Assuming the rest of the window, on its own, is no further
      from (7) than the part seen so far (error e1 over a fraction f of the samples), the
      triangle inequality bounds the final error below by (2 f - 1) e1; the run stops
      when that bound exceeds ``stop_u_err``. It is checked from half the window on,
      every 1 % of it. This one rests on that assumption, and says so in its record.
    """
    if params.stop_eps is None and params.stop_u_err is None:
        return None
    thr = None
    if params.stop_eps is not None:
        thr = float(params.stop_eps)
        if params.stop_reference == "rest":  # eps_rest > s  <=>  eps > (1 + s)(1 + eps_lattice) - 1
            thr = (1.0 + thr) * (1.0 + eps_lattice) - 1.0
    total = max(1, ph.n_steps - int(math.ceil(ph.t_settle / ph.dt * (1.0 - 1e-12))) + 1)
    every = max(1, total // 100)

    def stop(meas: WindowMeasure, t: float):
        if thr is not None and meas.max > thr:
            return {"t": t, "reason": "eps", "eps_max": float(meas.max), "threshold": float(params.stop_eps),
                    "reference": params.stop_reference}
        if params.stop_u_err is None or meas.n < total / 2 or meas.n % every:
            return None
        f = min(1.0, meas.n / total)
        e1 = meas.u_err_so_far()
        bound = (2.0 * f - 1.0) * e1
        if bound > params.stop_u_err:
            return {"t": t, "reason": "u_err", "u_err_bound": float(bound), "threshold": float(params.stop_u_err),
                    "assumes": "the rest of the window is no further from (7) than the part seen"}
        return None

    return stop
