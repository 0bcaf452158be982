"""The c0 equation F_A = F_B (34) and its stable solution c0 = kappa U (paper sec. 4).

With F_A - F_B = c - b c0 - a c0^2 (see :mod:`c0tool.core.assembly`; a > 0 is the reaction of
the equation of state in the arrangement of maximal compaction), the paper takes the
positive root of a c0^2 = I(c0) = c - b c0. In general c0 is the smallest c0 > 0 with

    a c0^2 = |c - b c0|,

which is a root either of a c0^2 + b c0 - c = 0 (branch ``root``: the paper's case) or
of a c0^2 - b c0 + c = 0 (branch ``magnitude``: the imbalance has the other sign and the
allowed compaction must supply it with the opposite sign). The sign of c decides which
(c > 0: ``root``, c < 0: ``magnitude``, see :func:`solve_c0_many`). When the imbalance
is zero to round-off, no c0 > 0 is needed (branch ``none``).

:func:`sweep_kappa` evaluates kappa = c0/U on a whole grid of eps0, alpha, p d/U^2 and N
at once, with the same coefficients and the same root rule.

Units: U, c0 in length/time; d in length; p (driving force per unit mass) in
length/time^2; nu in length^2/time; alpha, eps0, gamma dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from fractions import Fraction

import numpy as np

from . import compare
from .channel import driving_force_of, half_width, reynolds, viscosity
from .assembly import Coefficients, coefficients, laplacian_name, lattice_sums, neighbours
from .compaction import CompactionStats, layer_stats, with_mass
from .errors import InputError
from .kernels import Kernel
from .lattice import MASS_CHOICES, interior_range, period, row_reach, support_radius
from .timestep import CFL, time_step, viscous_crossover  # noqa: F401  (CFL: re-exported for callers of solve.CFL)

#: Reynolds number U B / nu used for p when neither p nor nu is given
DEFAULT_REYNOLDS = 100.0
#: the layers searched one by one for k != 1 are at most this many
MAX_LAYER_SEARCH = 400
#: the eps0 column of the paper's Table 2 as printed (the rest of the table is illegible);
#: the tool computes eps0 = eps_rho(T/2) itself and shows these beside it
PAPER_TABLE2_EPS0 = {"composite": 0.05957, "monaghan": 0.00198, "morris": 0.00009}


class SolveError(InputError):
    """The c0 equation cannot be set up or solved for this input (reason in the message; exit 2)."""


@dataclass(frozen=True)
class Problem:
    """Parameters of the c0 computation (see module docstring for units)."""

    kernel: Kernel
    k: float = 1.0
    layers: int = 20
    d: float = 1.0
    U: float = 1.0
    p: float | None = None
    nu: float | None = None
    alpha: float = 0.1
    eps0: float | None = None
    gamma: float = 1.0
    laplacian: str = "seed"
    layer: int | None = None
    #: the Reynolds number U B / nu: a third way to give the viscosity (with p and nu)
    re: float | None = None
    #: the particle mass (:data:`c0tool.core.lattice.MASS_CHOICES`): it sets the kinematic
    #: compaction (:func:`c0tool.core.compaction.with_mass`), not the c0 of (34), whose
    #: densities in B are rho0 (1 + eps0) by construction (as the engine computes it)
    mass: str = "rho0"

    def __post_init__(self):
        # the one check of the Laplacian choice; stored as its plain name ("seed", "morris")
        object.__setattr__(self, "laplacian", laplacian_name(self.laplacian))
        if self.mass not in MASS_CHOICES:
            raise SolveError(f"--mass must be one of {', '.join(MASS_CHOICES)}, got {self.mass!r}")


def check_eps0(eps0: float, name: str = "eps0") -> float:
    """The allowed compaction eps0 = max(rho/rho0) - 1: a positive finite number below 1.

    eps0 >= 1 would allow the density to double; no weakly compressible flow means that,
    and the c0 it gives (about the same for eps0 = 5 and 1e308) would mean nothing.

    >>> check_eps0(0.01)
    0.01
    """
    if not (math.isfinite(eps0) and 0 < eps0 < 1):
        raise SolveError.about(name, f"must be a relative density change 0 < eps0 < 1 (e.g. 0.01 for 1 %), got {eps0}")
    return eps0


@dataclass
class LayerResult:
    layer: int
    t_B: float
    eps0: float
    a: float
    b: float
    c: float
    branch: str
    c0: float
    #: max eps_rho of the layer over T when the lattice moves exactly as the ideal flow,
    #: against rho0 with the problem's mass
    eps_kinematic: float = math.nan
    #: the same for each mass choice
    eps_kinematic_by_mass: dict = field(default_factory=dict)


@dataclass
class Solution:
    kernel: str
    R: float
    k: float
    eps0: float
    eps0_source: str
    alpha: float
    U: float
    layers: int
    d: float
    p: float
    nu: float
    p_source: str
    laplacian: str
    gamma: float
    a: float
    b: float
    c: float
    branch: str
    c0: float | None
    kappa: float | None
    layer: int
    layer_note: str
    t_B: float
    dt_cfl: float | None
    dt_ratio_vs_10U: float | None
    quadratic: str
    equation: str
    notes: list[str] = field(default_factory=list)
    per_layer: list[LayerResult] = field(default_factory=list)
    #: the real step dt = min(CFL h/(c0 + U), 0.125 h^2/nu) at c0, its viscous limit and
    #: which of the two binds ("cfl" or "viscous"); see :mod:`c0tool.core.timestep`
    dt: float | None = None
    dt_visc: float | None = None
    dt_limit: str | None = None
    #: max eps_rho over T of the layer(s) solved, for the ideal lattice motion
    eps_kinematic: float = math.nan
    #: the paper's c0 beside the practitioners' rules (:mod:`c0tool.core.compare`)
    criteria: dict[str, compare.Criterion] = field(default_factory=dict)
    #: what the user must know before using c0 (one line each; empty when none)
    warnings: list[str] = field(default_factory=list)
    #: the particle mass the kinematic compaction is for (``rho0`` or ``lattice``)
    mass: str = "rho0"
    #: the Reynolds number U B / nu of the problem
    re: float | None = None
    #: c0x = 2 nu/h - U: every c0 up to it costs the same step (the viscous limit binds);
    #: None where the CFL limit binds for every c0 (:func:`c0tool.core.timestep.viscous_crossover`)
    c0x: float | None = None
    #: max eps_rho over T of the layer(s) solved, for each mass choice
    eps_kinematic_by_mass: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def check_solvable(K: Kernel) -> None:
    """Refuse, before any work, a kernel that has no c0 equation (34).

    The reason is the kernel's own (``KernelSpec.c0_refusal``): for the composite kernel
    (22a), dW/dr vanishes at r = d and its gradient function (22b) is illegible.

    >>> from c0tool.core.kernels import get_kernel
    >>> check_solvable(get_kernel("composite"))
    Traceback (most recent call last):
    ...
    c0tool.core.solve.SolveError: the composite kernel has no c0 equation: ...
    """
    if K.spec.c0_refusal:
        raise SolveError(K.spec.c0_refusal)


def driving_force(U: float, N: int, d: float, p: float | None, nu: float | None,
                  re: float | None = None) -> tuple[float, float, str]:
    """(p, nu, source) from (9): 2 mu U / B^2 = rho p, i.e. p = 2 nu U / B^2, B = N (sqrt 3/2) d.

    At most one of p, nu and the Reynolds number re = U B / nu may be given; with none,
    Re = :data:`DEFAULT_REYNOLDS`. ``source`` says which was given, by its option.
    """
    B = half_width(N, d)
    if sum(x is not None for x in (p, nu, re)) > 1:
        raise SolveError("give one of {0}, {1} and {2}, not several", "re", "p", "nu")
    if re is not None:
        _positive(re, "re")
        nu = viscosity(re, N, d, U)
        return driving_force_of(nu, N, d, U), nu, f"p = 2 nu U / B^2, nu = U B / Re from Re = {re:g}"
    if p is not None:
        _positive(p, "p")
        return p, p * B * B / (2 * U), "given p"
    if nu is not None:
        _positive(nu, "nu")
        return driving_force_of(nu, N, d, U), nu, "p = 2 nu U / B^2 from the given nu"
    nu = viscosity(DEFAULT_REYNOLDS, N, d, U)
    return driving_force_of(nu, N, d, U), nu, f"default: nu = U B / {DEFAULT_REYNOLDS:g} (Re = {DEFAULT_REYNOLDS:g}), p = 2 nu U / B^2"


#: branch codes of :func:`solve_c0_many` (index into this tuple)
BRANCHES = ("none", "root", "magnitude")


def quadratic_roots(a, b, c) -> tuple[np.ndarray, np.ndarray]:
    """Real roots (lo, hi) of a x^2 + b x + c = 0 elementwise, without cancellation (a != 0).

    q = -(b + sign(b) sqrt(b^2 - 4ac)) / 2; the roots are q / a and c / q (both 0 where
    q = 0). A discriminant a few ulps below zero is a double root; where b^2 - 4ac < 0
    beyond that, both roots are NaN. Coefficients at the ends of double precision may give
    roots that overflow (inf) or underflow: they are returned as they are, without a
    warning, and the caller decides (:func:`solve_c0_many` refuses them).
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, c)))
    with np.errstate(all="ignore"):
        disc = b * b - 4 * a * c
        double = (disc < 0) & (disc > -4 * 2.2e-16 * np.maximum(b * b, np.abs(4 * a * c)))
        disc = np.where(double, 0.0, disc)
        real = disc >= 0
        sq = np.sqrt(np.where(real, disc, 0.0))
        q = -0.5 * (b + np.copysign(sq, b))
        zero = q == 0.0
        r1 = np.where(zero, 0.0, q / a)
        r2 = np.where(zero, 0.0, c / np.where(zero, 1.0, q))
    r1 = np.where(real, r1, np.nan)
    r2 = np.where(real, r2, np.nan)
    return np.fmin(r1, r2), np.fmax(r1, r2)


