"""Verification of the c0 criterion by a weakly compressible SPH run in PySPH.

Plane Poiseuille flow on the paper's triangular lattice (see ``shared/method.md``):
rows ``y = l dy`` with ``dy = sqrt(3)/2 d``, x positions ``(j + (l mod 2)/2) d``,
half width ``B = N dy``: fluid rows ``|l| <= N - 1``, fixed wall rows ``|l| >= N``
(row N lies on the wall, where (7) gives u = 0; see :func:`build_particles`), periodic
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
* walls: fixed (no stepper, ``u = 0``), density by summation and the same EOS; the
  first wall row is row N, at y = +-B, which is where the zero-velocity wall rows put
  the no-slip line of the SPH flow (measured: the fitted wall of the window-mean
  profile lies within a few hundredths of a row of it);
* time integration: kick-drift-kick velocity Verlet with one force evaluation per
  step [``C0KDKIntegrator`` / ``C0KDKStep``, defined here], so that the density in
  the particle arrays after a step is the summation over the positions at the end
  of that step (PySPH's predictor-corrector integrators leave the mid-step one);
* fixed time step ``dt = min(0.25 h/(c0 + U), 0.125 h^2/nu)``, shortened so that a
  whole number of steps ends exactly at ``t_end``.

Default physics (documented in the result): ``nu = U B / Re`` with ``Re = 10`` and
``p = 2 nu U / B^2`` (9), so that the exact profile is steady; the fluid starts on
that profile; the measurement window is ``[t_settle, t_settle + T]`` with
``t_settle = max(0.1 T, 2 B / c0, 3 tau)``: two acoustic crossings of the half channel
and three decay times ``tau = 4 B^2 / (pi^2 nu)`` of the slowest viscous mode, so that
the SPH flow has relaxed (to within e^-3 of its start) from the exact profile to its
own steady state before the measurement starts.

PySPH is optional: this module imports without it, and the functions that need it
raise :class:`VerifyUnavailable`. PySPH generates and compiles Cython code for the
equations at run time; the build goes to a temporary directory that is removed
afterwards (or to ``build_dir`` if given, which the caller owns and may reuse to
skip the ~20 s compile of later runs). :func:`run_case`, :func:`verify_case` and
:func:`sweep` return dicts; they print nothing and write no other file.

Above the engine: :func:`tool_c0` (the tool's c0 for the same problem, eq. 34),
:func:`verify_case` (one run and the plain statement about eps0), :func:`sweep`
(c0 = 0.5, 1, 2 x the tool's c0 and 10 U), :func:`save_sweep` (the only writer: the
results file ``verify.json`` and the plot ``verify_sweep.png``, each atomically) and
:func:`load_results` (the cached file, for the report).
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
    "lattice_viscous_factor",
    "run_case",
    "SWEEP_FACTORS",
    "tool_c0",
    "verify_case",
    "sweep",
    "save_sweep",
    "plot_sweep",
    "load_results",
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
    interior_rows: int  # layers |l| <= interior_rows: support reaches no row beyond row N
    first_wall: int  # the wall rows are |l| >= first_wall (N, or N + 1 for wall_at_B=False)
    x_fluid: np.ndarray = field(repr=False)
    y_fluid: np.ndarray = field(repr=False)
    row_fluid: np.ndarray = field(repr=False)
    u_fluid: np.ndarray = field(repr=False)
    x_wall: np.ndarray = field(repr=False)
    y_wall: np.ndarray = field(repr=False)
    row_wall: np.ndarray = field(repr=False)

    @property
    def interior(self) -> np.ndarray:
        """Mask of the interior fluid particles (their support reaches at most row N)."""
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
    wall_at_B: bool = True,
) -> Particles:
    """The paper's channel: triangular lattice, fluid rows inside, fixed wall rows outside.

    Walls (``wall_at_B=True``, the default): the rows ``|l| >= N`` are fixed wall
    particles, the fluid rows are ``|l| <= N - 1``. Row N sits on the wall y = B,
    where (7) gives u = 0, and the paper's kinematics (16) hold it at rest, so it is
    a wall row. With zero-velocity wall particles the SPH flow puts its no-slip line
    on the first wall row: this layout puts it at y = +-B. ``wall_at_B=False`` is the
    literal reading "fluid rows |l| <= N, wall rows beyond", whose first wall row is
    at (N + 1) dy: its flow is that of a channel one row wider (measured u_max about
    (1 + 1/N)^2 U, 27 % high at N = 8), kept only to show that.

    ``n_reach`` is the number of wall rows that a fluid particle's support (radius
    H = R k d, closed) can reach, with one row of margin for motion in y:
    ``floor(H/dy) + 1``. ``n_wall`` defaults to ``2 n_reach``: the outer rows only
    complete the summation density of the inner wall rows. The period in x is
    ``ncols`` lattice spacings, at least ``ceil(2H/d) + 1`` (so L > 2H and a pair
    of particles interacts through at most one periodic image); every row is
    d-periodic, so the periodic images reproduce the infinite lattice exactly for
    any whole ``ncols`` and for any shift of whole rows. ``start`` is
    ``'parabola'`` (u = U (1 - y^2/B^2) in the fluid) or ``'rest'``.

    Interior layers are those of :func:`c0tool.lattice.is_interior`, ``|l| +
    row_reach(H/d) <= N``: the support reaches no row beyond the wall row N, which
    is at rest as in the tool's compaction function.
    """
    from .lattice import row_reach

    N = int(N)
    if N < 2:
        raise ValueError("N must be >= 2")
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
    interior_rows = N - row_reach(kernel_support_R * k)
    first_wall = N if wall_at_B else N + 1
    xf, yf, rf = _rows(range(-first_wall + 1, first_wall), ncols, d, dy)
    wall_ls = (list(range(-first_wall - n_wall + 1, -first_wall + 1))
               + list(range(first_wall, first_wall + n_wall)))
    xw, yw, rw = _rows(wall_ls, ncols, d, dy)
    uf = U * (1.0 - (yf / B) ** 2) if start == "parabola" else np.zeros_like(yf)
    return Particles(
        N=N, k=k, d=d, rho0=rho0, U=U, R=kernel_support_R, h=h, H=H, dy=dy, B=B,
        m=math.sqrt(3.0) / 2.0 * d * d * rho0, ncols=ncols, L=ncols * d,
        n_reach=n_reach, n_wall=n_wall, interior_rows=interior_rows, first_wall=first_wall,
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


def lattice_viscous_factor(kernel: str, k: float = 1.0, n_shift: int = 512) -> float:
    """How much of the exact viscous force the engine's viscous term gives on the lattice.

    The Morris term of :class:`LaminarViscosity`, ``sum_j 4 m (x_ij . grad W_ij) (u_i -
    u_j) / ((rho_i + rho_j)(r^2 + 0.01 h^2))``, applied to ``u = y^2`` at a particle of
    the infinite lattice with every density the lattice density, divided by the exact
    ``d2u/dy2 = 2``. Each row l != 0 is averaged over its shift in x over one d
    (``n_shift`` points, midpoint rule), since the rows slide past each other in the
    flow. A factor f < 1 makes the SPH steady flow faster than (7) by about 1/f - 1.
    Numpy only (no PySPH).
    """
    from .kernels import get_kernel

    info = _kernel_info(kernel)
    K = get_kernel(kernel)
    d, h = 1.0, float(k)
    H = info["R"] * h
    dy = math.sqrt(3.0) / 2.0 * d
    rho = lattice_density(kernel, k, d, 1.0)
    m = math.sqrt(3.0) / 2.0 * d * d
    nl = int(math.floor(H / dy)) + 1
    js = np.arange(-int(math.ceil(H / d)) - 2, int(math.ceil(H / d)) + 3)
    total = 0.0
    for l in range(-nl, nl + 1):
        if l == 0:
            shifts = np.array([0.0])
        else:
            shifts = (np.arange(n_shift) + 0.5) / n_shift * d
        x = (js[None, :] + (l % 2) / 2.0) * d + shifts[:, None]
        y = l * dy
        r = np.hypot(x, y)
        inside = (r > 0) & (r <= H * (1 + _TOL))
        rr = np.where(inside, r, 1.0)
        xdw = np.where(inside, rr * K.dW(rr, h), 0.0)  # x_ij . grad W = r W'(r)
        term = 4.0 * m * xdw * (0.0 - y * y) / ((2.0 * rho) * (rr * rr + 0.01 * h * h))
        total += float(term.sum(axis=1).mean())
    return total / 2.0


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
    span = (parts.first_wall + parts.n_wall + 2) * parts.dy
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
    window: float | None = None,
    cutoff: bool = True,
    start: str = "parabola",
    n_wall: int | None = None,
    ncols: int | None = None,
    wall_at_B: bool = True,
    build_dir: str | os.PathLike | None = None,
    return_state: bool = False,
) -> dict:
    """Run the channel in PySPH and measure compaction and velocity error.

    Viscosity and driving force: if neither is given, ``nu = U B / re`` and
    ``p = 2 nu U / B^2`` (9); if one is given the other follows from (9); if both
    are given they are used as they are (the reference profile stays
    ``U (1 - y^2/B^2)``). ``t_settle`` defaults to ``max(0.1 T, 2 B / c0, 3 tau)``
    and ``t_end`` to ``t_settle + window`` (default ``window = T``); the measurement
    window is ``[t_settle, t_end]`` (every step in it is a sample). ``max_steps`` caps
    the run (the result says so with ``truncated``). Compaction is measured on the
    interior fluid particles (support reaching no row beyond the wall row N, for any
    shift of the rows); the velocity error on all fluid particles, from the velocity
    averaged over the window. ``wall_at_B=False`` gives the old layout (first wall
    row N + 1, see :func:`build_particles`). Raises :class:`VerifyUnavailable` without
    PySPH.
    """
    t_wall0 = time.perf_counter()
    pysph = _require_pysph()
    info = _kernel_info(kernel)
    if not (c0 > 0 and U > 0):
        raise ValueError("c0 and U must be positive")
    parts = build_particles(N, k, d, rho0, U, info["R"], n_wall=n_wall, ncols=ncols,
                            start=start, wall_at_B=wall_at_B)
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
    tau_visc = 4.0 * B * B / (math.pi**2 * nu)
    if t_settle is None:
        t_settle = max(0.1 * T, 2.0 * B / c0, 3.0 * tau_visc)
    if t_end is None:
        if window is not None and not window > 0:
            raise ValueError("window must be positive")
        t_end = t_settle + (T if window is None else window)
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
            inner = np.abs(parts.row_wall) < parts.first_wall + parts.n_reach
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
            # flow rate against (7), at the first and the last sample: has the flow settled?
            q_now = float(np.sum(u_f) / np.sum(ue_y(y_f)))
            if acc["n"] == 1:
                acc["q_first"] = q_now
            acc["q_last"] = q_now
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
        "flow_rate_drift": (acc["q_last"] - acc["q_first"]) if ns and stable else float("nan"),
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
            "wall_at_B": bool(wall_at_B), "first_wall_row": parts.first_wall,
            "n_reach": parts.n_reach, "interior_rows": parts.interior_rows,
            "n_fluid": nf, "n_wall_particles": parts.x_wall.size, "n_interior": n_int,
            "T": T, "tau_visc": tau_visc, "t_settle": t_settle, "t_end": t_end, "window": (t_settle, t_end),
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


# --------------------------------------------------------------------------- verification
#: multiples of the tool's c0 run by :func:`sweep` (the rule of thumb 10 U is added)
SWEEP_FACTORS = (0.5, 1.0, 2.0)
#: the rule of thumb (4): c0 = 10 U_max
RULE_OF_THUMB = 10.0
#: the schema tag of the results file
RESULTS_FORMAT = "c0tool-verify/1"
#: the Laplacian of the tool's c0 that matches the engine's viscous term: PySPH's
#: LaminarViscosity is the Morris-Fox-Zhu form, which has the factor 2
ENGINE_LAPLACIAN = "morris"


def _problem(kernel: str, N: int, re: float, k: float, d: float, U: float):
    """(nu, p, B) of the verification problem: nu = U B / Re, p = 2 nu U / B^2 (9)."""
    from .solve import driving_force

    if not (isinstance(N, int) and N >= 2):
        raise ValueError(f"--layers must be an integer >= 2, got {N}")
    if not (math.isfinite(re) and re > 0):
        raise ValueError(f"--re must be a positive finite number, got {re}")
    B = N * math.sqrt(3.0) / 2.0 * d
    nu = U * B / re
    p, nu, _ = driving_force(U, N, d, None, nu)  # the tool's own (9)
    return nu, p, B


def tool_c0(kernel: str, N: int, *, nu: float, k: float = 1.0, d: float = 1.0, U: float = 1.0,
            alpha: float = 0.1, eps0: float | None = None,
            laplacian: str = ENGINE_LAPLACIAN) -> dict:
    """The tool's c0 for the verification problem (c0tool.solve.solve, eq. 34), with the
    kinematic compaction function of its layer (eq. 15) for reference. Pure; no PySPH."""
    from .compaction import layer_stats
    from .kernels import get_kernel
    from .solve import Problem, solve

    _kernel_info(kernel)
    K = get_kernel(kernel)
    sol = solve(Problem(kernel=K, k=k, layers=N, d=d, U=U, nu=nu, alpha=alpha, eps0=eps0,
                        laplacian=laplacian), with_equation=False)
    st = layer_stats(K, sol.layer, N, float(k))
    return {
        "c0": sol.c0, "kappa": sol.kappa, "eps0": sol.eps0, "eps0_source": sol.eps0_source,
        "branch": sol.branch, "layer": sol.layer, "t_B": sol.t_B, "laplacian": sol.laplacian,
        "N": N, "k": k, "alpha": alpha, "U": U, "d": d, "p": sol.p, "nu": sol.nu,
        "kinematic": {"layer": sol.layer, "eps_0": st.eps_0, "eps_max": st.eps_max,
                      "eps_min": st.eps_min, "eps_mean": st.eps_mean,
                      "what": "eps_rho(t, n) of the tool's layer over T (15): the ideal lattice"
                              " motion (16), i.e. what an incompressible (c0 -> inf) flow gives"},
    }


def _verdict(eps_max: float, eps0: float, c0_label: str) -> tuple[bool, str]:
    within = bool(eps_max <= eps0)
    ratio = eps_max / eps0
    if within:
        text = (f"with {c0_label} the measured compaction stayed within eps0: "
                f"max(rho/rho0 - 1) = {eps_max:.3g} <= eps0 = {eps0:.3g} ({ratio:.2f} eps0)")
    else:
        text = (f"with {c0_label} the measured compaction did NOT stay within eps0: "
                f"max(rho/rho0 - 1) = {eps_max:.3g} > eps0 = {eps0:.3g} ({ratio:.2f} eps0)")
    return within, text


def verify_case(
    kernel: str,
    *,
    c0: float | None = None,
    c0_rule: str = "tool",
    eps0: float | None = None,
    N: int = 8,
    re: float = 10.0,
    alpha: float = 0.1,
    k: float = 1.0,
    window: float | None = None,
    laplacian: str = ENGINE_LAPLACIAN,
    build_dir: str | os.PathLike | None = None,
    _tool: dict | None = None,
) -> dict:
    """One verification run: the tool's c0 for the problem, the PySPH run with the chosen
    c0 (``c0`` as given, else ``c0_rule`` 'tool' or '10U'), and the measured compaction
    against eps0. Units d = U = rho0 = 1.

    The SPH problem and the tool's problem are the same: N rows (B = N sqrt(3)/2 d),
    nu = U B / re, p = 2 nu U / B^2 (9), alpha, k, and the Morris Laplacian (the
    engine's viscous term). The verdict compares the largest measured compaction
    max(rho/rho0 - 1) of the interior particles over the window with eps0 (the allowed
    compaction is a bound on compression: with the cut-off EOS (13) rho < rho0 carries
    no pressure, and the undisturbed lattice itself has rho/rho0 - 1 = eps(0) < 0).
    """
    if c0_rule not in ("tool", "10U"):
        raise ValueError(f"--c0-rule must be tool or 10U, got {c0_rule!r}")
    if c0 is not None and not (math.isfinite(c0) and c0 > 0):
        raise ValueError(f"--c0 must be a positive finite number, got {c0}")
    if not (math.isfinite(alpha) and alpha >= 0):
        raise ValueError(f"--alpha must be a finite number >= 0, got {alpha}")
    if window is not None and not (math.isfinite(window) and window > 0):
        raise ValueError(f"--time must be a positive finite number, got {window}")
    U, d = 1.0, 1.0
    nu, p, B = _problem(kernel, N, re, k, d, U)
    tool = _tool or tool_c0(kernel, N, nu=nu, k=k, d=d, U=U, alpha=alpha, eps0=eps0,
                            laplacian=laplacian)
    if c0 is not None:
        c0_used, source = float(c0), "given --c0"
    elif c0_rule == "10U":
        c0_used, source = RULE_OF_THUMB * U, "rule of thumb c0 = 10 U (4)"
    else:
        if tool["c0"] is None:
            raise ValueError("the tool needs no c0 > 0 for this problem (no imbalance): give --c0")
        c0_used, source = tool["c0"], "the tool's c0 (34)"
    res = run_case(kernel, c0_used, N=N, k=k, d=d, U=U, alpha=alpha, nu=nu, p=p,
                   window=window, build_dir=build_dir)
    e0 = tool["eps0"]
    label = f"c0 = {c0_used:.4g} U"
    if tool["c0"]:
        label += f" ({c0_used / tool['c0']:.3g} x the tool's c0)"
    within, verdict = _verdict(res["eps_max"], e0, label)
    par = res["params"]
    window_len = par["t_end"] - par["t_settle"]
    notes = []
    if window_len < par["T"] * (1 - 1e-9):
        notes.append(f"the window {window_len:.4g} is shorter than one period T = {par['T']:.4g}:"
                     " the compaction is not sampled over a whole period")
    if res["truncated"] or not res["stable"]:
        notes.append("the run did not complete (truncated or unstable): the numbers are partial")
    return {
        "kernel": kernel,
        "c0": c0_used,
        "c0_source": source,
        "c0_over_U": c0_used / U,
        "c0_over_tool": (c0_used / tool["c0"]) if tool["c0"] else None,
        "eps0": e0,
        "within_eps0": within,
        "verdict": verdict,
        "problem": {"N": N, "k": k, "alpha": alpha, "Re": re, "nu": nu, "p": p, "B": B,
                    "U": U, "d": d, "rho0": 1.0, "laplacian": laplacian,
                    "T": par["T"], "window": par["window"], "t_settle": par["t_settle"],
                    "dt": par["dt"]},
        "tool": tool,
        "measured": {
            "compaction_max": res["compaction_max"], "compaction_mean": res["compaction_mean"],
            "eps_max": res["eps_max"], "eps_min": res["eps_min"], "eps_mean": res["eps_mean"],
            "u_err_l2": res["u_err_l2"], "u_err_max": res["u_err_max"],
            "flow_rate_ratio": res["flow_rate_ratio"], "flow_rate_drift": res["flow_rate_drift"],
            "B_eff_over_B": (res["profile_fit"]["B_eff"] / B) if res["profile_fit"] else None,
            "steps": res["steps"], "run_time_s": res["run_time_s"],
            "compile_time_s": res["compile_time_s"], "wall_time_s": res["wall_time_s"],
        },
        "definitions": {
            "compaction_max": "max over the window and the interior particles of |rho/rho0 - 1|",
            "compaction_mean": "mean over the window and the interior particles of |rho/rho0 - 1|",
            "eps_max": "max of rho/rho0 - 1 (signed): compared with eps0",
            "u_err_l2": "||u_mean - u_(7)||_2 / ||u_(7)||_2 over all fluid particles, u_mean the"
                        " window-mean velocity, u_(7) = U (1 - y^2/B^2)",
            "u_err_max": "max |u_mean - u_(7)| / U",
            "flow_rate_drift": "sum u / sum u_(7) at the last minus at the first sample of the window",
            "run_time_s": "wall time of the time-stepping loop (with the per-step measurement);"
                          " compile_time_s is PySPH's code generation and build",
        },
        "viscous_lattice_factor": lattice_viscous_factor(kernel, k),
        "notes": notes,
        "run": _jsonable({k: v for k, v in res.items() if k != "state"}),
    }


def sweep(
    kernel: str,
    *,
    factors=SWEEP_FACTORS,
    eps0: float | None = None,
    N: int = 8,
    re: float = 10.0,
    alpha: float = 0.1,
    k: float = 1.0,
    window: float | None = None,
    laplacian: str = ENGINE_LAPLACIAN,
    build_dir: str | os.PathLike | None = None,
    step=None,
) -> dict:
    """The same case for c0 = f x the tool's c0 (f in ``factors``) and c0 = 10 U.

    ``step(description)`` is called before each of the len(factors) + 1 runs.

    Cost is reported as steps and as the time-stepping wall time, both also as ratios
    to the 10 U run of the same sweep (measured in the same process, one after the
    other; the machine is shared, so only the ratios are comparable between sweeps).
    """
    U, d = 1.0, 1.0
    nu, _, _ = _problem(kernel, N, re, k, d, U)
    tool = tool_c0(kernel, N, nu=nu, k=k, d=d, U=U, alpha=alpha, eps0=eps0, laplacian=laplacian)
    if tool["c0"] is None:
        raise ValueError("the tool needs no c0 > 0 for this problem (no imbalance): nothing to sweep")
    common = dict(eps0=eps0, N=N, re=re, alpha=alpha, k=k, window=window, laplacian=laplacian,
                  build_dir=build_dir, _tool=tool)
    cases = []
    with _shared_build(build_dir) as bd:
        common["build_dir"] = bd
        step = step or (lambda description: None)
        step(f"{kernel}: c0 = 10 U")
        baseline = verify_case(kernel, c0_rule="10U", **common)
        baseline["label"] = "10 U"
        for f in factors:
            step(f"{kernel}: c0 = {f:g} x tool")
            case = verify_case(kernel, c0=float(f) * tool["c0"], **common)
            case["label"] = f"{f:g} x tool"
            cases.append(case)
    cases.append(baseline)
    b_steps = baseline["measured"]["steps"]
    b_time = baseline["measured"]["run_time_s"]
    rows = []
    for c in cases:
        m = c["measured"]
        rows.append({
            "label": c["label"], "c0": c["c0"], "c0_over_U": c["c0_over_U"],
            "c0_over_tool": c["c0_over_tool"],
            "compaction_max": m["compaction_max"], "compaction_mean": m["compaction_mean"],
            "eps_max": m["eps_max"], "eps_max_over_eps0": m["eps_max"] / c["eps0"],
            "within_eps0": c["within_eps0"], "u_err_l2": m["u_err_l2"],
            "u_err_max": m["u_err_max"], "flow_rate_ratio": m["flow_rate_ratio"],
            "flow_rate_drift": m["flow_rate_drift"],
            "dt": c["problem"]["dt"], "t_settle": c["problem"]["t_settle"],
            "steps": m["steps"], "steps_vs_10U": m["steps"] / b_steps,
            "run_time_s": m["run_time_s"], "time_vs_10U": m["run_time_s"] / b_time,
        })
    # the plain statement is the one for the tool's own c0 (factor 1), if it was run
    at_tool = next((c for c in cases if c["label"] == "1 x tool"), None)
    return {
        "kernel": kernel,
        "problem": cases[0]["problem"],
        "tool": tool,
        "eps0": tool["eps0"],
        "rows": rows,
        "verdict": at_tool["verdict"] if at_tool else None,
        "within_eps0": at_tool["within_eps0"] if at_tool else None,
        "viscous_lattice_factor": cases[0]["viscous_lattice_factor"],
        "definitions": cases[0]["definitions"],
        "cases": cases,
    }


@contextlib.contextmanager
def _shared_build(build_dir):
    """One PySPH build directory for the runs of a sweep (one compile, not four)."""
    if build_dir is not None:
        yield build_dir
        return
    tmp = tempfile.mkdtemp(prefix="c0tool-pysph-sweep-")
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _jsonable(obj):
    """obj with tuples as lists, numpy scalars as Python numbers and NaN/inf as None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    return obj


# --------------------------------------------------------------------------- results files
def results_document(sweeps: list[dict], command: str) -> dict:
    """The results file's content: the sweeps with the command that made them."""
    import datetime

    try:
        import pysph

        version = getattr(pysph, "__version__", "unknown")
    except ImportError:  # pragma: no cover - a sweep needs PySPH
        version = None
    return _jsonable({
        "format": RESULTS_FORMAT,
        "command": command,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "pysph_version": version,
        "sweeps": sweeps,
    })


def _atomic_write_bytes(path, data: bytes) -> None:
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        umask = os.umask(0)  # mkstemp makes the file 0600; give it the usual mode
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def plot_sweep(doc: dict) -> bytes:
    """PNG of compaction and velocity error against cost (steps, loop wall time) per kernel."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(10, 7.5))
    axes = fig.subplots(2, 2)
    for sw in doc["sweeps"]:
        rows = sorted(sw["rows"], key=lambda r: r["c0"])  # the line runs in the order of c0
        for j, (cost, xlabel) in enumerate((("steps", "time steps"),
                                            ("time_vs_10U", "loop wall time / that of 10 U"))):
            xs = [r[cost] for r in rows]
            for i, (key, ylabel) in enumerate((("eps_max", "max(rho/rho0 - 1), interior"),
                                               ("u_err_l2", "velocity error vs (7), rel. L2"))):
                ax = axes[i][j]
                ys = [r[key] for r in rows]
                (line,) = ax.plot(xs, ys, "o-", label=sw["kernel"])
                for x, y, r in zip(xs, ys, rows):
                    ax.annotate(r["label"], (x, y), textcoords="offset points", xytext=(4, 4),
                                fontsize=7)
                if key == "eps_max":
                    ax.axhline(sw["eps0"], color=line.get_color(), ls="--", lw=0.8,
                               label=f"eps0 ({sw['kernel']})")
                if key == "eps_max":  # eps0 differs by orders of magnitude between kernels
                    ax.set_yscale("log")
                    ax.yaxis.set_minor_formatter(NullFormatter())
                ax.set_xlabel(xlabel)
                ax.set_ylabel(ylabel)
                ax.grid(True, which="both", alpha=0.3)
    for ax in axes.flat:  # from zero, with room for the labels on the right
        ax.set_xlim(0, ax.get_xlim()[1] * 1.1)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("PySPH Poiseuille channel: compaction and velocity error against cost\n"
                 "(points: c0 = 0.5, 1, 2 x the tool's c0 and 10 U; dashed: eps0)", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})  # same data, same bytes
    return buf.getvalue()


def save_sweep(doc: dict, out_dir) -> tuple[str, str]:
    """Write ``verify.json`` and ``verify_sweep.png`` into out_dir (each atomically)."""
    import json

    json_path = os.path.join(os.fspath(out_dir), "verify.json")
    png_path = os.path.join(os.fspath(out_dir), "verify_sweep.png")
    text = json.dumps(_jsonable(doc), indent=1, allow_nan=False) + "\n"
    png = plot_sweep(doc)
    _atomic_write_bytes(png_path, png)
    _atomic_write_bytes(json_path, text.encode("utf-8"))
    return json_path, png_path


def load_results(path) -> dict | None:
    """The cached sweep results for the report: None if the file is absent.

    Raises ValueError (naming the file) if it is not a results file of this format.
    """
    import json

    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        return None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(doc, dict) or doc.get("format") != RESULTS_FORMAT:
        raise ValueError(f"{path}: not a c0tool verify results file (format {RESULTS_FORMAT!r})")
    sweeps = doc.get("sweeps")
    if not isinstance(sweeps, list) or not sweeps:
        raise ValueError(f"{path}: no sweeps in the results file")
    need = ("kernel", "eps0", "rows", "problem", "tool")
    row_need = ("label", "c0", "compaction_max", "compaction_mean", "eps_max", "u_err_l2",
                "steps", "run_time_s", "within_eps0")
    for i, sw in enumerate(sweeps):
        if not isinstance(sw, dict) or any(k not in sw for k in need):
            raise ValueError(f"{path}: sweep {i} lacks one of {', '.join(need)}")
        if not isinstance(sw["rows"], list) or not sw["rows"]:
            raise ValueError(f"{path}: sweep {i} has no rows")
        for r in sw["rows"]:
            if not isinstance(r, dict) or any(k not in r for k in row_need):
                raise ValueError(f"{path}: a row of sweep {i} lacks one of {', '.join(row_need)}")
    return doc
