"""Exact closed forms (sympy) of eps_rho(0), eps_rho(T/2) and the mean over T at k = 1.

The numeric compaction (:mod:`c0tool.core.compaction`) reproduces the paper's Table 1 to
round-off; this module gives the same three numbers as exact expressions, so that a
disagreement with a printed value can be judged without any floating point (the
composite kernel's printed mean 0.029873 against the exact 0.029783, see
docs/method.md). With h = d (k = 1), m = (sqrt(3)/2) d^2 rho0 and W = sigma f(q)/d^2:

    eps_rho(tau) = (sqrt(3)/2) sigma sum_j f(r_ij(tau)/d) - 1                   (15)

At tau = 0 every row sits on the lattice; at tau = 1/2 row l is shifted by freq_l/2
(odd rows by d/2). Over a period a moving row sweeps its shift uniformly, so its mean
is the line integral int f(sqrt(x^2 + y_l^2)) dx (units of d) over the chord of the
support; a row at rest keeps its value.
"""

from __future__ import annotations

from dataclasses import dataclass

from .kernels import Kernel
from .lattice import interior_layers, layer_rows, row_reach, support_radius

__all__ = ["ExactCompaction", "exact_compaction"]


@dataclass(frozen=True)
class ExactCompaction:
    """eps_rho(0), eps_rho(T/2) and the mean over T as exact sympy expressions."""

    kernel: str
    layer: int
    eps_0: object
    eps_half: object
    eps_mean: object

    def as_dict(self, digits: int = 12) -> dict:
        """Each value as text (``"15*sqrt(3)/26 - 1"``) and as a float to ``digits``."""
        out = {"kernel": self.kernel, "layer": self.layer}
        for key in ("eps_0", "eps_half", "eps_mean"):
            expr = getattr(self, key)
            out[key] = {"exact": str(expr), "value": float(expr.evalf(digits + 5))}
        return out


def _sp():
    import sympy

    return sympy


def _row_value(K: Kernel, y2, offset, shift):
    """sum_j f(sqrt((j + offset + shift)^2 + y2)) over the closed support, exact."""
    sp = _sp()
    R = K.R_exact
    total = sp.Integer(0)
    x0 = offset + shift
    j_lo = int(sp.floor(-R - x0)) - 1
    for j in range(j_lo, -j_lo + 2):
        r2 = sp.nsimplify((j + x0) ** 2 + y2)
        if r2 <= R * R:
            total += K.W_exact(sp.sqrt(r2)) / K.sigma_exact
    return total


def _row_mean(K: Kernel, y2):
    """int f(sqrt(x^2 + y2)) dx over |x| <= sqrt(R^2 - y2), split where f changes piece."""
    sp = _sp()
    x = sp.Symbol("x", real=True)
    R = K.R_exact
    if y2 >= R * R:
        return sp.Integer(0)
    qs = [sp.Integer(0)] + [sp.nsimplify(b) for b in K.breakpoints] + [R]
    # the piece boundaries in q, mapped to x >= 0 on the chord at height sqrt(y2)
    edges = sorted({sp.sqrt(b * b - y2) if b * b > y2 else sp.Integer(0) for b in qs})
    total = sp.Integer(0)
    for a, b in zip(edges[:-1], edges[1:]):
        if a == b:
            continue
        mid_q = sp.sqrt(((a + b) / 2) ** 2 + y2)
        piece = K.piece_at(mid_q)
        total += 2 * sp.integrate(piece.subs(K.q, sp.sqrt(x * x + y2)), (x, a, b))
    return total


def exact_compaction(K: Kernel, layer: int | None = None, N: int = 20) -> ExactCompaction:
    """The exact eps_rho(0), eps_rho(T/2) and mean over T of an interior layer at k = 1.

    Parameters
    ----------
    K : Kernel
        A kernel whose pieces sympy can integrate along a row (polynomials in q do).
    layer : int, optional
        The interior layer n (default: the first interior layer >= 2, where no row is at
        rest relative to the particle other than its own).
    N : int
        Rows in the half channel.

    Examples
    --------
    >>> from c0tool.core.kernels import get_kernel
    >>> e = exact_compaction(get_kernel("composite"))
    >>> e.eps_0
    -1 + 15*sqrt(3)/26
    >>> round(float(e.eps_half), 6), round(float(e.eps_mean), 6)
    (0.059568, 0.029783)
    """
    sp = _sp()
    H = support_radius(K.R, 1.0)
    interior = interior_layers(N, H)
    # a layer n with 2n > the row reach has no neighbour row at rest (l = -2n), as the paper's
    # interior layers; layer 0 and 1 may have one, and then their mean differs
    n = next((m for m in interior if 2 * m > row_reach(H)), interior[-1]) if layer is None else layer
    rows = layer_rows(n, N, H)
    scale = sp.sqrt(3) / 2 * sp.nsimplify(sp.simplify(K.sigma_exact))
    at0 = athalf = mean = sp.Integer(0)
    for row in rows:
        y2 = sp.Rational(3, 4) * row.l ** 2
        off = sp.Rational(row.l % 2, 2)
        at0 += _row_value(K, y2, off, 0)
        athalf += _row_value(K, y2, off, sp.Rational(row.freq % 2, 2))
        mean += _row_mean(K, y2) if row.freq != 0 else _row_value(K, y2, off, 0)

    def tidy(v):
        return sp.simplify(sp.expand(scale * v)) - 1

    return ExactCompaction(K.name, n, tidy(at0), tidy(athalf), tidy(mean))
