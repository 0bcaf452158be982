"""Hard cases for the whole pipeline (issue 6): kernels, compaction, solve and the CLI.

Every case either agrees with an independent computation written here, or is refused with
a clear error (KernelError / SolveError / ValueError with a message; on the command line
exit 2 and one line on stderr). Never NaN, inf, a negative c0 or a warning (pytest turns
warnings into errors; the CLI's stderr is checked).

The independent computations do not use c0tool's numerics:

* ``brute_eps``: the density sum (11) by a direct loop over the lattice particles at an
  exact time tau = t/T (fractions for the positions, mpmath at 30 digits for W), with the
  kernel written out here from docs/method.md sec. 5 and normalised by mpmath quadrature;
* ``brute_grid``: the same sum, vectorised in numpy over a grid of times (for the max);
* ``brute_c0``: the sums S2, SV, SAV of docs/method.md sec. 4 / assembly's docstring by a
  loop over the neighbours in A (t = 0) and B, W' from sympy's derivative of the formula
  at 30 digits, the coefficients a, b, c, and the smallest positive root of
  a c0^2 = |c - b c0| from mpmath's polyroots;
* for R = 1, the paper's closed form of (34) (docs/method.md sec. 4).

Tolerances: eps to 1e-12 absolute (double sums of O(1) terms), c0 to 1e-9 relative (the
quadratic's root is well conditioned except where c cancels, which these cases avoid or
say so).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp

from c0tool.cli import main
from c0tool.core.compaction import Compaction
from c0tool.core.kernels import KernelError, get_kernel, user_kernel
from c0tool.core.solve import Problem, SolveError, solve

mpmath.mp.dps = 30
Q = sp.Symbol("q", nonnegative=True)

# the kernels of docs/method.md sec. 5, written out here (not taken from c0tool)
SHAPES = {
    "monaghan": ("Piecewise((2/3 - q**2 + q**3/2, q < 1), ((2 - q)**3/6, q <= 2), (0, True))", 2),
    "morris": ("Piecewise(((3 - q)**5 - 6*(2 - q)**5 + 15*(1 - q)**5, q < 1),"
               " ((3 - q)**5 - 6*(2 - q)**5, q < 2), ((3 - q)**5, q <= 3), (0, True))", 3),
}


class Ref:
    """A kernel for the independent computations: f, f' in mpmath and numpy, sigma by mpmath."""

    def __init__(self, shape: str, R):
        self.R = sp.nsimplify(R)
        expr = sp.sympify(shape, locals={"q": Q})
        # closed support: the formula on 0 <= q <= R, zero beyond
        self.expr = sp.Piecewise((expr, Q <= self.R), (0, True))
        self.f_mp = sp.lambdify(Q, self.expr, "mpmath")
        self.df_mp = sp.lambdify(Q, sp.diff(expr, Q), "mpmath")  # one-sided at R from inside
        self.f_np = sp.lambdify(Q, expr, "numpy")
        breaks = sorted({float(s) for pw in expr.atoms(sp.Piecewise) for _, c in pw.args
                         for rel in ([c] if isinstance(c, sp.Rel) else c.atoms(sp.Rel))
                         for s in (rel.lhs, rel.rhs) if s.is_number and 0 < s < self.R})
        pts = [0] + breaks + [mpmath.mpf(sp.Rational(self.R).p) / sp.Rational(self.R).q]
        integral = mpmath.quad(lambda x: self.f_mp(x) * x, pts)
        self.sigma = 1 / (2 * mpmath.pi * integral)


def _freq(n: int, l: int, N: int) -> int:
    """Shift of row n + l per period T (units of d): (16)-(19), walls at rest (u = 0)."""
    return -(N * N - n * n) if abs(n + l) > N else -l * (2 * n + l)


def _lattice(ref: Ref, k, n: int, N: int, tau: Fraction, band: Fraction = Fraction(0)):
    """(dx, dy^2, r, freq) of every particle j != i with r <= H at time tau, exactly."""
    kk = Fraction(k)
    H2 = (Fraction(sp.Rational(ref.R).p, sp.Rational(ref.R).q) * kk) ** 2 * (1 + band)
    L = int(math.isqrt(int(4 * H2 / 3)) + 1)
    out = []
    for l in range(-L, L + 1):
        dy2 = Fraction(3 * l * l, 4)
        if dy2 > H2:
            continue
        c = _freq(n, l, N)
        base = Fraction(l % 2, 2) + (c * tau) % 1
        X = math.isqrt(int(H2)) + 2
        for j in range(-X - 1, X + 2):
            dx = base + j
            r2 = dx * dx + dy2
            if r2 == 0 or r2 > H2:
                continue
            out.append((dx, dy2, r2, c))
    return out


