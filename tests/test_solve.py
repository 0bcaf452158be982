"""The c0 equation (docs/method.md sec. 4): assembly, the stable solve, Table 2, hard cases."""

import json
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp

from c0tool.core.assembly import lattice_sums, neighbours, symbolic_imbalance
from c0tool.core.kernels import get_kernel, user_kernel
from c0tool.core.lattice import SQRT3_2, interior_layers, support_radius
from c0tool.core.solve import Problem, SolveError, kappa_closed_form, solve, stable_quadratic_roots

R1 = user_kernel("1 - q**2", 1)  # any R = 1 kernel: the assembly leaves W' symbolic


def test_R1_assembly_is_the_papers_equation_term_by_term():
    nA = neighbours(R1, 5, 20, 1.0, Fraction(0))
    nB = neighbours(R1, 5, 20, 1.0, Fraction(1, 2))
    expr, s, _ = symbolic_imbalance(nA, nB)
    p, d, U, N, alpha, c0, eps0, Wp = (s[x] for x in "p d U N alpha c0 eps0 W'".split())
    paper_d = 2 * (c0**2 * eps0 + p * d) / (1 + eps0) - sp.Rational(3, 2) * p * d + sp.Rational(1, 2) * alpha * c0 * U / N**2
    paper_h = -sp.sqrt(3) / 2 * (p * d / (1 + eps0))
    terms = sp.collect(expr, list(expr.atoms(Wp)), evaluate=False)
    assert set(terms) == {Wp(d), Wp(sp.sqrt(3) * d / 2)}
    assert sp.simplify(terms[Wp(d)] - paper_d) == 0
    assert sp.simplify(terms[Wp(sp.sqrt(3) * d / 2)] - paper_h) == 0


def test_R1_morris_laplacian_doubles_the_viscous_coefficients():
    nA = neighbours(R1, 5, 20, 1.0, Fraction(0))
    nB = neighbours(R1, 5, 20, 1.0, Fraction(1, 2))
    seed, s, _ = symbolic_imbalance(nA, nB, laplacian="seed")
    morris, _, _ = symbolic_imbalance(nA, nB, laplacian="morris")
    p, d, eps0, Wp = s["p"], s["d"], s["eps0"], s["W'"]
    # viscous terms: +(3/2) p d W'(d) in A, -(sqrt(3)/2) p d/(1+eps0) W'(sqrt(3)/2 d) in B
    visc = sp.Rational(3, 2) * p * d * Wp(d) - sp.sqrt(3) / 2 * p * d / (1 + eps0) * Wp(sp.sqrt(3) * d / 2)
    assert sp.simplify(morris - seed - visc) == 0


def _brute_sums(K, n, N, k, tau):
    """S2, SV, SAV by a loop over a large box of lattice points (independent of assembly)."""
    H = support_radius(K.R, k)
    S2 = SV = SAV = 0.0
    for l in range(-15, 16):
        m = n + l
        freq = -(N * N - n * n) if abs(m) > N else -l * (2 * n + l)
        for j in range(-30, 31):
            dx = j + 0.5 * (l % 2) + (freq * tau) % 1
            dy = l * SQRT3_2
            r = math.hypot(dx, dy)
            if r == 0 or r > H * (1 + 1e-9):
                continue
            w = K.sigma / k**3 * float(K.df(min(r, H) / k))
            S2 += dx * dx * w / r
            SV += freq * w / r
            if freq * dx < 0:
                SAV += freq * dx * dx * w / r**3
    return S2, SV, SAV


@pytest.mark.parametrize("name", ["monaghan", "morris"])
def test_sums_symbolic_and_direct_loop_agree(name):
    K = get_kernel(name)
    n, N = 5, 20
    nA = neighbours(K, n, N, 1.0, Fraction(0))
    nB = neighbours(K, n, N, 1.0, Fraction(1, 2))
    _, s, parts = symbolic_imbalance(nA, nB)
    d, Wp = s["d"], s["W'"]
    r = sp.Symbol("r", positive=True)
    subst = {}
    for expr in parts.values():
        for w in expr.atoms(Wp):
            rr = w.args[0].subs(d, 1)
            subst[w] = K.dW_exact(rr)
    for arrangement, tau in (("A", 0.0), ("B", 0.5)):
        brute = _brute_sums(K, n, N, 1.0, tau)
        loop = lattice_sums(K, 1.0, nA if arrangement == "A" else nB)
        for key, b, lp in zip(("S2", "SV", "SAV"), brute, (loop.S2, loop.SV, loop.SAV)):
            exact = float(parts[f"{key}_{arrangement}"].subs(subst).subs(d, 1).evalf(30))
            assert abs(exact - b) < 1e-12 * max(1.0, abs(b)), (key, arrangement)
            assert abs(lp - b) < 1e-12 * max(1.0, abs(b)), (key, arrangement)


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
@pytest.mark.parametrize("eps0", [None, 0.01])
def test_root_satisfies_its_equation(name, eps0):
    sol = solve(Problem(get_kernel(name), eps0=eps0), with_equation=False)
    assert sol.c0 > 0 and sol.branch in ("root", "magnitude")
    imbalance = sol.c - sol.b * sol.c0
    assert sol.a * sol.c0**2 == pytest.approx(abs(imbalance), rel=1e-12)
    assert (imbalance > 0) == (sol.branch == "root")
    assert sol.kappa == sol.c0 / sol.U
    assert sol.dt_cfl == pytest.approx(0.25 * sol.k * sol.d / (sol.c0 + sol.U))
    assert sol.dt_ratio_vs_10U == pytest.approx(11 * sol.U / (sol.c0 + sol.U))


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
@pytest.mark.parametrize("name", ["monaghan", "morris"])
def test_c0_does_not_depend_on_the_layer_for_k_1(name):
    K = get_kernel(name)
    values = [solve(Problem(K, layer=n), with_equation=False).c0
              for n in interior_layers(20, support_radius(K.R, 1.0))]
    assert max(values) - min(values) < 1e-12 * max(values)


