"""Consistency of the SPH sums on the lattice: how far the discrete operators of the
paper are from the derivatives they stand for (a diagnostic for the report).

For a particle i in an interior layer with its neighbours j at (dx_j, dy_j) (units of d,
h = k d, volume per particle V = m / rho0 = (sqrt(3)/2) d^2, eq. 11):

    zeroth moment         M0      = V sum_j W(r_j)                         (11)   exact: 1
    gradient, f = x       G_x     = -(V) sum_j (f_i + f_j) W'(r_j) dx_j / r_j  (12)   exact: 1
    gradient, f = y       G_y     (the same with dy)                              exact: 1
    Laplacian, f = y^2    L_y     = Lf V sum_j (f_i - f_j) W'(r_j) / r_j  (14)   exact: 2
    Laplacian, f = x^2    L_x     (the same)                                      exact: 2

with Lf = 1 for (14) as printed (``seed``) and 2 for the Morris-Fox-Zhu form. The
particle sits at the origin (f_i = 0), and the self term is included in M0 only. Each
ratio SPH / exact is 1 for a perfectly consistent operator; the gradient ratio of (12)
is not 1 on a finite lattice (the lattice sum of dx^2 W'/r is not its integral), and
the printed (14) returns about half the Laplacian (docs/method.md sec. 7). All numbers are
dimensionless: every sum scales as d^-1 or d^-2 exactly as the exact derivative does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .assembly import LAPLACIAN_FACTOR, neighbours
from .errors import InputError
from .kernels import Kernel
from .lattice import SQRT3_2, interior_range, support_radius


@dataclass(frozen=True)
class Consistency:
    """Ratios SPH / exact for one kernel and arrangement (tau = t/T)."""

    kernel: str
    k: float
    tau: float
    layer: int
    neighbours: int
    zeroth: float
    grad_x: float
    grad_y: float
    lap_y_seed: float
    lap_y_morris: float
    lap_x_morris: float


def consistency(kernel: Kernel, k: float = 1.0, tau: float | Fraction = Fraction(0), N: int = 20,
                n: int | None = None) -> Consistency:
    """The ratios of :mod:`c0tool.core.consistency` for a particle of layer n (default: the
    first interior layer at least R rows from both walls) at time tau = t/T."""
    H = support_radius(kernel.R, k)
    interior = interior_range(N, H)
    if not interior:
        raise InputError(f"no interior layer for N = {N} with support R h = {H:g} d; increase {{0}}", "layers")
    if n is None:
        n = interior.start + (interior.stop - interior.start) // 2
    nb = neighbours(kernel, n, N, k, tau)
    V = SQRT3_2
    dx = np.array([b.dx for b in nb])
    dy = np.array([b.row * SQRT3_2 for b in nb])
    r = np.array([b.r for b in nb])
    dW_r = kernel.dW(r, k) / r
    m0 = V * (float(kernel.W(0.0, k)) + math.fsum(kernel.W(r, k)))
    gx = -V * math.fsum(dx * dx * dW_r)
    gy = -V * math.fsum(dy * dy * dW_r)
    # f = y^2 at the origin: f_i - f_j = -dy^2, so the sum of (14) is -V sum dy^2 W'/r, the
    # same sum as G_y (and for f = x^2 as G_x); the exact Laplacian is 2
    return Consistency(
        kernel=kernel.name, k=k, tau=float(tau), layer=n, neighbours=len(nb), zeroth=m0, grad_x=gx, grad_y=gy,
        lap_y_seed=LAPLACIAN_FACTOR["seed"] * gy / 2.0, lap_y_morris=LAPLACIAN_FACTOR["morris"] * gy / 2.0,
        lap_x_morris=LAPLACIAN_FACTOR["morris"] * gx / 2.0,
    )