def brute_eps(ref: Ref, k, n: int, N: int, tau: Fraction, band: Fraction = Fraction(0)):
    """eps_rho(tau, n) = (sqrt(3)/2) sigma/k^2 sum_j f(r_j/h) - 1, self term included.

    ``band``: particles with r^2 <= H^2 (1 + band) count as on the closed edge (the tool's
    documented SUPPORT_RTOL convention); needed where tau is a float that stands for an
    instant at which a particle is exactly on the edge.
    """
    kk = mpmath.mpf(Fraction(k).numerator) / Fraction(k).denominator
    R = mpmath.mpf(sp.Rational(ref.R).p) / sp.Rational(ref.R).q
    total = ref.f_mp(mpmath.mpf(0))
    for dx, dy2, r2, c in _lattice(ref, k, n, N, tau, band):
        total += ref.f_mp(min(mpmath.sqrt(mpmath.mpf(r2.numerator) / r2.denominator) / kk, R))
    return mpmath.sqrt(3) / 2 * ref.sigma / kk**2 * total - 1


def brute_grid(ref: Ref, k: float, n: int, N: int, M: int) -> np.ndarray:
    """eps_rho at tau = i/M, i < M, by direct summation in numpy (closed support, 1e-9)."""
    H = float(ref.R) * k
    tau = np.arange(M) / M
    total = np.full(M, float(ref.f_np(0.0)))
    L = int(H / (math.sqrt(3) / 2)) + 1
    for l in range(-L, L + 1):
        y2 = 0.75 * l * l
        if y2 > H * H * (1 + 2e-9):
            continue
        c = _freq(n, l, N)
        s = np.mod(c * tau, 1.0)
        for j in range(-int(H) - 2, int(H) + 3):
            x = j + 0.5 * (l % 2) + s
            r2 = x * x + y2
            inside = (r2 <= H * H * (1 + 2e-9)) & (r2 > 0)
            q = np.minimum(np.sqrt(r2) / k, float(ref.R))
            with np.errstate(all="ignore"):
                total += np.where(inside, np.broadcast_to(ref.f_np(q), q.shape), 0.0)
    return math.sqrt(3) / 2 * float(ref.sigma) / k**2 * total - 1


def brute_c0(ref: Ref, *, k, n: int, N: int, tau_B: Fraction, eps0, alpha=0.1, U=1, p, gamma=1,
             laplacian="seed"):
    """Smallest c0 > 0 with a c0^2 = |c - b c0| from sums over the neighbours (d = 1)."""
    mp = mpmath.mpf
    kk = mp(Fraction(k).numerator) / Fraction(k).denominator
    L = 1 if laplacian == "seed" else 2

    R = mp(sp.Rational(ref.R).p) / sp.Rational(ref.R).q

    def sums(tau):
        S2 = SV = SAV = mp(0)
        # band: a float tau_B can stand for an instant with a particle on the closed edge
        for dx, dy2, r2, c in _lattice(ref, k, n, N, tau, band=Fraction(2, 10**9)):
            r = mpmath.sqrt(mp(r2.numerator) / r2.denominator)
            dW = ref.sigma / kk**3 * ref.df_mp(min(r / kk, R))
            dxm = mp(dx.numerator) / dx.denominator
            S2 += dxm**2 * dW / r
            SV += c * dW / r
            if c * dx < 0:
                SAV += c * dxm**2 * dW / r**3
        return S2, SV, SAV

    S2A, SVA, SAVA = sums(Fraction(0))
    S2B, SVB, SAVB = sums(tau_B)
    e0, g, p, U, alpha = mp(eps0), mp(gamma), mp(p), mp(U), mp(alpha)
    e = e0 if gamma == 1 else ((1 + e0) ** g - 1) / g
    dy2 = mp(3) / 4
    a = -e * S2B / (1 + e0)
    b = alpha * kk * (U / N**2) * (SAVA - SAVB)
    c = -p * S2A - L * p * dy2 / 2 * SVA + (p * S2B + L * p * dy2 / 2 * SVB) / (1 + e0)
    return a, b, c, _smallest_root(a, b, c)


def _smallest_root(a, b, c):
    """Smallest x > 0 with a x^2 = |c - b x| (mpmath), or None."""
    if a == 0:
        return None
    roots = []
    for bb, cc in ((b, -c), (-b, c)):
        for x in mpmath.polyroots([a, bb, cc], extraprec=60):
            if abs(mpmath.im(x)) < mpmath.mpf(10) ** -20 and mpmath.re(x) > 0:
                roots.append(mpmath.re(x))
    return min(roots) if roots else None


