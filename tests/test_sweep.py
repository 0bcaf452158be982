"""The vectorised sweep (solve.sweep_kappa) and root rule (solve.solve_c0_many, quadratic_roots):
they agree with the scalar solve point by point and with high-precision roots."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from c0tool.core.kernels import get_kernel
from c0tool.core.solve import (BRANCHES, Problem, SolveError, layers_to_solve, quadratic_roots, solve, solve_c0_many, sweep_kappa,
                          sweep_sums)

rng = np.random.default_rng(20261213)


def _check_against_solve(K, sw, points, k, gamma, laplacian):
    shape = sw.kappa.shape
    for _ in range(points):
        i, j, l, m = (int(rng.integers(n)) for n in shape)
        sol = solve(Problem(kernel=K, k=k, layers=int(sw.N[m]), p=float(sw.Pi[l]), alpha=float(sw.alpha[j]),
                            eps0=float(sw.eps0[i]), gamma=gamma, laplacian=laplacian), with_equation=False)
        assert BRANCHES[sw.branch[i, j, l, m]] == sol.branch
        assert sw.layer[i, j, l, m] == sol.layer
        if sol.c0 is None:
            assert math.isnan(sw.kappa[i, j, l, m])
        else:
            assert abs(sw.kappa[i, j, l, m] - sol.c0) <= 1e-12 * sol.c0


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
def test_sweep_agrees_with_solve_at_k1(name):
    K = get_kernel(name)
    eps0 = np.sort(rng.uniform(1e-5, 0.2, 7))
    alpha = np.concatenate([[0.0], rng.uniform(0, 0.3, 5)])
    Pi = np.geomspace(1e-6, 10.0, 9) * rng.uniform(0.5, 2.0, 9)
    N = np.array([8, 13, 40, 1000])
    sw = sweep_kappa(K, eps0, alpha, Pi, N)
    assert sw.kappa.shape == (7, 6, 9, 4)
    assert np.isfinite(sw.kappa[sw.branch != 0]).all() and (sw.kappa[sw.branch != 0] > 0).all()
    _check_against_solve(K, sw, 40, 1.0, 1.0, "seed")


def test_sweep_agrees_with_solve_gamma_and_morris_laplacian():
    K = get_kernel("monaghan")
    sw = sweep_kappa(K, rng.uniform(1e-4, 0.1, 4), rng.uniform(0, 0.25, 4), rng.uniform(1e-3, 1, 4), [10, 25],
                     gamma=7.0, laplacian="morris")
    _check_against_solve(K, sw, 25, 1.0, 7.0, "morris")


def test_sweep_agrees_with_solve_k_not_1_largest_over_layers():
    K = get_kernel("wendland-c2")
    N = [5, 6]
    sums = sweep_sums(K, N, k=1.2)
    # every interior layer is searched, as solve does
    assert [[sl.layer for sl in g] for g in sums] == [layers_to_solve(K, 1.2, n)[0] for n in N]
    assert all(len(g) > 1 for g in sums)
    sw = sweep_kappa(K, [0.002, 0.02, 0.2], [0.0, 0.1], [1e-3, 0.05, 2.0], N, k=1.2, sums=sums)
    _check_against_solve(K, sw, 20, 1.2, 1.0, "seed")


def test_sweep_rejects_bad_grids():
    K = get_kernel("monaghan")
    with pytest.raises(SolveError):
        sweep_kappa(K, [0.01, -1.0], [0.1], [0.01], [10])
    with pytest.raises(SolveError):
        sweep_kappa(K, [0.01], [np.nan], [0.01], [10])
    with pytest.raises(SolveError):
        sweep_kappa(K, [0.01], [0.1], [0.01], [0])


def test_quadratic_roots_match_high_precision():
    n = 2000
    a = 10.0 ** rng.uniform(-8, 8, n) * rng.choice([-1, 1], n)
    b = 10.0 ** rng.uniform(-8, 8, n) * rng.choice([-1, 1], n)
    c = 10.0 ** rng.uniform(-8, 8, n) * rng.choice([-1, 1], n)
    lo, hi = quadratic_roots(a, b, c)
    with mpmath.workdps(50):
        for i in range(n):
            A, B, C = (mpmath.mpf(float(x[i])) for x in (a, b, c))
            disc = B * B - 4 * A * C
            if disc < 0:
                assert math.isnan(lo[i]) and math.isnan(hi[i])
                continue
            ref = sorted([(-B - mpmath.sqrt(disc)) / (2 * A), (-B + mpmath.sqrt(disc)) / (2 * A)])
            for got, r in zip((lo[i], hi[i]), ref):
                assert abs(got - float(r)) <= 4e-16 * abs(float(r)) + 1e-300


def test_solve_c0_many_is_the_smallest_positive_root_of_either_branch():
    n = 3000
    a = 10.0 ** rng.uniform(-6, 6, n)
    b = 10.0 ** rng.uniform(-6, 6, n) * rng.choice([-1, 0, 1], n)
    c = 10.0 ** rng.uniform(-6, 6, n) * rng.choice([-1, 0, 1], n)
    code, x = solve_c0_many(a, b, c, np.abs(c))
    with mpmath.workdps(50):
        for i in range(n):
            A, B, C = (mpmath.mpf(float(v[i])) for v in (a, b, c))
            cands = []
            for name, bb, cc in (("root", B, -C), ("magnitude", -B, C)):
                disc = bb * bb - 4 * A * cc
                if disc >= 0:
                    cands += [(r, name) for r in ((-bb + s * mpmath.sqrt(disc)) / (2 * A) for s in (1, -1)) if r > 0]
            if not cands:
                assert code[i] == 0 and math.isnan(x[i])
                continue
            r, name = min(cands)
            assert BRANCHES[code[i]] == name
            assert abs(x[i] - float(r)) <= 1e-14 * float(r)


def test_solve_c0_many_refuses_bad_coefficients():
    with pytest.raises(SolveError):
        solve_c0_many([1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(SolveError):
        solve_c0_many([1.0], [np.inf], [1.0], [1.0])