def stable_quadratic_roots(a: float, b: float, c: float) -> list[float]:
    """Real roots of a x^2 + b x + c = 0 without cancellation (a != 0), ascending, distinct
    (the scalar form of :func:`quadratic_roots`)."""
    lo, hi = quadratic_roots(a, b, c)
    if math.isnan(lo):
        return []
    return sorted({float(lo), float(hi)})


def solve_c0_many(a, b, c, scale) -> tuple[np.ndarray, np.ndarray]:
    """The smallest c0 > 0 with a c0^2 = |c - b c0|, elementwise: (branch codes, c0).

    The branch code indexes :data:`BRANCHES`. The sign of the imbalance decides it
    (a > 0): for c > 0, g(c0) = a c0^2 - |c - b c0| first vanishes where c - b c0 >= 0, at
    the positive root of a c0^2 + b c0 - c = 0 (code 1, ``root``: the paper's case; the
    product of the roots is -c/a < 0, so there is exactly one); for c < 0 at the positive
    root of a c0^2 - b c0 + c = 0 (code 2, ``magnitude``); for c = 0 at c0 = |b|/a
    (``magnitude`` for b > 0, ``root`` for b < 0), and for c = b = 0 no c0 > 0 is needed
    (code 0, ``none``; c0 is NaN there). |c| <= 1e-13 scale counts as c = 0 (scale: the
    largest term that went into c). Deciding by the sign, not by comparing the two
    branches' roots, matters where b^2 >> a |c|: both roots are then c/b to round-off.
    Every root is substituted back; a residual above 1e-12 of the terms is an internal
    error (RuntimeError). Bad coefficients (non-finite, or a <= 0 anywhere) raise SolveError.
    """
    # longer than 60 lines and read better whole: the vectorised twin of solve_c0, branch for branch; kept whole so the two can be read side by side
    a, b, c, scale = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, c, scale)))
    if not (np.isfinite(a).all() and np.isfinite(b).all() and np.isfinite(c).all()):
        raise SolveError("the c0 equation has non-finite coefficients")
    if (a <= 0).any():
        raise SolveError(
            "a = 0: W' vanishes at every neighbour of the compacted arrangement B that carries the "
            "pressure reaction (those with dx != 0 inside the support; there may be none), so no c0 "
            "balances it"
        )
    c = np.where(np.abs(c) <= 1e-13 * scale, 0.0, c)
    tiny = np.finfo(float).tiny
    if ((a < tiny) | ((b != 0) & (np.abs(b) < tiny)) | ((c != 0) & (np.abs(c) < tiny))).any():
        # subnormal coefficients keep only a few significant bits: no c0 computed from them
        # could be trusted (found by fuzzing: --eps 1e-320 --alpha 2.2e-308)
        raise SolveError(_RANGE_MESSAGE)
    code = np.where(c > 0, 1, np.where(c < 0, 2, np.where(b > 0, 2, np.where(b < 0, 1, 0)))).astype(np.int8)
    sign = np.where(code == 2, -1.0, 1.0)
    bb, cc = sign * b, -sign * c  # root: a x^2 + b x - c; magnitude: a x^2 - b x + c (cc <= 0)
    # Solve in the root's natural unit s (x = s y): with s = sqrt(|cc|/a) the equation is
    # y^2 + B y - 1 = 0, B = bb / sqrt(a |cc|); for cc = 0, s = |bb|/a and y^2 + sign(bb) y = 0.
    # Then no product of the raw coefficients is formed, which at the ends of double precision
    # (found by fuzzing: --U 1e-121 --d 1.8e10) under- or overflows and costs digits.
    found = code != 0
    with np.errstate(all="ignore"):
        nz = cc != 0
        sa, sc = np.sqrt(a), np.sqrt(np.abs(cc))
        unit = np.where(nz, sc / sa, np.abs(bb) / a)
        B = np.where(nz, bb / sa / np.where(nz, sc, 1.0), np.sign(bb))
        C = np.where(nz, -1.0, 0.0)
        _, y = quadratic_roots(1.0, B, C)  # the product of the roots is <= 0: the positive one is hi
        hi = unit * y
    if (found & ~(np.isfinite(hi) & (hi > 0) & np.isfinite(B))).any():
        # with a > 0 and (b, c) != 0 the branch always has a positive root: it was lost to
        # overflow or underflow, which is no reason to say that no c0 is needed
        raise SolveError(_RANGE_MESSAGE)
    x = np.where(found, hi, np.nan)
    ys = np.where(found, y, 0.0)
    Bs = np.where(found, B, 0.0)
    resid = ys * ys + Bs * ys + C
    size = np.maximum(np.maximum(ys * ys, np.abs(Bs * ys)), np.abs(C))
    bad = found & ~(np.abs(resid) <= 1e-12 * size)
    if bad.any():
        i = np.flatnonzero(bad)[0]
        raise RuntimeError(f"c0 = {x.flat[i]!r} does not satisfy its equation: "
                           f"residual {resid.flat[i]:.3e} of {size.flat[i]:.3e} (in the root's own unit)")
    return code, x