def _default_p(N: int, U=1.0):
    """p from (9) with the tool's documented default nu = U B / 100 (d = 1)."""
    B = N * math.sqrt(3) / 2
    return 2 * (U * B / 100) * U / B**2


def cli(*argv):
    """c0tool's main() in process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def cli_json(*argv):
    code, out, err = cli(*argv, "--json")
    assert code == 0 and err == "", err
    obj = json.loads(out)  # allow_nan=False upstream: no NaN or inf can be in it
    return obj


def cli_error(*argv, fragment: str):
    code, out, err = cli(*argv)
    lines = err.strip().splitlines()
    assert code == 2 and out == "", (code, err)
    assert len(lines) == 1 and lines[0].startswith("c0tool: error:"), err
    assert fragment in lines[0], lines[0]
    return lines[0]


def check_solution(sol: dict, ref: Ref, *, k, n=None, N, eps0, p=None, alpha=0.1, gamma=1, rtol=1e-9):
    """The CLI's c0 against brute_c0 at the CLI's own arrangement B and layer."""
    assert sol["c0"] is not None and math.isfinite(sol["c0"]) and sol["c0"] > 0
    n = sol["layer"] if n is None else n
    assert sol["layer"] == n
    tB = sol["t_B"]
    tau_B = Fraction(1, 2) if abs(tB - 0.5) < 1e-12 else Fraction(0) if tB < 1e-12 else Fraction(tB)
    a, b, c, c0 = brute_c0(ref, k=k, n=n, N=N, tau_B=tau_B, eps0=eps0, alpha=alpha,
                           p=_default_p(N) if p is None else p, gamma=gamma)
    assert c0 is not None
    assert sol["c0"] == pytest.approx(float(c0), rel=rtol)
    assert sol["a"] == pytest.approx(float(a), rel=1e-9)


MORRIS = Ref(*SHAPES["morris"])
MONAGHAN = Ref(*SHAPES["monaghan"])


# -- eps0 at 1e-12 and 0.5 -------------------------------------------------------------------

def _closed_form_R1(W1, W2, *, eps0, p, alpha, U, N, gamma=1):
    """The paper's (34) for R = 1, k = 1 (docs/method.md sec. 4), with e(eps0) in place of eps0:
    [2 (c0^2 e + p d)/(1 + eps0) - (3/2) p d + (1/2) alpha c0 U/N^2] W'(d)
      - (sqrt(3)/2) (p d/(1 + eps0)) W'(sqrt(3)/2 d) = 0   (d = 1)."""
    e0 = mpmath.mpf(eps0)
    e = e0 if gamma == 1 else ((1 + e0) ** gamma - 1) / gamma
    A2 = 2 * e / (1 + e0) * W1
    B1 = alpha * U / (2 * N**2) * W1
    C0 = (2 * p / (1 + e0) - mpmath.mpf(3) / 2 * p) * W1 - mpmath.sqrt(3) / 2 * p / (1 + e0) * W2
    # the same equation as a c0^2 = |I(c0)| whatever the overall sign of F_A - F_B
    return _smallest_root(-A2, -B1, C0) if A2 < 0 else _smallest_root(A2, B1, -C0)


@pytest.mark.parametrize("eps0", [1e-12, 0.5])
@pytest.mark.parametrize("gamma", [1.0, 7.0])
def test_eps0_extremes_R1_against_the_papers_closed_form(eps0, gamma):
    # f = 1 - q^2 on q <= 1: W'(d) != 0, so the six-neighbour construction of the paper applies
    ref = Ref("1 - q**2", 1)
    N = 20
    sol = cli_json("solve", "--kernel-expr", "1 - q**2", "--support", "1", "--eps", repr(eps0),
                   "--gamma", repr(gamma))
    assert sol["t_B"] == 0.5 and sol["k"] == 1
    W1 = ref.sigma * ref.df_mp(mpmath.mpf(1))
    W2 = ref.sigma * ref.df_mp(mpmath.sqrt(3) / 2)
    c0 = _closed_form_R1(W1, W2, eps0=eps0, p=mpmath.mpf(_default_p(N)), alpha=mpmath.mpf("0.1"), U=1, N=N,
                         gamma=gamma)
    assert sol["c0"] == pytest.approx(float(c0), rel=1e-9)
    check_solution(sol, ref, k=1, N=N, eps0=eps0, gamma=gamma)


@pytest.mark.parametrize("eps0", [1e-12, 0.5])
def test_eps0_extremes_morris_against_brute_force(eps0):
    sol = cli_json("solve", "--kernel", "morris", "--eps", repr(eps0))
    check_solution(sol, MORRIS, k=1, N=20, eps0=eps0)
    # c0 ~ eps0^(-1/2) when the reaction dominates: 1e-12 needs c0 >> U
    if eps0 == 1e-12:
        assert sol["c0"] > 1e5


