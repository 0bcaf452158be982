"""Verification of the c0 criterion by a weakly compressible SPH run in PySPH.

Plane Poiseuille flow on the paper's triangular lattice (see ``shared/method.md``):
rows ``y = l dy`` with ``dy = sqrt(3)/2 d``, x positions ``(j + (l mod 2)/2) d``,
fluid rows ``|l| <= N`` (half width ``B = N dy``), fixed wall rows beyond, periodic
in x over a whole number of ``d``. The run measures the compaction
``eps = rho/rho0 - 1`` of the interior fluid particles over (at least) one full
period ``T = d N^2 / U`` and the error of the velocity profile against
``u = U (1 - y^2/B^2)``.

The SPH model (PySPH class names in brackets):

* density by summation over the *current* positions, ``rho_i = sum_j m W_ij``
  [``SummationDensity``, fluid and wall, ghosts included (``real=False``)]; the run
  checks it against a direct numpy summation at the start and at the end;
* linear EOS ``P = c0^2 (rho - rho0)`` with the paper's cut-off ``P = 0`` for
  ``rho < rho0`` (``cutoff=False`` switches it off) [``C0LinearEOS``, defined here];
* momentum: ``-sum m (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij) grad W`` with Monaghan's
  artificial viscosity ``Pi_ij = -alpha c0 h (v.x)/(r^2 + 0.01 h^2) / rho_ij``
  (``beta = 0``) and the body force ``p`` in +x [``MomentumEquation``]. This is the
  usual symmetric form, not the paper's (12) ``(P_i + P_j)/rho_i`` form; the two
  agree to first order in the compaction;
* viscous term of Morris, Fox & Zhu (1997),
  ``4 nu m (x.grad W) v_ij / ((rho_i + rho_j)(r^2 + 0.01 h^2))`` [``LaminarViscosity``];
* walls: fixed (no stepper, ``u = 0``), density by summation and the same EOS;
* time integration: kick-drift-kick velocity Verlet with one force evaluation per
  step [``C0KDKIntegrator`` / ``C0KDKStep``, defined here], so that the density in
  the particle arrays after a step is the summation over the positions at the end
  of that step (PySPH's predictor-corrector integrators leave the mid-step one);
* fixed time step ``dt = min(0.25 h/(c0 + U), 0.125 h^2/nu)``, shortened so that a
  whole number of steps ends exactly at ``t_end``.

Default physics (documented in the result): ``nu = U B / Re`` with ``Re = 10`` and
``p = 2 nu U / B^2`` (9), so that the exact profile is steady; the fluid starts on
that profile; the measurement window is ``[t_settle, t_settle + T]`` with
``t_settle = max(0.1 T, 2 B / c0)`` (two acoustic crossings of the half channel).

PySPH is optional: this module imports without it, and the functions that need it
raise :class:`VerifyUnavailable`. PySPH generates and compiles Cython code for the
equations at run time; the build goes to a temporary directory that is removed
afterwards (or to ``build_dir`` if given, which the caller owns and may reuse to
skip the ~20 s compile of later runs). Nothing is printed and no other file is
written.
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
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "UNAVAILABLE_MESSAGE",
    "VerifyUnavailable",
    "pysph_available",
    "KERNELS",
    "kernel_w",
    "Particles",
    "build_particles",
    "summation_density",
    "lattice_density",
    "run_case",
]

UNAVAILABLE_MESSAGE = "PySPH is not installed: pip install 'c0tool[verify]'"

#: Relative tolerance for "on the support boundary" (closed support, r <= H).
_TOL = 1e-9


class VerifyUnavailable(RuntimeError):
    """PySPH, needed for the verification run, cannot be imported."""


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
        raise VerifyUnavailable(UNAVAILABLE_MESSAGE) from exc
    return pysph


# --------------------------------------------------------------------------- kernels
#: c0tool kernel name -> the PySPH kernel class used, its support R (in units of h)
#: and what it is. All three were checked against PySPH 1.0b2's source
#: (pysph/base/kernels.py) and against the formulas of method.md section 5.
KERNELS: dict[str, dict] = {
    "monaghan": {
        "pysph_class": "CubicSpline",
        "R": 2.0,
        "definition": "10/(7 pi h^2) * {1 - 3/2 q^2 + 3/4 q^3 on [0,1]; (2-q)^3/4 on (1,2]}"
        " = method (23) 15/(7 pi h^2) {2/3 - q^2 + q^3/2; (2-q)^3/6}",
    },
    "morris": {
        "pysph_class": "QuinticSpline",
        "R": 3.0,
        "definition": "7/(478 pi h^2) * {(3-q)^5 - 6(2-q)^5 + 15(1-q)^5; (3-q)^5 - 6(2-q)^5;"
        " (3-q)^5} on [0,1], (1,2], (2,3] = method (24)",
    },
    "wendland-c2": {
        "pysph_class": "WendlandQuintic",
        "R": 2.0,
        "definition": "7/(4 pi h^2) (1 - q/2)^4 (2q + 1) on [0,2]: PySPH's WendlandQuintic is"
        " the 2-D Wendland C2 kernel (its docstring: 'WendlandQuintic kernel(C2)';"
        " C4 is PySPH's WendlandQuinticC4)",
    },
}


def _kernel_info(kernel: str) -> dict:
    try:
        return KERNELS[kernel]
    except KeyError:
        raise ValueError(
            f"unknown kernel {kernel!r} for the PySPH run; available: {', '.join(KERNELS)}"
        ) from None


def kernel_w(kernel: str, r, h: float) -> np.ndarray:
    """W(r, h) in 2-D from c0tool's own kernel description (independent of PySPH)."""
    from .kernels import get_kernel

    _kernel_info(kernel)
    return get_kernel(kernel).W(r, h)


