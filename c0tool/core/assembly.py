"""Assembly of the SPH x-force on a particle in the two arrangements A and B (paper sec. 4).

A particle i of layer n sees its neighbours j (r_ij <= H, self excluded) at relative
positions (dx_j, dy_j) = (x_j - x_i, y_j - y_i) with row frequencies c_j (so that
u_j - u_i = (U / N^2) c_j, see :mod:`c0tool.core.lattice`). Dividing every sum by the mass m,
the three lattice sums the force needs are

    S2  = sum_j dx_j^2 W'(r_j) / r_j                     pressure gradient (12)
    SV  = sum_j c_j W'(r_j) / r_j                        viscous term (14)
    SAV = sum_{j: c_j dx_j < 0} c_j dx_j^2 W'(r_j) / r_j^3   artificial viscosity (31)

(W' = dW/dr < 0 inside the support). With the external pressure field (26) in A and
the field plus the reaction of the equation of state to the compaction eps0 in B (27),

    F_A / m = -p S2_A - L (p dy^2 / 2) SV_A - alpha c0 h (U/N^2) SAV_A
    F_B / m = -(p + c0^2 e(eps0) / d) S2_B / (1 + eps0) - L (p dy^2 / 2) SV_B / (1 + eps0)
              - alpha c0 h (U/N^2) SAV_B

where dy = (sqrt(3)/2) d, mu / rho0 = p B^2 / (2U) = p N^2 dy^2 / (2U), and L = 1 for the
Laplacian (14) as printed (``seed``) or 2 with the Morris-Fox-Zhu factor (``morris``).
Arrangement A is the natural lattice at density rho0; B the arrangement of maximal
compaction at density rho0 (1 + eps0), neighbours included. Then

    F_A - F_B = c - b c0 - a c0^2,
    a = -e S2_B / (d (1 + eps0)),  b = alpha h (U/N^2) (SAV_A - SAV_B),
    c = -p S2_A - L (p dy^2/2) SV_A + [p S2_B + L (p dy^2/2) SV_B] / (1 + eps0).

For R = 1 and k = 1 this is term by term the paper's eq. (34) (see docs/method.md sec. 4).
The sums are built here two ways: numerically, by a loop over the neighbours, and as
exact sympy expressions grouped by distance with W'(r) left as a symbol (only where
the arrangement is exact, i.e. t/T rational).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from fractions import Fraction

import numpy as np

from .errors import InputError
from .kernels import SUPPORT_RTOL, Kernel
from .lattice import SQRT3_2, layer_rows, support_radius


class Laplacian(str, Enum):
    """The viscous Laplacian (14): ``seed`` as printed (no factor 2), ``morris`` with the
    Morris-Fox-Zhu factor 2. The command line offers exactly these choices."""

    SEED = "seed"
    MORRIS = "morris"


#: the factor L of the viscous term, by Laplacian
LAPLACIAN_FACTOR = {Laplacian.SEED.value: 1, Laplacian.MORRIS.value: 2}


def laplacian_name(value) -> str:
    """The Laplacian's name as a plain string, the one check of the choice (InputError if unknown).

    >>> laplacian_name(Laplacian.MORRIS), laplacian_name("seed")
    ('morris', 'seed')
    """
    try:
        return Laplacian(value).value
    except ValueError:
        raise InputError.about("laplacian", f"must be seed or morris, got {value!r}") from None


@dataclass(frozen=True)
class Neighbour:
    """One neighbour j of the particle, lengths in units of d.

    ``dx_exact`` and ``r2_exact`` are exact fractions when the arrangement is exact
    (tau rational), else None; dy = l sqrt(3)/2 and dy^2 = 3 l^2 / 4.
    """

    row: int
    freq: int
    dx: float
    r: float
    dx_exact: Fraction | None = None
    r2_exact: Fraction | None = None


def neighbours(kernel: Kernel, n: int, N: int, k: float, tau: float | Fraction) -> list[Neighbour]:
    """The neighbours r_ij <= H (closed support, self excluded) at time tau = t/T.

    Pass tau as a ``Fraction`` (e.g. Fraction(1, 2)) to get exact positions.
    """
    H = support_radius(kernel.R, k)
    limit2 = H * H * (1 + 2 * SUPPORT_RTOL)
    exact = isinstance(tau, (Fraction, int))
    out = []
    for row in layer_rows(n, N, H):
        if exact:
            shift = (Fraction(row.freq) * Fraction(tau)) % 1
            base = Fraction(row.offset) + shift
        else:
            base = row.offset + float(np.mod(row.freq * float(tau), 1.0))
        X = math.sqrt(max(limit2 - row.y2, 0.0))
        for j in range(math.floor(-X - float(base)) - 1, math.ceil(X - float(base)) + 2):
            dx = base + j
            r2 = dx * dx + (Fraction(3 * row.l * row.l, 4) if exact else row.y2)
            if float(r2) > limit2 or r2 == 0:
                continue
            out.append(Neighbour(row=row.l, freq=row.freq, dx=float(dx), r=math.sqrt(float(r2)),
                                 dx_exact=dx if exact else None, r2_exact=r2 if exact else None))
    return out


@dataclass(frozen=True)
class LatticeSums:
    """S2, SV, SAV of one arrangement (d = 1, h = k; W' in units of 1/d^3)."""

    S2: float
    SV: float
    SAV: float
    count: int


def lattice_sums(kernel: Kernel, k: float, nbrs: list[Neighbour]) -> LatticeSums:
    """The three sums over the neighbours (d = 1), grouped by distance.

    Neighbours at the same distance share W'(r)/r, so their weights (dx^2, c, c dx^2) are
    added first, exactly where the arrangement is exact. This matters: the frequencies c_j
    grow with the layer (|c| ~ 2 n l) while the viscous sum SV of a symmetric
    arrangement does not, so summing c_j W'/r term by term would lose digits in
    proportion to n; grouped, SV is the same to the last bit in every interior layer.
    """
    if not nbrs:
        return LatticeSums(0.0, 0.0, 0.0, 0)
    groups: dict = {}
    for b in nbrs:
        key = b.r2_exact if b.r2_exact is not None else b.r
        g = groups.setdefault(key, [b.r, 0, 0, 0])
        dx2 = b.dx_exact * b.dx_exact if b.dx_exact is not None else b.dx * b.dx
        g[1] += dx2
        g[2] += b.freq
        if b.freq * b.dx < 0:
            g[3] += b.freq * dx2
    r = np.array([g[0] for g in groups.values()])
    w2 = np.array([float(g[1]) for g in groups.values()])
    wv = np.array([float(g[2]) for g in groups.values()])
    wav = np.array([float(g[3]) for g in groups.values()])
    if not kernel.polynomial and all(isinstance(key, Fraction) for key in groups):
        # a lambdified shape has only absolute accuracy: where W' vanishes at a lattice
        # distance (sin(2 pi q^2) at q^2 = 1, 3, 4, 7, ...) the double sum would be round-off
        # whose sign then decides the branch; the exact distances give the exact zeros
        dW = kernel.sigma / k**3 * np.array([_exact_df(kernel, key, k) for key in groups])
    else:
        dW = kernel.sigma / k**3 * kernel.df(r / k)
    return LatticeSums(
        S2=math.fsum(w2 * dW / r), SV=math.fsum(wv * dW / r), SAV=math.fsum(wav * dW / r**3), count=len(nbrs)
    )


def _exact_df(kernel: Kernel, r2: Fraction, k: float) -> float:
    """f'(r/k) at the exact distance r = sqrt(r2) (units of d), by sympy to 30 digits;
    one-sided from inside at the support edge, as the numeric form."""
    import sympy as sp

    q = sp.sqrt(sp.Rational(r2.numerator, r2.denominator)) / sp.Rational(k)
    q = sp.Min(q, kernel.R_exact)
    return float(sp.re(kernel.dshape.subs(kernel.q, q).evalf(30)))


@dataclass(frozen=True)
class Coefficients:
    """F_A - F_B = c - b c0 - a c0^2 (per unit mass: the sums are divided by m)."""

    a: float
    b: float
    c: float
    A: LatticeSums
    B: LatticeSums
    scale: float  # the size of the largest term in c, for round-off judgements


def eos_reaction(eps0, gamma: float):
    """e(eps0) = ((1 + eps0)^gamma - 1) / gamma (= eps0 for gamma = 1), without cancellation;
    eps0 a number or a numpy array."""
    if gamma == 1:
        return eps0
    if isinstance(eps0, np.ndarray):
        return np.expm1(gamma * np.log1p(eps0)) / gamma
    return math.expm1(gamma * math.log1p(eps0)) / gamma


def _coefficient_terms(A: LatticeSums, B: LatticeSums, *, eps0, gamma, alpha, U, N, d, p, k, laplacian):
    """a, b and the four terms of c (numbers or numpy arrays that broadcast together)."""
    L = LAPLACIAN_FACTOR[laplacian]
    e = eos_reaction(eps0, gamma)
    # the sums were computed with d = 1; W' scales as 1/d^3, so S2 ~ 1/d^2, SV, SAV ~ 1/d^4
    S2A, SVA, SAVA = A.S2 / d**2, A.SV / d**4, A.SAV / d**4
    S2B, SVB, SAVB = B.S2 / d**2, B.SV / d**4, B.SAV / d**4
    dy2 = (SQRT3_2 * d) ** 2
    h = k * d
    a = -e * S2B / (d * (1 + eps0))
    b = alpha * h * (U / N**2) * (SAVA - SAVB)
    terms = [-p * S2A, -L * p * dy2 / 2 * SVA, p * S2B / (1 + eps0), L * p * dy2 / 2 * SVB / (1 + eps0)]
    return a, b, terms


def coefficients(A: LatticeSums, B: LatticeSums, *, eps0: float, gamma: float, alpha: float,
                 U: float, N: int, d: float, p: float, k: float, laplacian: str) -> Coefficients:
    """a, b, c of the c0 equation from the lattice sums (computed with d = 1)."""
    a, b, terms = _coefficient_terms(A, B, eps0=eps0, gamma=gamma, alpha=alpha, U=U, N=N, d=d, p=p, k=k,
                                     laplacian=laplacian)
    c = math.fsum(terms)
    return Coefficients(a=a, b=b, c=c, A=A, B=B, scale=max(abs(t) for t in terms))


def coefficients_many(A: LatticeSums, B: LatticeSums, *, eps0, gamma: float, alpha, U, N: int, d, p,
                      k: float, laplacian: str):
    """(a, b, c, scale) of :func:`coefficients` for arrays of eps0, alpha, U, d, p that
    broadcast together (one arrangement pair A, B: one kernel, k, N and layer).

    The same terms as the scalar form; c is their sum with Neumaier's compensation
    (the scalar form takes math.fsum), so that the cancellation between the A and B
    terms costs no more digits than there.
    """
    eps0, alpha, U, d, p = (np.asarray(x, dtype=float) for x in (eps0, alpha, U, d, p))
    a, b, terms = _coefficient_terms(A, B, eps0=eps0, gamma=gamma, alpha=alpha, U=U, N=N, d=d, p=p, k=k,
                                     laplacian=laplacian)
    terms = np.broadcast_arrays(*terms)
    total = terms[0].copy()
    comp = np.zeros(total.shape)
    for t in terms[1:]:
        s = total + t
        comp += np.where(np.abs(total) >= np.abs(t), (total - s) + t, (t - s) + total)
        total = s
    scale = np.abs(terms[0])
    for t in terms[1:]:
        scale = np.maximum(scale, np.abs(t))
    return a, b, total + comp, scale


# -- exact form ------------------------------------------------------------------------------

def symbolic_imbalance(nbrs_A: list[Neighbour], nbrs_B: list[Neighbour], *, k=1, laplacian: str = "seed",
                       e=None):
    """F_A - F_B as an exact sympy expression with W'(r) a function symbol.

    Symbols: p, d, U, N, alpha, c0, eps0 (and e = e(eps0), equal to eps0 by default);
    neighbour distances are exact multiples of d (sqrt(3)/2 d, sqrt(7)/2 d, ...).
    Both arrangements must be exact (built with a Fraction tau).
    """
    import sympy as sp

    p, d, U, N, alpha, c0, eps0 = sp.symbols("p d U N alpha c0 eps0", positive=True)
    e = eps0 if e is None else e
    Wp = sp.Function("W'")
    L = LAPLACIAN_FACTOR[laplacian]
    # k as the rational its decimal digits say (1.2 -> 6/5); plain nsimplify may 'recognise'
    # a k such as 1.365563994232883 as a product of radicals, and factoring those took 45 s
    kk = sp.nsimplify(k, rational=True)

    def sums(nbrs):
        S2 = SV = SAV = sp.Integer(0)
        groups: dict[Fraction, list[Neighbour]] = {}
        for b in nbrs:
            if b.r2_exact is None:
                raise ValueError("symbolic assembly needs an exact arrangement (rational t/T)")
            groups.setdefault(b.r2_exact, []).append(b)
        for r2, members in sorted(groups.items()):
            r = sp.sqrt(sp.Rational(r2.numerator, r2.denominator)) * d
            w = Wp(r)
            s2 = sum(sp.Rational(m.dx_exact.numerator, m.dx_exact.denominator) ** 2 for m in members) * d**2
            sv = sum(sp.Integer(m.freq) for m in members)
            sav = sum(sp.Integer(m.freq) * sp.Rational(m.dx_exact.numerator, m.dx_exact.denominator) ** 2
                      for m in members if m.freq * m.dx_exact < 0) * d**2
            S2 += s2 * w / r
            SV += sv * w / r
            SAV += sav * w / r**3
        return S2, SV, SAV

    S2A, SVA, SAVA = sums(nbrs_A)
    S2B, SVB, SAVB = sums(nbrs_B)
    dy2 = sp.Rational(3, 4) * d**2
    h = kk * d
    FA = -p * S2A - L * p * dy2 / 2 * SVA - alpha * c0 * h * U / N**2 * SAVA
    FB = (-(p + c0**2 * e / d) * S2B / (1 + eps0) - L * p * dy2 / 2 * SVB / (1 + eps0)
          - alpha * c0 * h * U / N**2 * SAVB)
    symbols = {"p": p, "d": d, "U": U, "N": N, "alpha": alpha, "c0": c0, "eps0": eps0, "W'": Wp}
    parts = {"S2_A": S2A, "SV_A": SVA, "SAV_A": SAVA, "S2_B": S2B, "SV_B": SVB, "SAV_B": SAVB}
    return sp.expand(FA - FB), symbols, parts


def equation_text(expr, Wp) -> tuple[str, str]:
    """F_A - F_B collected by W'(r), one factored coefficient per distance: (text, LaTeX)."""
    import sympy as sp

    terms = sp.collect(expr, list(expr.atoms(Wp)), evaluate=False)
    ordered = sorted(terms.items(), key=lambda kv: sp.default_sort_key(kv[0]))
    text = " + ".join(f"({sp.sstr(sp.factor(v))})*{sp.sstr(w)}" for w, v in ordered)
    # eps0 is printed as the paper's epsilon_0 (sympy would write "eps_{0}")
    names = {s: r"\varepsilon_{0}" for s in expr.free_symbols if s.name == "eps0"}
    latex = " + ".join(f"\\left({sp.latex(sp.factor(v), symbol_names=names)}\\right) {sp.latex(w)}"
                       for w, v in ordered)
    return text, latex