# -- N = 2 and N = 10^6 ----------------------------------------------------------------------

def test_N2_monaghan_only_layer_0_is_interior():
    sol = cli_json("solve", "--kernel", "monaghan", "--layers", "2")
    assert sol["layer"] == 0
    check_solution(sol, MONAGHAN, k=1, N=2, eps0=sol["eps0"])
    assert sol["eps0"] == pytest.approx(float(brute_eps(MONAGHAN, 1, 0, 2, Fraction(1, 2))), abs=1e-13)


@pytest.mark.slow  # about 1 s: the default suite stays under a minute; CI runs it with -m slow
def test_N2_morris_has_no_interior_layer_and_says_so():
    cli_error("solve", "--kernel", "morris", "--layers", "2", fragment="no interior layer")
    # with a layer named, the wall rows are in its support and it works
    sol = cli_json("solve", "--kernel", "morris", "--layers", "2", "--layer", "1", "--eps", "0.01")
    check_solution(sol, MORRIS, k=1, N=2, eps0=0.01)


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_N_million_k1_default_and_feasible_layers():
    N = 10**6
    sol = cli_json("solve", "--kernel", "morris", "--layers", str(N))
    check_solution(sol, MORRIS, k=1, N=N, eps0=sol["eps0"])
    for n in (0, 1, 100):
        st = cli_json("eps", "--kernel", "morris", "--layers", str(N), "--layer", str(n))
        assert st["eps_0"] == pytest.approx(float(brute_eps(MORRIS, 1, n, N, Fraction(0))), abs=1e-13)
        assert st["eps_half"] == pytest.approx(float(brute_eps(MORRIS, 1, n, N, Fraction(1, 2))), abs=1e-13)
        assert st["eps_max"] >= st["eps_half"] - 1e-15
    sol = cli_json("solve", "--kernel", "morris", "--layers", str(N), "--layer", "100", "--eps", "0.001")
    check_solution(sol, MORRIS, k=1, n=100, N=N, eps0=0.001)


def test_N_million_refusals_are_clear():
    N = str(10**6)
    # the middle layer (eps's default before the one default-layer rule of issue 12) moves too fast
    line = cli_error("eps", "--kernel", "morris", "--layers", N, "--layer", "500000", fragment="samples")
    assert "--layer" in line and "--layers" in line
    # the default is now the reference layer (n = 5), which is quick to search at any N
    st = cli_json("eps", "--kernel", "morris", "--layers", N)
    assert st["layer"] == 5 and st["t_max"] == pytest.approx(0.5, abs=1e-9)
    cli_error("solve", "--kernel", "morris", "--layers", N, "--layer", "500000", fragment="--layer")
    cli_error("solve", "--kernel", "morris", "--k", "1.5", "--layers", N, fragment="--layer n")
    sol = cli_json("solve", "--kernel", "morris", "--k", "1.5", "--layers", N, "--layer", "3")
    check_solution(sol, MORRIS, k=1.5, n=3, N=10**6, eps0=sol["eps0"])


def test_huge_N_does_not_build_a_list_of_layers():
    # 10^23 layers: an interior range, not a list (this was an out-of-memory kill)
    sol = cli_json("solve", "--kernel", "monaghan", "--layers", str(10**23))
    assert sol["layer"] == 4 and 0 < sol["c0"] < 1e-9


# -- k = 0.5 (few neighbours) and k = 3 (hundreds) -------------------------------------------------

def test_k_half_morris_few_neighbours():
    sol = cli_json("solve", "--kernel", "morris", "--k", "0.5", "--layers", "8")
    # H = 1.5 d: 6 neighbours at d in A; the search over the interior layers sets the layer
    check_solution(sol, MORRIS, k=0.5, N=8, eps0=sol["eps0"])
    st = cli_json("eps", "--kernel", "morris", "--k", "0.5", "--layers", "8", "--layer", str(sol["layer"]))
    grid = brute_grid(MORRIS, 0.5, sol["layer"], 8, 1 << 14)
    assert st["eps_max"] >= grid.max() - 1e-12
    assert st["eps_max"] == pytest.approx(float(brute_eps(MORRIS, 0.5, sol["layer"], 8, Fraction(st["t_max"]))), abs=1e-12)