# --------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Particles:
    """The channel set-up (numpy only). Rows are indexed by l, y = l dy."""

    N: int
    k: float
    d: float
    rho0: float
    U: float
    R: float
    h: float  # smoothing length k d
    H: float  # support radius R h
    dy: float  # sqrt(3)/2 d
    B: float  # half width N dy
    m: float  # particle mass sqrt(3)/2 d^2 rho0
    ncols: int  # particles per row; period in x is L = ncols d
    L: float
    n_reach: int  # wall rows that can lie inside a fluid particle's support
    n_wall: int  # wall rows on each side (2 n_reach by default)
    interior_rows: int  # fluid rows |l| <= interior_rows hold no wall particle in support
    x_fluid: np.ndarray = field(repr=False)
    y_fluid: np.ndarray = field(repr=False)
    row_fluid: np.ndarray = field(repr=False)
    u_fluid: np.ndarray = field(repr=False)
    x_wall: np.ndarray = field(repr=False)
    y_wall: np.ndarray = field(repr=False)
    row_wall: np.ndarray = field(repr=False)

    @property
    def interior(self) -> np.ndarray:
        """Mask of the interior fluid particles (no wall particle in the support)."""
        return np.abs(self.row_fluid) <= self.interior_rows


def _rows(ls, ncols: int, d: float, dy: float):
    ls = np.asarray(list(ls), dtype=int)
    j = np.arange(ncols)
    x = (j[None, :] + (ls[:, None] % 2) / 2.0) * d
    y = np.broadcast_to((ls * dy)[:, None], x.shape)
    row = np.broadcast_to(ls[:, None], x.shape)
    return x.ravel().copy(), y.ravel().copy(), row.ravel().copy()