def solve_c0(coef: Coefficients) -> tuple[str, float | None]:
    """The smallest c0 > 0 with a c0^2 = |c - b c0|: (branch, c0); see :func:`solve_c0_many`."""
    code, x = solve_c0_many(coef.a, coef.b, coef.c, coef.scale)
    branch = BRANCHES[int(code)]
    return branch, (None if branch == "none" else float(x))


def _positive(v: float, name: str) -> None:
    if not math.isfinite(v) or v <= 0:
        raise SolveError.about(name, f"must be a positive finite number, got {v}")


def _exact_time(t: float) -> float | Fraction:
    """The arrangement time as an exact fraction where the search landed on 0 or 1/2."""
    for frac in (Fraction(0), Fraction(1, 2)):
        if abs(t - float(frac)) < 1e-11 or (frac == 0 and abs(t - 1.0) < 1e-11):
            return frac
    return t


def reference_layer(interior: list[int], H: float) -> int:
    """The layer that stands for all interior layers at k = 1: deep enough that no row of
    its support is at rest with it (n >= 2 for R >= 2), and interior."""
    return min(interior[-1], row_reach(H) + 2)


def default_layer(kernel: Kernel, N: int, k: float = 1.0) -> tuple[int, str]:
    """The layer every command uses when none is given, and a note saying which: (n, note).

    The :func:`reference_layer` of the interior layers (the one ``solve`` and Table 2 use);
    the centre line n = 0 when N is too narrow for an interior layer.

    >>> from c0tool.core.kernels import get_kernel
    >>> default_layer(get_kernel("morris"), 20)[0]
    5
    """
    H = support_radius(kernel.R, k)
    interior = interior_range(N, H)
    if not interior:
        return 0, f"n = 0 (the centre line: N = {N} rows leave no interior layer for a support of {row_reach(H)} rows)"
    n = reference_layer(interior, H)
    return n, (f"n = {n}, the reference layer: interior, and no row of its support at rest with it "
               f"(interior layers are 0..{interior[-1]})")