def test_k_half_monaghan_neighbours_on_the_edge_give_a_zero():
    # H = d: the six neighbours sit where W'(2h) = 0, so a = 0: a clear refusal
    ref = MONAGHAN
    a, b, c, c0 = brute_c0(ref, k=Fraction(1, 2), n=4, N=20, tau_B=Fraction(1, 2), eps0=0.01, p=_default_p(20))
    assert a == 0 and c0 is None
    cli_error("solve", "--kernel", "monaghan", "--k", "0.5", fragment="a = 0")
    cli_error("solve", "--kernel", "monaghan", "--k", "0.4", fragment="holds no neighbour")


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_k3_hundreds_of_neighbours_with_wall_rows():
    sol = cli_json("solve", "--kernel", "morris", "--k", "3", "--layer", "10", "--eps", "0.01")
    assert sum(1 for _ in _lattice(MORRIS, 3, 10, 20, Fraction(0))) > 250
    check_solution(sol, MORRIS, k=3, n=10, N=20, eps0=0.01)


def test_k3_eps_statistics_against_brute_force():
    st = cli_json("eps", "--kernel", "monaghan", "--k", "3", "--layers", "20", "--layer", "4")
    assert st["eps_0"] == pytest.approx(float(brute_eps(MONAGHAN, 3, 4, 20, Fraction(0))), abs=1e-13)
    grid = brute_grid(MONAGHAN, 3.0, 4, 20, 1 << 13)
    assert st["eps_max"] >= grid.max() - 1e-13
    assert st["eps_max"] == pytest.approx(float(brute_eps(MONAGHAN, 3, 4, 20, Fraction(st["t_max"]))), abs=1e-13)


# -- layer n at 0, 1, N - 1, N -------------------------------------------------------------------

@pytest.mark.parametrize("n", [0, 1, 19, 20])
def test_layers_at_the_centre_line_and_the_wall(n):
    N = 20
    st = cli_json("eps", "--kernel", "monaghan", "--layer", str(n))
    assert st["eps_0"] == pytest.approx(float(brute_eps(MONAGHAN, 1, n, N, Fraction(0))), abs=1e-13)
    grid = brute_grid(MONAGHAN, 1.0, n, N, 1 << 14)
    assert st["eps_max"] >= grid.max() - 1e-13
    assert st["eps_max"] == pytest.approx(float(brute_eps(MONAGHAN, 1, n, N, Fraction(st["t_max"]))), abs=1e-12)
    sol = cli_json("solve", "--kernel", "monaghan", "--layer", str(n), "--eps", "0.01")
    check_solution(sol, MONAGHAN, k=1, n=n, N=N, eps0=0.01)
    if st["eps_max"] <= 0:  # near the wall: no compaction to take as eps0
        cli_error("solve", "--kernel", "monaghan", "--layer", str(n), fragment="--eps")


# -- user kernels -------------------------------------------------------------------------------------

STEP = "Piecewise((1, q < 0.5), (0.5, True))"  # a step, and non-zero at the edge R = 1


def test_step_kernel_eps_and_a_clear_refusal_to_solve():
    ref = Ref(STEP, 1)
    st = cli_json("eps", "--kernel-expr", STEP, "--support", "1", "--layer", "5")
    for key, tau in (("eps_0", Fraction(0)), ("eps_half", Fraction(1, 2))):
        assert st[key] == pytest.approx(float(brute_eps(ref, 1, 5, 20, tau)), abs=1e-13)
    # the six neighbours on the closed edge r = H at t = 0 count: that is the maximum (this
    # was reported below eps_0 before the jumps were handled)
    grid = brute_grid(ref, 1.0, 5, 20, 1 << 12)
    assert st["eps_max"] >= max(grid.max(), st["eps_0"]) - 1e-13
    assert st["eps_max"] == pytest.approx(float(brute_eps(ref, 1, 5, 20, Fraction(st["t_max"]))), abs=1e-13)
    # W' = 0 wherever it is defined: no pressure reaction, no c0
    cli_error("solve", "--kernel-expr", STEP, "--support", "1", "--eps", "0.01", fragment="a = 0")


JUMP = "Piecewise((2 - q, q < 1), (0.5*(2 - q), True))"  # jumps at q = 1, W' != 0


def test_discontinuous_kernel_against_brute_force():
    ref = Ref(JUMP, 2)
    st = cli_json("eps", "--kernel-expr", JUMP, "--support", "2", "--layer", "4")
    grid = brute_grid(ref, 1.0, 4, 20, 1 << 13)
    assert st["eps_max"] >= grid.max() - 1e-13
    assert st["eps_max"] == pytest.approx(float(brute_eps(ref, 1, 4, 20, Fraction(st["t_max"]))), abs=1e-12)
    sol = cli_json("solve", "--kernel-expr", JUMP, "--support", "2", "--eps", "0.01")
    check_solution(sol, ref, k=1, N=20, eps0=0.01)