def build_particles(
    N: int,
    k: float,
    d: float,
    rho0: float,
    U: float,
    kernel_support_R: float,
    *,
    n_wall: int | None = None,
    ncols: int | None = None,
    start: str = "parabola",
) -> Particles:
    """The paper's channel: triangular lattice, fluid rows |l| <= N, wall rows beyond.

    ``n_reach`` is the number of wall rows that a fluid particle's support (radius
    H = R k d, closed) can reach, with one row of margin for motion in y:
    ``floor(H/dy) + 1``. ``n_wall`` defaults to ``2 n_reach``: the outer rows only
    complete the summation density of the inner wall rows. The period in x is
    ``ncols`` lattice spacings, at least ``ceil(2H/d) + 1`` (so L > 2H and a pair
    of particles interacts through at most one periodic image); every row is
    d-periodic, so the periodic images reproduce the infinite lattice exactly for
    any whole ``ncols`` and for any shift of whole rows. ``start`` is
    ``'parabola'`` (u = U (1 - y^2/B^2) in the fluid) or ``'rest'``.
    """
    N = int(N)
    if N < 1:
        raise ValueError("N must be >= 1")
    if not (k > 0 and d > 0 and rho0 > 0 and kernel_support_R > 0):
        raise ValueError("k, d, rho0 and R must be positive")
    if start not in ("parabola", "rest"):
        raise ValueError("start must be 'parabola' or 'rest'")
    dy = math.sqrt(3.0) / 2.0 * d
    h = k * d
    H = kernel_support_R * h
    B = N * dy
    n_reach = int(math.floor(H / dy * (1.0 + _TOL))) + 1
    n_wall = 2 * n_reach if n_wall is None else int(n_wall)
    if n_wall < n_reach:
        raise ValueError(f"n_wall = {n_wall} does not cover the kernel support ({n_reach} rows)")
    min_cols = int(math.ceil(2.0 * H / d * (1.0 - _TOL))) + 1
    ncols = min_cols if ncols is None else int(ncols)
    if ncols < min_cols:
        raise ValueError(f"ncols = {ncols} < {min_cols} = ceil(2H/d) + 1")
    # interior: the gap in y to the first wall row (N + 1) exceeds H
    interior_rows = N + 1 - int(math.floor(H / dy * (1.0 + _TOL))) - 1
    xf, yf, rf = _rows(range(-N, N + 1), ncols, d, dy)
    wall_ls = list(range(-N - n_wall, -N)) + list(range(N + 1, N + n_wall + 1))
    xw, yw, rw = _rows(wall_ls, ncols, d, dy)
    uf = U * (1.0 - (yf / B) ** 2) if start == "parabola" else np.zeros_like(yf)
    return Particles(
        N=N, k=k, d=d, rho0=rho0, U=U, R=kernel_support_R, h=h, H=H, dy=dy, B=B,
        m=math.sqrt(3.0) / 2.0 * d * d * rho0, ncols=ncols, L=ncols * d,
        n_reach=n_reach, n_wall=n_wall, interior_rows=interior_rows,
        x_fluid=xf, y_fluid=yf, row_fluid=rf, u_fluid=uf, x_wall=xw, y_wall=yw, row_wall=rw,
    )


def summation_density(x, y, xs, ys, m: float, kernel: str, h: float, L: float) -> np.ndarray:
    """rho_i = m sum_j W(|r_i - r_j|) with sources (xs, ys) periodic in x with period L.

    Direct numpy summation over the images x_j + k L, k in {-1, 0, 1} (enough for
    L >= H); the self term is included when the target is among the sources.
    """
    x = np.asarray(x, float)[:, None]
    y = np.asarray(y, float)[:, None]
    xs = np.asarray(xs, float)[None, :]
    ys = np.asarray(ys, float)[None, :]
    H = _kernel_info(kernel)["R"] * h
    if L < H:
        raise ValueError("period L must be at least the support radius H")
    dx = (xs - x + 0.5 * L) % L - 0.5 * L  # minimum image, in [-L/2, L/2)
    dyy = ys - y
    rho = np.zeros(x.shape[0])
    for shift in (-L, 0.0, L):
        rho += kernel_w(kernel, np.hypot(dx + shift, dyy), h).sum(axis=1)
    return m * rho


def lattice_density(kernel: str, k: float = 1.0, d: float = 1.0, rho0: float = 1.0) -> float:
    """Summation density of a particle of the infinite, undisturbed lattice."""
    H = _kernel_info(kernel)["R"] * k * d
    dy = math.sqrt(3.0) / 2.0 * d
    nl = int(math.ceil(H / dy)) + 1
    nj = int(math.ceil(H / d)) + 2
    ls = np.arange(-nl, nl + 1)
    js = np.arange(-nj, nj + 1)
    x = (js[None, :] + (ls[:, None] % 2) / 2.0) * d
    y = np.broadcast_to((ls * dy)[:, None], x.shape)
    r = np.hypot(x, y).ravel()
    m = math.sqrt(3.0) / 2.0 * d * d * rho0
    return float(m * kernel_w(kernel, r, k * d).sum())