_RANGE_MESSAGE = (
    "the coefficients of the c0 equation overflow or underflow double precision for these "
    "parameters: choose units that keep --U, --d, --p/--nu, --eps and --gamma nearer 1"
)


@dataclass(frozen=True)
class Arrangements:
    """Layer n's two arrangements: A, the natural lattice (t = 0), and B, the layer's
    maximum of eps_rho over the period (at the exact time 0 or T/2 where the search
    landed there), with their neighbours and lattice sums."""

    stats: CompactionStats
    t_B: float | Fraction
    neighbours_A: list
    neighbours_B: list
    sums_A: object  # assembly.LatticeSums
    sums_B: object


def arrangements(K: Kernel, n: int, N: int, k: float, compaction_stats=None) -> Arrangements:
    """Layer n's arrangements A and B (see :class:`Arrangements`)."""
    stats = compaction_stats or layer_stats(K, n, N, float(k))
    t_B = _exact_time(stats.t_max)
    nA = neighbours(K, n, N, k, Fraction(0))
    nB = neighbours(K, n, N, k, t_B)
    if not nA:
        raise SolveError.about("k", f"= {float(k):g}: the support H = {support_radius(K.R, k):g} d holds no neighbour; "
                                    "increase it (or the kernel's R)")
    return Arrangements(stats, t_B, nA, nB, lattice_sums(K, k, nA), lattice_sums(K, k, nB))


def solve_layer(P: Problem, n: int, p: float, compaction_stats=None) -> tuple[LayerResult, Coefficients, Arrangements]:
    """The c0 equation for one layer, B at that layer's maximum of eps_rho over the period:
    (result, coefficients, arrangements)."""
    K = P.kernel
    stats = compaction_stats or layer_stats(K, n, P.layers, float(P.k))
    eps0 = P.eps0 if P.eps0 is not None else stats.eps_max
    if not (math.isfinite(eps0) and eps0 > 0):
        if P.eps0 is None:
            raise SolveError(
                f"the maximal compaction of layer {n} is {eps0:.3e} <= 0 for this kernel and k; "
                "give the allowed compaction with --eps"
            )
        check_eps0(eps0)
    arr = arrangements(K, n, P.layers, P.k, stats)
    nA, nB, t_B = arr.neighbours_A, arr.neighbours_B, arr.t_B
    try:
        coef = coefficients(arr.sums_A, arr.sums_B, eps0=eps0, gamma=P.gamma, alpha=P.alpha, U=P.U, N=P.layers, d=P.d,
                            p=p, k=P.k, laplacian=P.laplacian)
        if not all(math.isfinite(x) for x in (coef.a, coef.b, coef.c)):
            raise OverflowError
    except (OverflowError, ZeroDivisionError, ValueError):  # ValueError: fsum of inf - inf
        raise SolveError(_RANGE_MESSAGE) from None
    if coef.a <= 0:
        H = support_radius(K.R, P.k)
        raise SolveError(
            "a = 0: W' vanishes at every neighbour of the compacted arrangement B that carries the pressure "
            f"reaction (the support R k = {H:g} d ends where the neighbours sit, or before): choose a larger "
            f"--k (now {P.k:g}) so that neighbours fall inside the support, e.g. --k {1.5 * P.k:g}"
        )
    branch, c0 = solve_c0(coef)
    by_mass = {m: float(with_mass(stats.eps_max, stats.eps_0, m)) for m in MASS_CHOICES}
    res = LayerResult(layer=n, t_B=float(t_B), eps0=eps0, a=coef.a, b=coef.b, c=coef.c, branch=branch, c0=c0,
                      eps_kinematic=by_mass[P.mass], eps_kinematic_by_mass=by_mass)
    return res, coef, arr