EDGE = "1 - q/3"  # truncated at R = 2, where it is 1/3


@pytest.mark.parametrize("k", [1.0, 1.3])
def test_kernel_nonzero_at_the_support_edge(k):
    ref = Ref(EDGE, 2)
    N = 10
    st = cli_json("eps", "--kernel-expr", EDGE, "--support", "2", "--k", repr(k), "--layers", str(N), "--layer", "3")
    grid = brute_grid(ref, k, 3, N, 1 << 13)
    assert st["eps_max"] >= grid.max() - 1e-13
    # the maximum may be an instant with a particle on the edge: the float t_max stands for it
    at_max = brute_eps(ref, Fraction(k), 3, N, Fraction(st["t_max"]), band=Fraction(2, 10**9))
    assert st["eps_max"] == pytest.approx(float(at_max), abs=1e-12)
    assert st["eps_0"] == pytest.approx(float(brute_eps(ref, Fraction(k), 3, N, Fraction(0))), abs=1e-13)
    sol = cli_json("solve", "--kernel-expr", EDGE, "--support", "2", "--k", repr(k), "--layers", str(N),
                   "--layer", "3", "--eps", "0.01")
    check_solution(sol, ref, k=Fraction(k), n=3, N=N, eps0=0.01)


# W' = -16 pi q sin(8 pi q^2) sigma: zero where q^2 is a multiple of 1/4, i.e. at k = 1 at every
# distance of A (q^2 = i^2 + ij + j^2) and of B at T/2 (q^2 = j^2 + 3 l^2 / 4)
FLAT = "2 + cos(8*pi*q**2)"


@pytest.mark.parametrize("support, k, n", [("2", "1", 4), ("1.5", "1", 3), ("2", "1", 1)])
def test_kernel_whose_derivative_vanishes_at_every_lattice_distance(support, k, n):
    ref = Ref(FLAT, sp.nsimplify(support))
    a, b, c, c0 = brute_c0(ref, k=Fraction(k), n=n, N=20, tau_B=Fraction(1, 2), eps0=0.01, p=_default_p(20))
    assert abs(a) < 1e-25 and abs(b) < 1e-25 and abs(c) < 1e-25
    # the tool must see the exact zero (it used to solve round-off: c0 = 0.3048 for R = 1.5)
    cli_error("solve", "--kernel-expr", FLAT, "--support", support, "--k", k, "--eps", "0.01",
              "--layer", str(n), fragment="a = 0")
    st = cli_json("eps", "--kernel-expr", FLAT, "--support", support, "--k", k, "--layer", str(n))
    assert st["eps_0"] == pytest.approx(float(brute_eps(ref, Fraction(k), n, 20, Fraction(0))), abs=1e-12)


@pytest.mark.slow  # about 1 s: the default suite stays under a minute; CI runs it with -m slow
def test_derivative_vanishing_on_A_at_k2_where_the_maximum_is_A_itself():
    # k = 2: q^2 = (i^2 + ij + j^2)/4 keeps W' = 0 on all of A (not on the T/2 arrangement);
    # the maximum of eps is at t = 0, so B = A and a = 0 again
    ref = Ref(FLAT, 2)
    st = cli_json("eps", "--kernel-expr", FLAT, "--support", "2", "--k", "2", "--layer", "7")
    assert st["t_max"] == 0.0
    grid = brute_grid(ref, 2.0, 7, 20, 1 << 12)
    assert st["eps_max"] >= grid.max() - 1e-12
    a, b, c, c0 = brute_c0(ref, k=2, n=7, N=20, tau_B=Fraction(0), eps0=0.01, p=_default_p(20))
    assert abs(a) < 1e-25 and abs(b) < 1e-25 and abs(c) < 1e-25  # zero to 30 digits
    cli_error("solve", "--kernel-expr", FLAT, "--support", "2", "--k", "2", "--layer", "7", "--eps", "0.01",
              fragment="a = 0")
    a, b, c, c0 = brute_c0(ref, k=2, n=7, N=20, tau_B=Fraction(1, 2), eps0=0.01, p=_default_p(20))
    assert abs(a) > 1e-3  # ... while the T/2 arrangement would have had a reaction


def test_oscillating_kernel_positive_fraction_is_settled():
    # sin^2 bump: eps oscillates around 0 many times per period; this used to leak scipy's
    # "f(a) and f(b) must have different signs" as the error message
    expr = "1 + sin(4*pi*q**2)**2"
    ref = Ref(expr, 2)
    st = cli_json("eps", "--kernel-expr", expr, "--support", "2", "--layer", "4")
    grid = brute_grid(ref, 1.0, 4, 20, 1 << 15)
    assert st["positive_fraction"] == pytest.approx(float(np.mean(grid > 0)), abs=2e-3)
    assert st["eps_max"] >= grid.max() - 1e-12