# --------------------------------------------------------------------------- PySPH
@functools.lru_cache(maxsize=1)
def _pysph_classes():
    """The equation and integrator classes defined for this run (needs PySPH)."""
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


def _setup(parts: Particles, kernel: str, c0, alpha, nu, p, cutoff, build_dir_root):
    """Particle arrays, equations, NNPS and compiled integrator for one case."""
    from pysph.base import kernels as pk
    from pysph.base.nnps import DomainManager, LinkedListNNPS
    from pysph.base.utils import get_particle_array_wcsph
    from pysph.sph.acceleration_eval import make_acceleration_evals
    from pysph.sph.basic_equations import SummationDensity
    from pysph.sph.equation import Group
    from pysph.sph.sph_compiler import SPHCompiler
    from pysph.sph.wc.basic import MomentumEquation
    from pysph.sph.wc.viscosity import LaminarViscosity

    C0LinearEOS, C0KDKStep, C0KDKIntegrator = _pysph_classes()
    info = _kernel_info(kernel)
    nf, nw = parts.x_fluid.size, parts.x_wall.size
    fluid = get_particle_array_wcsph(
        name="fluid", x=parts.x_fluid, y=parts.y_fluid, u=parts.u_fluid,
        m=np.full(nf, parts.m), h=np.full(nf, parts.h), rho=np.full(nf, parts.rho0),
    )
    wall = get_particle_array_wcsph(
        name="wall", x=parts.x_wall, y=parts.y_wall,
        m=np.full(nw, parts.m), h=np.full(nw, parts.h), rho=np.full(nw, parts.rho0),
    )
    # original index, to follow particles through PySPH's re-ordering and ghosts
    fluid.add_property("idx0", type="int", data=np.arange(nf, dtype=np.int32))
    wall.add_property("idx0", type="int", data=np.arange(nw, dtype=np.int32))

    both = ["fluid", "wall"]
    equations = [
        Group(equations=[SummationDensity(dest="fluid", sources=both),
                         SummationDensity(dest="wall", sources=both)], real=False),
        Group(equations=[C0LinearEOS(dest="fluid", sources=None, rho0=parts.rho0, c0=c0,
                                     cutoff=cutoff),
                         C0LinearEOS(dest="wall", sources=None, rho0=parts.rho0, c0=c0,
                                     cutoff=cutoff)], real=False),
        Group(equations=[MomentumEquation(dest="fluid", sources=both, c0=c0, alpha=alpha,
                                          beta=0.0, gx=p),
                         LaminarViscosity(dest="fluid", sources=both, nu=nu)]),
    ]
    # PySPH names each Group from a process-wide counter ('Group_<n>') and puts the
    # name into the generated code, so a second case in the same process would get
    # a new code hash and be compiled again; the name is only a profiling label.
    for i, group in enumerate(equations):
        group.name = f"C0Group_{i}"
    kern = getattr(pk, info["pysph_class"])(dim=2)
    span = (parts.N + parts.n_wall + 2) * parts.dy
    domain = DomainManager(xmin=0.0, xmax=parts.L, ymin=-span, ymax=span, periodic_in_x=True)
    particles = [fluid, wall]
    nnps = LinkedListNNPS(dim=2, particles=particles, radius_scale=kern.radius_scale,
                          domain=domain, cache=True)
    integrator = C0KDKIntegrator(fluid=C0KDKStep())
    a_evals = make_acceleration_evals(particles, equations, kern, mode="serial")
    compiler = SPHCompiler(a_evals, integrator)
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        compiler.compile()
    for ae in a_evals:
        ae.set_nnps(nnps)
    integrator.set_nnps(nnps)
    names = {
        "density": "pysph.sph.basic_equations.SummationDensity (fluid, wall; real=False)",
        "eos": "C0LinearEOS (this module; pysph.sph.equation.Equation)",
        "momentum": "pysph.sph.wc.basic.MomentumEquation (beta=0, gx=p)",
        "viscosity": "pysph.sph.wc.viscosity.LaminarViscosity (Morris et al. 1997, eta=0.01)",
        "kernel": f"pysph.base.kernels.{info['pysph_class']}",
        "integrator": "C0KDKIntegrator/C0KDKStep (this module; velocity Verlet KDK)",
        "nnps": "pysph.base.nnps.LinkedListNNPS + DomainManager(periodic_in_x=True)",
    }
    return fluid, wall, nnps, integrator, names