def layers_to_solve(K: Kernel, k: float, N: int, layer: int | None = None) -> tuple[list[int], str]:
    """The layers whose c0 is computed (the largest counts) and why: (layers, note)."""
    if layer is not None:
        if not 0 <= layer <= N:
            raise SolveError.about("layer", f"must satisfy 0 <= n <= N = {N}, got {layer}")
        return [layer], "the layer asked for"
    H = support_radius(K.R, k)
    interior = interior_range(N, H)  # a range: N may be huge
    if not interior:
        raise SolveError(
            f"no interior layer: N = {N} rows is narrower than the support "
            f"({row_reach(H)} rows); increase {{0}} or choose {{1}} n (wall rows are then included)", "layers", "layer"
        )
    if k == 1.0:
        # every interior layer has the same B (t = T/2) and the same sums (docs/method.md sec. 4);
        # the reference layer checks the claim that the maximum is at T/2
        return ([reference_layer(interior, H)],
                "k = 1: every interior layer gives the same c0 (B at t = T/2); computed on this layer")
    count = interior.stop - interior.start  # len() of a range overflows past 2^63
    if count > MAX_LAYER_SEARCH:
        raise SolveError(
            f"k != 1 needs a search of every interior layer; N = {N} has {count} "
            f"(limit {MAX_LAYER_SEARCH}): choose one with {{0}} n", "layer"
        )
    return list(interior), "k != 1: the largest c0 over the interior layers (each with its own B)"


def solve(P: Problem, with_equation: bool = True) -> Solution:
    """c0 for the problem: the largest over the layers concerned, with the layer that sets it."""
    # longer than 60 lines and read better whole: the checks of (34)'s inputs, then the layers, then the equation: one derivation read top to bottom
    K = P.kernel
    check_solvable(K)
    _positive(P.k, "k")
    _positive(P.U, "U")
    _positive(P.d, "d")
    if not (math.isfinite(P.alpha) and P.alpha >= 0):
        raise SolveError.about("alpha", f"must be a finite number >= 0, got {P.alpha}")
    if not (math.isfinite(P.gamma) and P.gamma > 0):
        raise SolveError.about("gamma", f"must be a positive finite number, got {P.gamma}")
    if P.eps0 is not None:
        check_eps0(P.eps0)
    if not isinstance(P.layers, int) or P.layers < 1:
        raise SolveError.about("layers", f"must be an integer >= 1, got {P.layers}")
    try:
        p, nu, p_source = driving_force(P.U, P.layers, P.d, P.p, P.nu, P.re)
    except (ZeroDivisionError, OverflowError):
        raise SolveError(_RANGE_MESSAGE) from None
    if not (math.isfinite(p) and math.isfinite(nu) and p > 0 and nu > 0):
        raise SolveError(f"p = {p:.3g}, nu = {nu:.3g} from (9) are out of range: {_RANGE_MESSAGE.split(': ')[-1]}")
    notes = [
        "B carries the pressure field of (27): the external gradient plus c0^2 e(eps0) per d in x; "
        "for R > 1 this linear reaction field is this tool's generalisation of the paper's R = 1 construction.",
        f"Laplacian: {P.laplacian} ({'eq. 14 as printed, no factor 2' if P.laplacian == 'seed' else 'Morris-Fox-Zhu, factor 2'}).",
        "Densities in B: rho_i = rho_j = rho0 (1 + eps0).",
    ]
    layers, layer_note = layers_to_solve(K, P.k, P.layers, P.layer)
    results = []
    best = None
    for n in layers:
        res, coef, arr = solve_layer(P, n, p)
        results.append(res)
        key = -math.inf if res.c0 is None else res.c0
        if best is None or key > best[0]:
            best = (key, res, coef, arr)
    _, res, coef, arr = best
    if P.k == 1.0 and P.layer is None and abs(res.t_B - 0.5) > 1e-9:
        notes.append(f"the maximum of eps_rho is not at T/2 (t/T = {res.t_B:.9f}) for this kernel: B is taken there")
    if res.t_B == 0.0:
        # the method compares two arrangements; here they are one and the same
        notes.append(
            f"the maximum of eps_rho over T for layer {res.layer} is at t = 0: arrangement B is the natural lattice A "
            "itself, so F_A - F_B comes only from the density factor 1/(1 + eps0)"
            + ("; with the factor-2 Laplacian the natural lattice is in exact force balance (its second moments are "
               "isotropic), so the method asks no c0 > 0 here" if res.branch == "none" else "")
        )
    eps_source = "given --eps" if P.eps0 is not None else "max of eps_rho over T for the layer (= eps_rho(T/2) at k = 1)"
    c0 = res.c0
    h = P.k * P.d
    equation = _equation_text(P, arr.neighbours_A, arr.neighbours_B, arr.t_B, coef) if with_equation else ""
    try:
        step = None if c0 is None else time_step(c0, P.U, h, nu)
        step_10U = time_step(10 * P.U, P.U, h, nu)
        dt_ratio = None if step is None else step.dt / step_10U.dt
        criteria = compare.criteria(c0, U=P.U, eps0=res.eps0, nu=nu, p=p, B=half_width(P.layers, P.d), h=h,
                                    T=period(P.layers, P.d, P.U))
    except (OverflowError, ZeroDivisionError):  # a step that under- or overflows in these units
        raise SolveError(_RANGE_MESSAGE) from None
    eps_kinematic = max(r.eps_kinematic for r in results)
    by_mass = {m: max(r.eps_kinematic_by_mass[m] for r in results) for m in MASS_CHOICES}
    sol = Solution(
        kernel=K.name, R=K.R, k=P.k, eps0=res.eps0, eps0_source=eps_source, alpha=P.alpha, U=P.U,
        layers=P.layers, d=P.d, p=p, nu=nu, p_source=p_source, laplacian=P.laplacian, gamma=P.gamma,
        a=coef.a, b=coef.b, c=coef.c, branch=res.branch, c0=c0,
        kappa=None if c0 is None else c0 / P.U, layer=res.layer, layer_note=layer_note, t_B=res.t_B,
        dt_cfl=None if step is None else step.dt_cfl,
        dt_ratio_vs_10U=dt_ratio,
        quadratic=("a c0^2 + b c0 - c = 0 (paper: a c0^2 = c - b c0)" if res.branch == "root" else
                   "a c0^2 - b c0 + c = 0 (a c0^2 = b c0 - c: the imbalance has the other sign)"
                   if res.branch == "magnitude" else "no imbalance: c = b = 0"),
        equation=equation, notes=notes, per_layer=results,
        dt=None if step is None else step.dt, dt_visc=None if step is None else step.dt_visc,
        dt_limit=None if step is None else step.limit, eps_kinematic=eps_kinematic, criteria=criteria,
        warnings=compare.warnings(c0, U=P.U, eps0=res.eps0, eps_kinematic=eps_kinematic,
                                  eps0_given=P.eps0 is not None, mass=P.mass),
        mass=P.mass, re=reynolds(nu, P.layers, P.d, P.U), c0x=viscous_crossover(P.U, h, nu),
        eps_kinematic_by_mass=by_mass,
    )
    numbers = [v for v in vars(sol).values() if isinstance(v, float)]
    numbers += [v for c in criteria.values() for v in vars(c).values() if isinstance(v, float)]
    if not all(math.isfinite(v) for v in numbers) or (sol.c0 is not None and not sol.c0 > 0):
        raise SolveError(_RANGE_MESSAGE)  # never print inf, nan or a c0 <= 0
    return sol


