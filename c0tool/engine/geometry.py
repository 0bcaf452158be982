"""The channel's particles on the paper's triangular lattice, and direct numpy sums over them.

Plane Poiseuille flow (see docs/method.md): rows y = l dy with dy = sqrt(3)/2 d
(:data:`c0tool.core.lattice.SQRT3_2`), x positions (j + (l mod 2)/2) d, half width
B = N dy; fluid rows |l| <= N - 1, fixed wall rows |l| >= N (row N lies on the wall,
where (7) gives u = 0), periodic in x over a whole number of d. Numpy only: PySPH is
not needed here, and the engine checks PySPH's density against :func:`summation_density`.

Units: any consistent set (the engine uses d = U = rho0 = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InputError
from ..core.kernels import SUPPORT_RTOL
from ..core.lattice import SQRT3_2, row_reach
from .kernelmap import kernel_info, kernel_w

__all__ = [
    "Particles",
    "build_particles",
    "min_columns",
    "default_columns",
    "particle_mass",
    "summation_density",
    "continuity_rate",
    "lattice_density",
    "lattice_viscous_factor",
]


@dataclass(frozen=True)
class Particles:
    """The channel set-up (numpy only). Rows are indexed by l, y = l dy (before jitter)."""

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
    m: float  # particle mass (sqrt(3)/2 d^2 rho0 unless another mass was asked for)
    ncols: int  # particles per row; period in x is L = ncols d
    L: float
    n_reach: int  # wall rows that can lie inside a fluid particle's support
    n_wall: int  # wall rows on each side (2 n_reach by default)
    interior_rows: int  # layers |l| <= interior_rows: support reaches no row beyond row N
    first_wall: int  # the wall rows are |l| >= first_wall (N, or N + 1 for wall_at_B=False)
    jitter: float  # random displacement amplitude of the fluid particles, fraction of d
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


def min_columns(H: float, d: float = 1.0) -> int:
    """Fewest particles per row, ceil(2H/d) + 1: then L > 2H, one periodic image per pair.

    >>> min_columns(2.0)
    5
    """
    return int(math.ceil(2.0 * H / d * (1.0 - SUPPORT_RTOL))) + 1


#: Reynolds numbers up to this keep the ideal lattice row-uniform (measured at Re = 10:
#: 5 and 10 columns agree to the last digit printed); above it, or from a jittered start,
#: the row symmetry breaks and the width matters (docs/engine-convergence.md)
ROW_UNIFORM_RE = 10.0


def default_columns(H: float, re: float | None, jitter: float, d: float = 1.0) -> int:
    """The engine's default periodic width, from the convergence check.

    The narrowest width (:func:`min_columns`) while the ideal lattice stays row-uniform
    (Re <= 10, no jitter); otherwise twice that and at least 10 columns: at Re = 100
    (monaghan, N = 16, c0 = 4.39 U) 5 columns gave max eps 0.77 %, 10 gave 1.96 % and
    20 gave 2.10 %, velocity error 13 %, 27 % and 27 %.

    >>> default_columns(2.0, 10.0, 0.0), default_columns(2.0, 100.0, 0.0), default_columns(3.0, 100.0, 0.0)
    (5, 10, 14)
    """
    lo = min_columns(H, d)
    if jitter == 0 and re is not None and re <= ROW_UNIFORM_RE:
        return lo
    return max(2 * lo, 10)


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
    jitter: float = 0.0,
    seed: int = 0,
    m: float | None = None,
) -> Particles:
    """The paper's channel: triangular lattice, fluid rows inside, fixed wall rows outside.

    Walls (``wall_at_B=True``, the default): the rows ``|l| >= N`` are fixed wall
    particles, the fluid rows are ``|l| <= N - 1``. Row N sits on the wall y = B,
    where (7) gives u = 0, and the paper's kinematics (16) hold it at rest, so it is
    a wall row. With zero-velocity wall particles the SPH flow puts its no-slip line
    on the first wall row: this layout puts it at y = +-B. ``wall_at_B=False`` is the
    literal reading "fluid rows |l| <= N, wall rows beyond", whose first wall row is
    at (N + 1) dy: its flow is that of a channel one row wider, kept only to show that.

    ``n_reach = floor(H/dy) + 1`` wall rows can lie in a fluid particle's support
    (radius H = R k d, closed, one row of margin for motion in y); ``n_wall`` defaults
    to ``2 n_reach`` (the outer rows complete the summation density of the inner
    wall rows). The period in x is ``ncols`` spacings, at least :func:`min_columns`.
    ``start``: ``'parabola'`` (u = U (1 - y^2/B^2), (7)) or ``'rest'``.

    ``jitter`` > 0 displaces every fluid particle by independent uniform random
    amounts in [-jitter d, jitter d] in x and in y (numpy ``default_rng(seed)``): a
    disordered, real-life start. Rows (and so the interior mask) keep their lattice
    index. ``m`` is the particle mass (default sqrt(3)/2 d^2 rho0, the paper's (11)).

    Interior layers are those of :func:`c0tool.core.lattice.is_interior`,
    ``|l| + row_reach(H/d) <= N``.
    """
    # longer than 60 lines and read better whole: the lattice, the walls and the start state are one construction whose arrays index each other
    N = int(N)
    if N < 2:
        raise InputError.about("layers", f"must be >= 2, got {N}")
    if not (k > 0 and d > 0 and rho0 > 0 and kernel_support_R > 0):
        raise InputError("k, d, rho0 and R must be positive")
    if start not in ("parabola", "rest"):
        raise InputError(f"start must be 'parabola' or 'rest', got {start!r}")
    if not (math.isfinite(jitter) and 0.0 <= jitter < 0.5):
        raise InputError.about("jitter", f"must be in [0, 0.5) (a fraction of d), got {jitter}")
    dy = SQRT3_2 * d
    h = k * d
    H = kernel_support_R * h
    B = N * dy
    n_reach = int(math.floor(H / dy * (1.0 + SUPPORT_RTOL))) + 1
    n_wall = 2 * n_reach if n_wall is None else int(n_wall)
    if n_wall < n_reach:
        raise InputError(f"n_wall = {n_wall} does not cover the kernel support ({n_reach} rows)")
    lo = min_columns(H, d)
    ncols = lo if ncols is None else int(ncols)
    if ncols < lo:
        raise InputError.about("ncols", f"{ncols} < {lo} = ceil(2H/d) + 1, the narrowest periodic width")
    interior_rows = N - row_reach(kernel_support_R * k)
    first_wall = N if wall_at_B else N + 1
    xf, yf, rf = _rows(range(-first_wall + 1, first_wall), ncols, d, dy)
    wall_ls = (list(range(-first_wall - n_wall + 1, -first_wall + 1))
               + list(range(first_wall, first_wall + n_wall)))
    xw, yw, rw = _rows(wall_ls, ncols, d, dy)
    if jitter > 0:
        rng = np.random.default_rng(seed)
        xf = (xf + rng.uniform(-jitter, jitter, xf.size) * d) % (ncols * d)
        yf = yf + rng.uniform(-jitter, jitter, yf.size) * d
    uf = U * (1.0 - (yf / B) ** 2) if start == "parabola" else np.zeros_like(yf)
    return Particles(
        N=N, k=k, d=d, rho0=rho0, U=U, R=kernel_support_R, h=h, H=H, dy=dy, B=B,
        m=SQRT3_2 * d * d * rho0 if m is None else float(m), ncols=ncols, L=ncols * d,
        n_reach=n_reach, n_wall=n_wall, interior_rows=interior_rows, first_wall=first_wall,
        jitter=float(jitter),
        x_fluid=xf, y_fluid=yf, row_fluid=rf, u_fluid=uf, x_wall=xw, y_wall=yw, row_wall=rw,
    )


def summation_density(x, y, xs, ys, m: float, kernel: str, h: float, L: float) -> np.ndarray:
    """rho_i = m sum_j W(|r_i - r_j|, h) with sources (xs, ys) periodic in x with period L.

    Direct numpy summation over the images x_j + k L, k in {-1, 0, 1} (enough for
    L >= H); the self term is included when the target is among the sources.
    """
    x = np.asarray(x, float)[:, None]
    y = np.asarray(y, float)[:, None]
    xs = np.asarray(xs, float)[None, :]
    ys = np.asarray(ys, float)[None, :]
    H = kernel_info(kernel)["R"] * h
    if L < H:
        raise InputError("period L must be at least the support radius H")
    dx = (xs - x + 0.5 * L) % L - 0.5 * L  # minimum image, in [-L/2, L/2)
    dyy = ys - y
    rho = np.zeros(x.shape[0])
    for shift in (-L, 0.0, L):
        rho += kernel_w(kernel, np.hypot(dx + shift, dyy), h).sum(axis=1)
    return m * rho


def continuity_rate(x, y, u, v, xs, ys, us, vs, m: float, kernel: str, h: float,
                    L: float) -> np.ndarray:
    """drho_i/dt = sum_j m (v_i - v_j) . grad_i W_ij: the continuity equation's right side.

    The form of PySPH's ``ContinuityEquation``, summed directly in numpy over the sources
    (xs, ys, us, vs), periodic in x with period L; the engine checks PySPH's ``arho``
    against it.
    """
    from ..core.kernels import get_kernel

    K = get_kernel(kernel)
    x, y, u, v = (np.asarray(a, float)[:, None] for a in (x, y, u, v))
    xs, ys, us, vs = (np.asarray(a, float)[None, :] for a in (xs, ys, us, vs))
    dx0 = (x - xs + 0.5 * L) % L - 0.5 * L  # x_i - x_j, minimum image
    dyy = y - ys
    out = np.zeros(x.shape[0])
    for shift in (-L, 0.0, L):
        dx = dx0 + shift
        r = np.hypot(dx, dyy)
        inside = (r > 0) & (r <= kernel_info(kernel)["R"] * h * (1 + SUPPORT_RTOL))
        rr = np.where(inside, r, 1.0)
        f = np.where(inside, K.dW(rr, h) / rr, 0.0)  # grad_i W = W'(r) (r_i - r_j) / r
        out += ((u - us) * dx * f + (v - vs) * dyy * f).sum(axis=1)
    return m * out


def lattice_density(kernel: str, k: float = 1.0, d: float = 1.0, rho0: float = 1.0) -> float:
    """Summation density of a particle of the infinite, undisturbed lattice, mass (11).

    rho = m sum_j W(r_j, k d) with m = sqrt(3)/2 d^2 rho0, i.e. rho0 (1 + eps_rho(0)).

    >>> round(lattice_density("monaghan") - 1, 6)   # Table 1, k = 1
    -0.00412
    """
    H = kernel_info(kernel)["R"] * k * d
    dy = SQRT3_2 * d
    nl = int(math.ceil(H / dy)) + 1
    nj = int(math.ceil(H / d)) + 2
    ls = np.arange(-nl, nl + 1)
    js = np.arange(-nj, nj + 1)
    x = (js[None, :] + (ls[:, None] % 2) / 2.0) * d
    y = np.broadcast_to((ls * dy)[:, None], x.shape)
    r = np.hypot(x, y).ravel()
    m = SQRT3_2 * d * d * rho0
    return float(m * kernel_w(kernel, r, k * d).sum())


def particle_mass(kernel: str, k: float, mass: str, d: float = 1.0, rho0: float = 1.0) -> float:
    """The particle mass of the engine's ``mass`` choice (see ``spec.MASS_CHOICES``).

    ``rho0``: m = sqrt(3)/2 d^2 rho0 (11), so the rest lattice sums to rho0 (1 + eps_rho(0));
    ``lattice``: m scaled by rho0 / lattice_density so the rest lattice sums to rho0.
    """
    m = SQRT3_2 * d * d * rho0
    if mass == "rho0":
        return m
    if mass == "lattice":
        return m * rho0 / lattice_density(kernel, k, d, rho0)
    raise InputError.about("mass", f"must be rho0 or lattice, got {mass!r}")


def lattice_viscous_factor(kernel: str, k: float = 1.0, n_shift: int = 512) -> float:
    """How much of the exact viscous force the engine's viscous term gives on the lattice.

    The Morris term of PySPH's ``LaminarViscosity``, ``sum_j 4 m (x_ij . grad W_ij) (u_i -
    u_j) / ((rho_i + rho_j)(r^2 + 0.01 h^2))``, applied to ``u = y^2`` at a particle of
    the infinite lattice with every density the lattice density, divided by the exact
    ``d2u/dy2 = 2``. Each row l != 0 is averaged over its shift in x over one d
    (``n_shift`` points, midpoint rule), since the rows slide past each other in the
    flow. A factor f < 1 makes the SPH steady flow faster than (7) by about 1/f - 1.
    """
    from ..core.kernels import get_kernel

    info = kernel_info(kernel)
    K = get_kernel(kernel)
    d, h = 1.0, float(k)
    H = info["R"] * h
    dy = SQRT3_2 * d
    rho = lattice_density(kernel, k, d, 1.0)
    m = SQRT3_2 * d * d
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
        inside = (r > 0) & (r <= H * (1 + SUPPORT_RTOL))
        rr = np.where(inside, r, 1.0)
        xdw = np.where(inside, rr * K.dW(rr, h), 0.0)  # x_ij . grad W = r W'(r)
        term = 4.0 * m * xdw * (0.0 - y * y) / ((2.0 * rho) * (rr * rr + 0.01 * h * h))
        total += float(term.sum(axis=1).mean())
    return total / 2.0