def _real(pa, *props):
    """Copies of the real particles' properties, in original-index order."""
    vals = pa.get("idx0", *props, only_real_particles=True)
    idx = np.asarray(vals[0], dtype=int)
    order = np.argsort(idx)
    return [np.array(v, dtype=float)[order] for v in vals[1:]]


def run_case(
    kernel: str,
    c0: float,
    N: int = 8,
    k: float = 1.0,
    d: float = 1.0,
    U: float = 1.0,
    rho0: float = 1.0,
    alpha: float = 0.1,
    p: float | None = None,
    t_end: float | None = None,
    max_steps: int | None = None,
    *,
    nu: float | None = None,
    re: float = 10.0,
    t_settle: float | None = None,
    cutoff: bool = True,
    start: str = "parabola",
    n_wall: int | None = None,
    ncols: int | None = None,
    build_dir: str | os.PathLike | None = None,
    return_state: bool = False,
) -> dict:
    """Run the channel in PySPH and measure compaction and velocity error.

    Viscosity and driving force: if neither is given, ``nu = U B / re`` and
    ``p = 2 nu U / B^2`` (9); if one is given the other follows from (9); if both
    are given they are used as they are (the reference profile stays
    ``U (1 - y^2/B^2)``). ``t_settle`` defaults to ``max(0.1 T, 2 B / c0)`` and
    ``t_end`` to ``t_settle + T``; the measurement window is ``[t_settle, t_end]``
    (every step in it is a sample). ``max_steps`` caps the run (the result says
    so with ``truncated``). Compaction is measured on the interior fluid particles
    (no wall particle in the support for any shift of the rows); the velocity
    error on all fluid particles, from the velocity averaged over the window.
    Raises :class:`VerifyUnavailable` without PySPH.
    """
    t_wall0 = time.perf_counter()
    pysph = _require_pysph()
    info = _kernel_info(kernel)
    if not (c0 > 0 and U > 0):
        raise ValueError("c0 and U must be positive")
    parts = build_particles(N, k, d, rho0, U, info["R"], n_wall=n_wall, ncols=ncols,
                            start=start)
    B, h = parts.B, parts.h
    if nu is None and p is None:
        if not re > 0:
            raise ValueError("re must be positive")
        nu = U * B / re
        p = 2.0 * nu * U / B**2
        physics = f"nu = U B / Re with Re = {re:g}; p = 2 nu U / B^2 (9)"
    elif nu is None:
        nu = p * B**2 / (2.0 * U)
        physics = "p given; nu = p B^2 / (2 U) (9)"
    elif p is None:
        p = 2.0 * nu * U / B**2
        physics = "nu given; p = 2 nu U / B^2 (9)"
    else:
        physics = "p and nu given as they are"
    if not nu > 0:
        raise ValueError("nu must be positive")
    T = d * parts.N**2 / U
    if t_settle is None:
        t_settle = max(0.1 * T, 2.0 * B / c0)
    if t_end is None:
        t_end = t_settle + T
    if not t_end > 0:
        raise ValueError("t_end must be positive")
    dt_cfl = 0.25 * h / (c0 + U)
    dt_visc = 0.125 * h * h / nu
    dt_max = min(dt_cfl, dt_visc)
    n_steps = max(1, int(math.ceil(t_end / dt_max * (1.0 - 1e-12))))
    dt = t_end / n_steps
    truncated = False
    if max_steps is not None and n_steps > int(max_steps):
        n_steps = int(max_steps)
        truncated = True

    interior = parts.interior
    nf = parts.x_fluid.size
    ue_y = lambda y: U * (1.0 - (y / B) ** 2)  # noqa: E731

    with _build_root(build_dir):
        t_c0 = time.perf_counter()
        fluid, wall, nnps, integrator, names = _setup(parts, kernel, c0, alpha, nu, p,
                                                      cutoff, build_dir)
        compile_s = time.perf_counter() - t_c0

        def density_check():
            xf, yf, rf = _real(fluid, "x", "y", "rho")
            xw, yw, rw = _real(wall, "x", "y", "rho")
            xs, ys = np.concatenate([xf, xw]), np.concatenate([yf, yw])
            df = summation_density(xf, yf, xs, ys, parts.m, kernel, h, parts.L)
            dw = summation_density(xw, yw, xs, ys, parts.m, kernel, h, parts.L)
            inner = np.abs(parts.row_wall) <= parts.N + parts.n_reach
            return (float(np.max(np.abs(rf - df))), float(np.max(np.abs(rw - dw)[inner])), rf)

        t_r0 = time.perf_counter()
        nnps.update_domain()
        integrator.compute_accelerations()
        check0_f, check0_w, rho_init = density_check()
        eps_init = rho_init[interior] / rho0 - 1.0
        au0, = _real(fluid, "au")
        xw0, yw0 = _real(wall, "x", "y")

        n_int = int(interior.sum())
        acc = dict(n=0, abs_max=-1.0, abs_sum=0.0, max=-np.inf, min=np.inf, sum=0.0,
                   t_abs_max=float("nan"))
        u_sum = np.zeros(nf)
        y_sum = np.zeros(nf)
        stable = True
        t = 0.0
        steps = 0
        for step in range(1, n_steps + 1):
            integrator.step(t, dt)
            t = step * dt
            steps = step
            if t < t_settle - 1e-9 * dt:
                continue
            rho_f, u_f, y_f = _real(fluid, "rho", "u", "y")
            if not (np.all(np.isfinite(rho_f)) and np.all(np.isfinite(u_f))):
                stable = False
                break
            eps = rho_f[interior] / rho0 - 1.0
            a = np.abs(eps)
            amax = float(a.max())
            if amax > acc["abs_max"]:
                acc["abs_max"], acc["t_abs_max"] = amax, t
            acc["abs_sum"] += float(a.sum())
            acc["max"] = max(acc["max"], float(eps.max()))
            acc["min"] = min(acc["min"], float(eps.min()))
            acc["sum"] += float(eps.sum())
            acc["n"] += 1
            u_sum += u_f
            y_sum += y_f
        check1_f, check1_w, _ = density_check() if stable else (float("nan"),) * 3
        xf1, yf1, uf1, vf1, rhof1 = _real(fluid, "x", "y", "u", "v", "rho")
        xw1, yw1, uw1, vw1 = _real(wall, "x", "y", "u", "v")
        run_s = time.perf_counter() - t_r0
        m_fluid, = _real(fluid, "m")
        m_wall, = _real(wall, "m")

    ns = acc["n"]

    def profile_error(u, y, mask=slice(None)):
        u, y = u[mask], y[mask]
        ue = ue_y(y)
        return (float(np.sqrt(np.sum((u - ue) ** 2) / np.sum(ue**2))),
                float(np.max(np.abs(u - ue)) / U),
                float(np.sum(u) / np.sum(ue)))

    if ns > 0 and stable:
        l2, mx, q = profile_error(u_sum / ns, y_sum / ns)
        l2_int, mx_int, _ = profile_error(u_sum / ns, y_sum / ns, interior)
        # least-squares u = a - b y^2 over the interior: where the SPH flow puts its wall
        ym, um = y_sum[interior] / ns, u_sum[interior] / ns
        (fa, fb), *_ = np.linalg.lstsq(np.vstack([np.ones_like(ym), -ym**2]).T, um, rcond=None)
        b_eff = float(math.sqrt(fa / fb)) if fa > 0 and fb > 0 else float("nan")
        fit = {"u_max": float(fa), "B_eff": b_eff, "B_eff_over_dy": b_eff / parts.dy,
               "what": "window-mean u of the interior fitted by u_max (1 - y^2/B_eff^2)"}
    else:
        l2 = mx = q = l2_int = mx_int = float("nan")
        fit = None
    l2_end, mx_end, _ = profile_error(uf1, yf1) if stable else (float("nan"),) * 3
    dxw = (xw1 - xw0 + 0.5 * parts.L) % parts.L - 0.5 * parts.L
    result = {
        "kernel": kernel,
        "kernel_mapping": {"name": kernel, **info, "pysph_module": "pysph.base.kernels"},
        "pysph_version": getattr(pysph, "__version__", "unknown"),
        "compaction_max": acc["abs_max"] if ns else float("nan"),
        "compaction_mean": acc["abs_sum"] / (ns * n_int) if ns else float("nan"),
        "eps_max": acc["max"] if ns else float("nan"),
        "eps_min": acc["min"] if ns else float("nan"),
        "eps_mean": acc["sum"] / (ns * n_int) if ns else float("nan"),
        "t_compaction_max": acc["t_abs_max"],
        "eps_initial_min": float(eps_init.min()),
        "eps_initial_max": float(eps_init.max()),
        "eps_lattice": lattice_density(kernel, k, d, rho0) / rho0 - 1.0,
        "u_err_l2": l2,
        "u_err_max": mx,
        "flow_rate_ratio": q,
        "u_err_l2_interior": l2_int,
        "u_err_max_interior": mx_int,
        "profile_fit": fit,
        "u_err_l2_end": l2_end,
        "u_err_max_end": mx_end,
        "v_max_end": float(np.max(np.abs(vf1))),
        "au_initial_interior": (float(au0[interior].min()), float(au0[interior].max())),
        "steps": steps,
        "n_samples": ns,
        "truncated": truncated,
        "stable": stable,
        "t_final": steps * dt,
        "wall_time_s": time.perf_counter() - t_wall0,
        "compile_time_s": compile_s,
        "run_time_s": run_s,
        "density_check": {
            "fluid_start": check0_f, "wall_start": check0_w,
            "fluid_end": check1_f, "wall_end": check1_w,
            "what": "max |rho_PySPH - direct numpy summation over the current positions|"
                    " (wall: the rows that reach the fluid)",
        },
        "mass": {"expected": parts.m, "fluid": (float(m_fluid.min()), float(m_fluid.max())),
                 "wall": (float(m_wall.min()), float(m_wall.max()))},
        "wall_max_displacement": float(max(np.max(np.abs(dxw)), np.max(np.abs(yw1 - yw0)))),
        "wall_max_speed": float(np.max(np.hypot(uw1, vw1))),
        "params": {
            "N": parts.N, "k": k, "d": d, "U": U, "rho0": rho0, "c0": c0, "alpha": alpha,
            "beta": 0.0, "nu": nu, "p": p, "Re": U * B / nu, "physics": physics,
            "h": h, "H": parts.H, "B": B, "dy": parts.dy, "m": parts.m,
            "ncols": parts.ncols, "L": parts.L, "n_wall": parts.n_wall,
            "n_reach": parts.n_reach, "interior_rows": parts.interior_rows,
            "n_fluid": nf, "n_wall_particles": parts.x_wall.size, "n_interior": n_int,
            "T": T, "t_settle": t_settle, "t_end": t_end, "window": (t_settle, t_end),
            "dt": dt, "dt_cfl": dt_cfl, "dt_visc": dt_visc, "max_steps": max_steps,
            "eos": "P = c0^2 (rho - rho0)" + (", P = 0 for rho < rho0" if cutoff else ""),
            "cutoff": bool(cutoff), "start": start,
            "pressure_gradient": "m (P_i/rho_i^2 + P_j/rho_j^2) grad W (PySPH's symmetric"
                                 " form, not the paper's (12))",
            "artificial_viscosity": "-alpha c0 h (v.x)/(r^2 + 0.01 h^2) / rho_ij, beta = 0",
            "classes": names,
        },
    }
    if return_state:
        result["state"] = {"fluid": {"x": xf1, "y": yf1, "u": uf1, "v": vf1, "rho": rhof1,
                                     "row": parts.row_fluid.copy()},
                           "wall": {"x": xw1, "y": yw1, "u": uw1, "v": vw1}}
    return result