def _equation_text(P: Problem, nA, nB, t_B, coef: Coefficients) -> str:
    """F_A - F_B = 0 as text: exact in W'(r) where B is exact, else with numbers."""
    if isinstance(t_B, Fraction):
        eos = ("gamma = 1: the reaction is c0^2 eps0" if P.gamma == 1
               else f"e = ((1 + eps0)^gamma - 1)/gamma, gamma = {P.gamma:g}")
        text = exact_equation_text(nA, nB, P.k, P.laplacian, P.gamma == 1)
        return text + f" = 0   [F_A - F_B, per unit mass; W'(r) = dW/dr at h = k d; {eos}]"
    return (f"{coef.c:.12g} - ({coef.b:.12g})*c0 - ({coef.a:.12g})*c0**2 = 0   "
            f"[F_A - F_B, per unit mass, B at t/T = {float(t_B):.12f}]")


def exact_equation_text(nA, nB, k: float, laplacian: str, linear_eos: bool, use_cache: bool = True) -> str:
    """F_A - F_B collected by W'(r) (sympy, :func:`c0tool.core.assembly.symbolic_imbalance`), from the
    on-disk cache when the same arrangements were assembled before.

    The key is the exact data of every neighbour (row, frequency, dx and r^2 as fractions)
    in A and B, k, the Laplacian and whether the EOS reaction is linear (gamma = 1).
    """
    from . import cache

    def exact(nbrs):
        return sorted([b.row, b.freq, str(b.dx_exact), str(b.r2_exact)] for b in nbrs)

    inputs = {"A": exact(nA), "B": exact(nB), "k": repr(float(k)), "laplacian": laplacian, "linear_eos": linear_eos}
    if use_cache:
        hit = cache.load("equation", inputs, libraries=("sympy",))
        if hit is not None and isinstance(hit.get("text"), str):
            return hit["text"]
    import sympy as sp

    from .assembly import equation_text, symbolic_imbalance

    e = None if linear_eos else sp.Symbol("e")  # e = ((1 + eps0)^gamma - 1)/gamma
    expr, sym, _ = symbolic_imbalance(nA, nB, k=k, laplacian=laplacian, e=e)
    text, _ = equation_text(expr, sym["W'"])
    if use_cache:
        cache.store("equation", inputs, {"text": text}, libraries=("sympy",))
    return text