@pytest.mark.parametrize("factor", ["1e150", "1e-400",
                                    *(pytest.param(f, marks=pytest.mark.slow) for f in ("1e-150", "1e300", "1e-320", "1e400"))])
def test_scale_of_the_kernel_is_irrelevant(factor):
    base = "(2 - q)**4*(1 + 2*q)"
    ref = Ref(base, 2)
    scaled = f"{factor}*{base}"
    st = cli_json("eps", "--kernel-expr", scaled, "--support", "2", "--layer", "4")
    st0 = cli_json("eps", "--kernel-expr", base, "--support", "2", "--layer", "4")
    for key in ("eps_0", "eps_half", "eps_mean", "eps_max", "t_max", "positive_fraction"):
        assert st[key] == pytest.approx(st0[key], rel=1e-13, abs=1e-15)
    assert st["eps_half"] == pytest.approx(float(brute_eps(ref, 1, 4, 20, Fraction(1, 2))), abs=1e-13)
    sol = cli_json("solve", "--kernel-expr", scaled, "--support", "2")
    sol0 = cli_json("solve", "--kernel-expr", base, "--support", "2")
    assert sol["c0"] == pytest.approx(sol0["c0"], rel=1e-12)
    check_solution(sol, ref, k=1, N=20, eps0=sol["eps0"])


def test_scale_inside_a_piecewise_is_irrelevant_too():
    inner = "Piecewise((1e400*(2/3 - q**2 + q**3/2), q < 1), (1e400*(2 - q)**3/6, True))"
    sol = cli_json("solve", "--kernel-expr", inner, "--support", "2")
    sol0 = cli_json("solve", "--kernel", "monaghan")
    assert sol["c0"] == pytest.approx(sol0["c0"], rel=1e-11)
    assert user_kernel(inner, 2).normalisation_error() < 1e-12


def test_library_user_kernel_scaled_matches_the_builtin():
    K = user_kernel("1e-150*" + SHAPES["monaghan"][0], 2)
    M = get_kernel("monaghan")
    r = np.linspace(0, 2.2, 101)
    assert np.allclose(K.W(r), M.W(r), rtol=1e-13, atol=0)
    assert np.allclose(K.dW(r), M.dW(r), rtol=1e-12, atol=1e-15)
    a = Compaction(K, 4, 20, 1.0).stats()
    b = Compaction(M, 4, 20, 1.0).stats()
    assert a.eps_max == pytest.approx(b.eps_max, abs=1e-15)


# -- refusals from the library ---------------------------------------------------------------------------

@pytest.mark.parametrize("expr, R, fragment", [
    ("q**(10**9)", 1, "exponents"),
    ("(1 - q)**1000000", 1, "exponents"),
    ("10**10**10", 1, "exponents"),
    ("__import__('os').getcwd()", 1, "only calls of"),
    ("os", 1, "not a function of q alone"),
    ("q.real", 1, "Attribute"),
    ("Heaviside(1 - q)", 1, "only calls of"),
    ("1/(q - 0.5)", 1, "not real and finite"),
    ("exp(q**64)", 2, "not real and finite"),
    ("1e-400*0*q", 1, "not positive"),
])
def test_bad_kernels_are_refused_quickly_and_clearly(expr, R, fragment):
    with pytest.raises(KernelError, match=None) as exc:
        user_kernel(expr, R)
    assert fragment in str(exc.value)


@pytest.mark.parametrize("kw, fragment", [
    (dict(eps0=1e-320), "double precision"),
    (dict(U=1e-320), "out of range"),
    (dict(U=1e300), "out of range"),
    (dict(d=1e-300), "double precision"),
    (dict(gamma=1e300, eps0=0.01), "double precision"),
    (dict(p=1e308), "out of range"),
])
def test_out_of_range_parameters_are_refused(kw, fragment):
    with pytest.raises(SolveError) as exc:
        solve(Problem(kernel=get_kernel("monaghan"), **kw), with_equation=False)
    assert fragment in str(exc.value)


@pytest.mark.parametrize("k", ["1e-300", "1e300", "100"])
def test_support_out_of_range_is_refused(k):
    for cmd in ("eps", "solve"):
        cli_error(cmd, "--kernel", "morris", "--k", k, fragment="--k")