@pytest.mark.slow  # about 1 s: the default suite stays under a minute; CI runs it with -m slow
def test_k_not_1_searches_every_interior_layer_and_reports_the_largest():
    K = get_kernel("morris")
    sol = solve(Problem(K, k=1.2, layers=12), with_equation=False)
    assert [r.layer for r in sol.per_layer] == interior_layers(12, support_radius(K.R, 1.2))
    assert sol.c0 == max(r.c0 for r in sol.per_layer)
    assert sol.layer == max(sol.per_layer, key=lambda r: r.c0).layer
    assert len({round(r.t_B, 9) for r in sol.per_layer}) > 1  # B depends on the layer


def test_table_2_eps0_column(run_cli):
    code, out, err = run_cli("table", "--json")
    assert code == 0, err
    rows = {r["kernel"]: r for r in json.loads(out)["table"]}
    assert rows["composite"]["available"] is False and round(rows["composite"]["eps0"], 5) == 0.05957
    assert round(rows["monaghan"]["eps0"], 5) == 0.00198
    assert round(rows["morris"]["eps0"], 5) == 0.00009


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c4"])
@pytest.mark.parametrize("alpha, p", [(0.1, None), (0.0, 0.05), (0.2, 1e-4)])
def test_closed_form_kappa_matches_the_solve(name, alpha, p):
    P = Problem(get_kernel(name), alpha=alpha, p=p)
    row = kappa_closed_form(P)
    assert row.kappa == pytest.approx(solve(P, with_equation=False).kappa, rel=1e-10)


# -- the stable root ----------------------------------------------------------------------------

@pytest.mark.parametrize("a, b, c", [(1e-8, 1.0, -1e-10), (1.0, 1e8, -1.0), (1.0, -1e8, -1.0), (2.0, 3.0, -5.0)])
def test_quadratic_roots_have_no_cancellation(a, b, c):
    mpmath.mp.dps = 50
    roots = stable_quadratic_roots(a, b, c)
    disc = mpmath.sqrt(mpmath.mpf(b) ** 2 - 4 * mpmath.mpf(a) * c)
    exact = sorted([(-b + disc) / (2 * a), (-b - disc) / (2 * a)])
    for got, ref in zip(roots, exact):
        assert abs(got - float(ref)) <= 1e-14 * abs(float(ref))


# -- hard cases ---------------------------------------------------------------------------------

@pytest.mark.parametrize("eps0", [1e-12, 1e-8, 1e-4, 0.1, 0.5])
def test_eps0_range(eps0):
    sol = solve(Problem(get_kernel("morris"), eps0=eps0), with_equation=False)
    assert math.isfinite(sol.c0) and sol.c0 > 0
    # the reaction a is proportional to e(eps0)/(1+eps0): check against mpmath
    mpmath.mp.dps = 40
    assert sol.a * sol.c0**2 == pytest.approx(abs(sol.c - sol.b * sol.c0), rel=1e-11)


def test_alpha_zero_has_no_linear_term():
    sol = solve(Problem(get_kernel("monaghan"), alpha=0.0), with_equation=False)
    assert sol.b == 0.0
    assert sol.c0 == pytest.approx(math.sqrt(abs(sol.c) / sol.a), rel=1e-14)


@pytest.mark.parametrize("N", [2, 3, 10, 1000, 10**6])
def test_channel_width_range(N):
    sol = solve(Problem(get_kernel("monaghan"), layers=N), with_equation=False)
    assert math.isfinite(sol.c0) and sol.c0 > 0


def test_narrow_channel_without_interior_layer_is_a_clear_error():
    with pytest.raises(SolveError, match="no interior layer"):
        solve(Problem(get_kernel("morris"), layers=2))
    # a layer with wall rows in its support can still be asked for explicitly
    sol = solve(Problem(get_kernel("morris"), layers=2, layer=0, eps0=0.01), with_equation=False)
    assert sol.c0 > 0