# -- vectorised parameter sweep ----------------------------------------------------------------

@dataclass(frozen=True)
class SweepLayer:
    """The lattice sums of one layer's arrangements A and B, shared by every eps0, alpha, p."""

    N: int
    layer: int
    t_B: float
    A: object  # LatticeSums
    B: object  # LatticeSums


def sweep_sums(kernel: Kernel, N_values, k: float = 1.0) -> list[list[SweepLayer]]:
    """For each N, the layers that :func:`solve` would search, with their sums (the costly,
    parameter-independent part of a sweep: the period search and the neighbour sums)."""
    out = []
    for N in N_values:
        N = int(N)
        if N < 1:
            raise SolveError.about("layers", f"must be an integer >= 1, got {N}")
        layers, _ = layers_to_solve(kernel, k, N)
        group = []
        for n in layers:
            arr = arrangements(kernel, n, N, k)
            group.append(SweepLayer(N=N, layer=n, t_B=float(arr.t_B), A=arr.sums_A, B=arr.sums_B))
        out.append(group)
    return out


@dataclass
class Sweep:
    """kappa = c0 / U on the grid eps0 x alpha x Pi x N (axes in that order).

    ``kappa`` is NaN where no c0 > 0 is needed (branch ``none``); ``branch`` holds codes
    into :data:`BRANCHES`; ``layer`` the layer that sets c0 at each point.
    """

    eps0: np.ndarray
    alpha: np.ndarray
    Pi: np.ndarray
    N: np.ndarray
    kappa: np.ndarray
    branch: np.ndarray
    layer: np.ndarray


def sweep_kappa(kernel: Kernel, eps0, alpha, Pi, N, *, k: float = 1.0, gamma: float = 1.0,
                laplacian: str = "seed", sums: list[list[SweepLayer]] | None = None) -> Sweep:
    """kappa = c0 / U for every point of the grid eps0 x alpha x Pi x N, Pi = p d / U^2.

    With d = U = 1 (kappa depends on d, U and p only through Pi), a, b, c depend on the
    grid as a = a1 e(eps0)/(1 + eps0), b = alpha b1, c = Pi (c1 + c2/(1 + eps0)), where
    a1, b1, c1, c2 come from the lattice sums of the layer, fixed by the kernel, k and N.
    So the sums are computed once per N and layer (:func:`sweep_sums`, or pass them in)
    and the coefficients and roots for a whole (eps0, alpha, Pi) block at once with
    numpy (:func:`c0tool.core.assembly.coefficients_many`, :func:`solve_c0_many`); for k != 1
    the largest c0 over the interior layers is kept, as :func:`solve` does.
    The result agrees with :func:`solve` point by point (tests: to 1e-12 relative).
    """
    from .assembly import coefficients_many

    check_solvable(kernel)
    eps0, alpha, Pi = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (eps0, alpha, Pi))
    N = np.atleast_1d(np.asarray(N, dtype=int))
    for arr, name, lo in ((eps0, "eps0", 0.0), (Pi, "p d/U^2", 0.0)):
        if not (np.isfinite(arr).all() and (arr > lo).all()):
            raise SolveError(f"{name} must be positive finite numbers")
    if not (eps0 < 1).all():
        check_eps0(float(eps0.max()), "eps0")
    if not (np.isfinite(alpha).all() and (alpha >= 0).all()):
        raise SolveError("alpha must be finite numbers >= 0")
    if not (math.isfinite(gamma) and gamma > 0):
        raise SolveError.about("gamma", f"must be a positive finite number, got {gamma}")
    laplacian = laplacian_name(laplacian)
    if sums is None:
        sums = sweep_sums(kernel, N, k)
    shape = (eps0.size, alpha.size, Pi.size)
    kappa = np.empty(shape + (N.size,))
    branch = np.empty(shape + (N.size,), dtype=np.int8)
    layer = np.empty(shape + (N.size,), dtype=int)
    e3, a3, p3 = eps0[:, None, None], alpha[None, :, None], Pi[None, None, :]
    for j, group in enumerate(sums):
        best = np.full(shape, -np.inf)
        best_code = np.zeros(shape, dtype=np.int8)
        best_layer = np.zeros(shape, dtype=int)
        for i, sl in enumerate(group):
            a, b, c, scale = coefficients_many(sl.A, sl.B, eps0=e3, gamma=gamma, alpha=a3, U=1.0, N=sl.N,
                                               d=1.0, p=p3, k=k, laplacian=laplacian)
            code, x = solve_c0_many(a, b, c, scale)
            key = np.where(code == 0, -np.inf, x)
            # as in solve: the first layer is taken, a later one only if strictly larger
            take = (key > best) if i else np.ones(shape, dtype=bool)
            best = np.where(take, key, best)
            best_code = np.where(take, code, best_code)
            best_layer = np.where(take, sl.layer, best_layer)
        kappa[..., j] = np.where(best_code == 0, np.nan, best)
        branch[..., j] = best_code
        layer[..., j] = best_layer
    return Sweep(eps0=eps0, alpha=alpha, Pi=Pi, N=N, kappa=kappa, branch=branch, layer=layer)