def test_tiny_p_keeps_kappa_positive_in_the_table():
    # kappa = -A1 alpha + sqrt(A1^2 alpha^2 + A2 Pi) cancelled to 0 for small Pi
    obj = cli_json("table", "--kernels", "monaghan", "--p", "1e-300")
    row = obj["table"][0]
    A1, A2 = row["A1"], row["A2"]
    Pi = mpmath.mpf("1e-300")
    t = -mpmath.mpf(A1) * mpmath.mpf("0.1") if row["branch"] == "root" else mpmath.mpf(A1) * mpmath.mpf("0.1")
    expected = t + mpmath.sqrt(t * t + mpmath.mpf(A2) * Pi)
    assert row["kappa"] == pytest.approx(float(expected), rel=1e-12) and row["kappa"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("n", [0, 1, 5, 10, 19, 20])
def test_k3_every_layer_against_brute_force_slow(n):
    sol = cli_json("solve", "--kernel", "morris", "--k", "3", "--layer", str(n), "--eps", "0.01")
    check_solution(sol, MORRIS, k=3, n=n, N=20, eps0=0.01)
    st = cli_json("eps", "--kernel", "morris", "--k", "3", "--layer", str(n))
    grid = brute_grid(MORRIS, 3.0, n, 20, 1 << 13)
    assert st["eps_max"] >= grid.max() - 1e-13


@pytest.mark.slow
def test_N_million_large_feasible_layer_slow():
    N = 10**6
    sol = cli_json("solve", "--kernel", "morris", "--layers", str(N), "--layer", "10000", "--eps", "0.001")
    check_solution(sol, MORRIS, k=1, n=10000, N=N, eps0=0.001)


def test_k_not_1_with_an_astronomical_N_is_refused_with_the_layer_hint(run_cli):
    # found by the slow fuzz run in CI: len() of the range of interior layers overflowed
    code, out, err = run_cli("solve", "--kernel", "monaghan", "--json", "--layers", "99999999999999999999999",
                             "--k", "1.5")
    assert code == 2 and out == "" and "--layer" in err and len(err.strip().splitlines()) == 1


def test_a_layer_too_fast_to_draw_is_refused_not_aliased(run_cli, tmp_path):
    code, out, err = run_cli("plot", "--kernel", "morris", "--layers", "5000", "-o", str(tmp_path / "x.png"))
    assert code == 2 and "too fast to draw" in err and not (tmp_path / "x.png").exists()
    code, out, err = run_cli("plot", "--kernel", "morris", "--layers", "5000", "--layer", "0",
                             "-o", str(tmp_path / "y.png"))
    assert code == 0, err


@pytest.mark.parametrize("args", [
    ["--eps", "1e-320", "--alpha", "2.2250738585072014e-308"],  # found by the slow fuzz run in CI
    ["--eps", "1e-310"],
    ["--alpha", "1e-315"],
])
def test_subnormal_coefficients_are_refused_not_trusted(run_cli, args):
    code, out, err = run_cli("solve", "--kernel", "monaghan", "--json", *args)
    assert code == 2 and "double precision" in err and len(err.strip().splitlines()) == 1


def test_an_awkward_k_is_taken_as_its_decimal_rational_in_the_exact_equation():
    # found by the slow fuzz run: nsimplify turned k = 1.365563994232883 into a product of
    # radicals (2**(647/730)*...), and factoring those took 45 s; now k is 1365563994232883/10^15
    from fractions import Fraction

    from c0tool.core.assembly import neighbours, symbolic_imbalance
    from c0tool.core.kernels import get_kernel

    K, k = get_kernel("wendland-c2"), 1.365563994232883
    nA = neighbours(K, 5, 20, k, Fraction(0))
    nB = neighbours(K, 5, 20, k, Fraction(1, 2))  # h = k d enters through the artificial viscosity
    expr, _, _ = symbolic_imbalance(nA, nB, k=k, laplacian="seed")
    assert "alpha" in str(expr) and "**(" not in str(expr)


def test_a_root_near_the_end_of_double_precision_is_exact():
    # found by the slow fuzz run in CI: a ~ 4e-34, b ~ 3e-157, c ~ -9e-280; the raw products
    # in b^2 - 4ac lost digits and the residual check called it an internal error
    import mpmath

    from c0tool.core.kernels import get_kernel
    from c0tool.core.solve import Problem, solve

    s = solve(Problem(get_kernel("monaghan"), gamma=0.125, U=1.2565784628322583e-121, d=18002584076.0),
              with_equation=False)
    mpmath.mp.dps = 50
    a, b, c = map(mpmath.mpf, (s.a, s.b, s.c))
    assert s.branch == "magnitude" and c < 0
    exact = (b + mpmath.sqrt(b * b - 4 * a * c)) / (2 * a)  # positive root of a x^2 - b x + c
    assert abs(s.c0 - exact) / exact < 1e-15