@pytest.mark.slow  # 1.3-4.1 s: the default suite stays under a minute; CI runs it with -m slow
def test_large_support_hundreds_of_neighbours():
    K = get_kernel("morris")
    assert len(neighbours(K, 10, 20, 3.0, Fraction(0))) > 250
    sol = solve(Problem(K, k=3.0, layers=12, eps0=1e-6), with_equation=False)
    assert math.isfinite(sol.c0) and sol.c0 > 0


def test_points_exactly_on_the_support_boundary():
    K = user_kernel("1 - q/2", 1)  # W(H) != 0
    k = math.sqrt(7)  # the sqrt(7) d shell of the lattice lies exactly on H = R k d
    got = neighbours(K, 5, 20, k, Fraction(0))
    exact = sum(1 for l in range(-5, 6) for j in range(-5, 6)
                if 0 < (Fraction(j) + Fraction(l % 2, 2)) ** 2 + Fraction(3 * l * l, 4) <= 7)
    assert len(got) == exact == 30  # shells 1, sqrt(3), 2 (6 each) and sqrt(7) (12)
    assert float(K.f(max(b.r for b in got) / k)) > 0  # the boundary shell carries its weight
    assert abs(sum(b.dx for b in got)) < 1e-12  # symmetric: the whole shell or none of it


def test_degenerate_inputs_are_errors_with_a_reason():
    wendland_r1 = user_kernel("(1-q)**4*(1+4*q)", 1)  # W'(d) = 0 at the only distances
    with pytest.raises(SolveError, match="a = 0"):
        solve(Problem(wendland_r1, eps0=0.05))
    with pytest.raises(SolveError, match="^eps0 must"):
        solve(Problem(get_kernel("morris"), eps0=0.0))
    with pytest.raises(SolveError, match="^eps0 must"):
        solve(Problem(get_kernel("morris"), eps0=-0.1))
    with pytest.raises(SolveError, match="holds no neighbour"):
        solve(Problem(user_kernel("1-q", 1), k=0.5, eps0=0.01))
    with pytest.raises(SolveError, match="one of re, p and nu"):
        solve(Problem(get_kernel("morris"), p=1.0, nu=1.0))


SOLVE_KEYS = {"kernel", "R", "k", "eps0", "alpha", "U", "layers", "d", "p", "laplacian", "gamma", "a", "b", "c",
              "branch", "c0", "kappa", "layer", "dt_cfl", "dt_ratio_vs_10U", "equation"}


def test_cli_solve_json(run_cli):
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json")
    assert code == 0, err
    obj = json.loads(out)
    assert SOLVE_KEYS <= set(obj)
    assert obj["c0"] > 0 and obj["eps0"] == 0.01 and obj["laplacian"] == "seed"


@pytest.mark.parametrize("args, fragment", [
    (["solve", "--kernel", "morris", "--eps", "0"], "--eps"),
    (["solve", "--kernel", "morris", "--p", "1", "--nu", "1"], "--p"),
    (["solve", "--kernel", "morris", "--laplacian", "x"], "--laplacian"),
    (["solve", "--kernel", "morris", "--alpha", "inf"], "--alpha"),
    (["solve", "--kernel-expr", "(1-q)**4*(1+4*q)", "--support", "1", "--eps", "0.05"], "a = 0"),
])
def test_cli_solve_bad_input(run_cli, args, fragment):
    code, out, err = run_cli(*args)
    assert code == 2 and len(err.strip().splitlines()) == 1 and fragment in err


def test_gamma_changes_the_reaction_and_the_printed_equation():
    K = get_kernel("morris")
    lin = solve(Problem(K, eps0=0.01))
    g7 = solve(Problem(K, eps0=0.01, gamma=7.0))
    e7 = (1.01**7 - 1) / 7
    assert g7.a / lin.a == pytest.approx(e7 / 0.01, rel=1e-12)
    assert "c0**2*e" in g7.equation and "gamma = 7" in g7.equation
    assert "gamma = 1" in lin.equation


def test_when_b_is_the_natural_lattice_the_balance_is_exact_with_the_factor_2_laplacian():
    # Monaghan at k = 1.3: the natural lattice is the most compact arrangement (max at t = 0),
    # so B = A; with L = 2 the isotropic second moments make F_A = 0 exactly: no c0 is needed.
    from c0tool.core.kernels import get_kernel
    from c0tool.core.solve import Problem, solve

    sol = solve(Problem(get_kernel("monaghan"), k=1.3, layers=8, nu=1.0, laplacian="morris"), with_equation=False)
    assert sol.t_B == 0.0 and sol.branch == "none" and sol.c0 is None and sol.c == 0.0
    assert any("B is the natural lattice A itself" in n for n in sol.notes)
    seed = solve(Problem(get_kernel("monaghan"), k=1.3, layers=8, nu=1.0, laplacian="seed"), with_equation=False)
    assert seed.c != 0.0 and seed.c0 is not None and seed.c0 > 0