@dataclass
class Table2Row:
    """One row of the paper's Table 2: eps0 = eps_rho(T/2) and c0 = kappa U."""

    kernel: str
    available: bool
    eps0: float | None
    eps0_source: str
    branch: str | None = None
    A1: float | None = None
    A2: float | None = None
    closed_form: str = ""
    kappa: float | None = None
    c0_over_10U: float | None = None
    note: str = ""
    layer: int | None = None
    #: dt(c0) / dt(10 U) with the real rule (min of CFL and viscous limits), and which binds at c0
    dt_ratio_vs_10U: float | None = None
    dt_limit: str | None = None


def kappa_closed_form(P: Problem) -> Table2Row:
    """kappa(alpha, Pi) with Pi = p d / U^2, the other parameters at their values.

    From a kappa^2 + b kappa - c = 0 with b = alpha b1 U and c = Pi c1 U^2 / d (b1, c1
    from the lattice sums): kappa = -+A1 alpha + sqrt(A1^2 alpha^2 + A2 Pi), with
    A1 = b1 / (2a), A2 = |c1| / a; the sign is - for the branch ``root`` (c1 > 0) and +
    for ``magnitude`` (c1 < 0).
    """
    K = P.kernel
    check_solvable(K)
    H = support_radius(K.R, P.k)
    interior = interior_range(P.layers, H)
    if not interior:
        raise SolveError(f"no interior layer for N = {P.layers}")
    n = reference_layer(interior, H) if P.layer is None else P.layer
    stats = layer_stats(K, n, P.layers, float(P.k))
    eps0 = stats.eps_half if P.eps0 is None else P.eps0
    if not eps0 > 0:
        raise SolveError(f"eps_rho(T/2) = {eps0:.3e} is not positive: give {{0}}", "eps0")
    unit = Problem(kernel=K, k=P.k, layers=P.layers, d=1.0, U=1.0, p=1.0, alpha=1.0, eps0=eps0,
                   gamma=P.gamma, laplacian=P.laplacian)
    res, coef, _ = solve_layer(unit, n, 1.0, compaction_stats=stats)
    a, b1, c1 = coef.a, coef.b, coef.c
    A1, A2 = b1 / (2 * a), abs(c1) / a
    branch = "root" if c1 > 0 else "magnitude"
    sign = "-" if branch == "root" else "+"
    text = f"kappa = {sign}{A1:.5g} alpha + sqrt({A1 * A1:.5g} alpha^2 + {A2:.5g} Pi)"
    try:
        p, nu, _ = driving_force(P.U, P.layers, P.d, P.p, P.nu)
        Pi = p * P.d / P.U**2
        t = (-1.0 if branch == "root" else 1.0) * A1 * P.alpha
        sq = math.sqrt(t * t + A2 * Pi)
        # t + sq without cancellation when t < 0 (small p d / U^2)
        kappa = t + sq if t >= 0 else A2 * Pi / (sq - t)
    except (OverflowError, ZeroDivisionError):
        raise SolveError(_RANGE_MESSAGE) from None
    if not all(math.isfinite(x) for x in (A1, A2, Pi, kappa)) or not kappa > 0:
        raise SolveError(_RANGE_MESSAGE)
    h = P.k * P.d
    try:
        step = time_step(kappa * P.U, P.U, h, nu)
        ratio = step.dt / time_step(10 * P.U, P.U, h, nu).dt
    except (OverflowError, ZeroDivisionError):
        raise SolveError(_RANGE_MESSAGE) from None
    if not math.isfinite(ratio):
        raise SolveError(_RANGE_MESSAGE)
    return Table2Row(kernel=K.name, available=True, eps0=eps0, eps0_source="eps_rho(T/2), computed",
                     branch=branch, A1=A1, A2=A2, closed_form=text, kappa=kappa,
                     c0_over_10U=kappa / 10,
                     note=f"Pi = p d/U^2 = {Pi:.6g}, alpha = {P.alpha:g}, N = {P.layers}, k = {P.k:g}, layer n = {n}",
                     layer=n, dt_ratio_vs_10U=ratio, dt_limit=step.limit)


#: what Table 2 shows in place of c0 for a kernel whose c0 equation cannot be built
TABLE2_NO_C0 = "needs (22b), illegible in the source"


def table2_row(P: Problem) -> Table2Row:
    """The row of Table 2 for any built-in kernel: :func:`kappa_closed_form`, or, for a
    kernel without a c0 equation, its computed eps0 = eps_rho(T/2) and the reason."""
    K = P.kernel
    if not K.spec.c0_refusal:
        return kappa_closed_form(P)
    if not interior_range(P.layers, support_radius(K.R, P.k)):
        raise SolveError(f"no interior layer for N = {P.layers}")
    n = default_layer(K, P.layers, P.k)[0] if P.layer is None else P.layer
    eps0 = layer_stats(K, n, P.layers, float(P.k)).eps_half
    return Table2Row(kernel=K.name, available=False, eps0=eps0, eps0_source="eps_rho(T/2), computed",
                     closed_form=TABLE2_NO_C0, note=K.spec.c0_refusal, layer=n)
