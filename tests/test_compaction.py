"""The compaction function eps_rho(t, n): the paper's Table 1 and its claims, as checks."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from c0tool.core.compaction import Compaction, RowSum
from c0tool.core.kernels import get_kernel
from c0tool.core.lattice import interior_layers, layer_rows, row_periods, support_radius

# docs/method.md sec. 3, Table 1 (k = 1, interior layer): eps(0), eps(T/2), mean over T
TABLE_1 = {
    "monaghan": (-0.004120, 0.001984, -0.001275),
    "morris": (-0.000131, 0.000094, -0.000043),
}


@pytest.mark.parametrize("name", sorted(TABLE_1))
@pytest.mark.parametrize("n", [2, 5, 10, 17])
def test_table_1_to_the_printed_decimals(name, n):
    st_ = Compaction(get_kernel(name), n, 20, 1.0).stats()
    got = (round(st_.eps_0, 6), round(st_.eps_half, 6), round(st_.eps_mean, 6))
    assert got == TABLE_1[name]


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
def test_mean_is_exact_against_dense_sampling(name):
    c = Compaction(get_kernel(name), 5, 20, 1.0)
    M = 1 << 17
    dense = c.eps_direct(np.arange(M) / M).mean()  # periodic trapezoid rule
    assert abs(c.mean() - dense) < 1e-10


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
@pytest.mark.parametrize("k", [0.7, 1.0, 1.3, 2.0])
def test_fast_evaluation_agrees_with_direct_summation(name, k):
    c = Compaction(get_kernel(name), 4, 20, k)
    tau = np.random.default_rng(1).random(3000)
    assert np.max(np.abs(c.eps(tau) - c.eps_direct(tau))) < 1e-13


def test_row_mean_is_the_line_integral():
    K = get_kernel("morris")
    row = RowSum(K, 0.75, 0.5, 1.0)
    M = 1 << 16
    assert abs(row.mean() - row.direct(np.arange(M) / M).mean()) < 1e-12


@pytest.mark.parametrize("name", ["monaghan", "morris"])
def test_claim_mean_same_for_interior_layers_except_a_row_at_rest(name):
    K = get_kernel(name)
    H = support_radius(K.R, 1.0)
    means = {n: Compaction(K, n, 20, 1.0).mean() for n in interior_layers(20, H)}
    reference = means[5]
    for n, m in means.items():
        rows = layer_rows(n, 20, H)
        at_rest = any(r.freq == 0 and r.l != 0 for r in rows)
        if at_rest:  # n = 1: row l = -2n moves with the particle (u_{-1} = u_1)
            assert n == 1
            assert abs(m - reference) > 1e-6
            # the true value there, by an independent dense sampling
            c = Compaction(K, n, 20, 1.0)
            M = 1 << 16
            assert abs(m - c.eps_direct(np.arange(M) / M).mean()) < 1e-10
        else:
            assert abs(m - reference) < 1e-13


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
@pytest.mark.parametrize("n", [0, 3, 10])
def test_claim_maximum_at_half_period_for_k_1(name, n):
    s = Compaction(get_kernel(name), n, 20, 1.0).stats()
    assert abs(s.t_max - 0.5) < 1e-9
    assert s.eps_max == pytest.approx(s.eps_half, abs=1e-15)


@pytest.mark.parametrize("name, k", [("morris", 1.2), ("monaghan", 1.5),
                                     pytest.param("morris", 2.0, marks=pytest.mark.slow)])  # 1.3 s: slow set
def test_for_k_not_1_the_maximum_is_elsewhere_and_depends_on_the_layer(name, k):
    K = get_kernel(name)
    found = {}
    for n in (0, 5, 8):
        c = Compaction(K, n, 40, k)
        s = c.stats()
        assert abs(s.t_max - 0.5) > 1e-3
        assert s.eps_max > s.eps_half + 1e-9
        # the refined maximum beats a sampling 16x denser than the search's
        M = 16 * s.samples
        dense = c.eps(np.arange(M) / M)
        assert dense.max() <= s.eps_max + 1e-15
        # t_max is the stationary point to 1e-9 in t/T: d eps/d tau changes sign across it
        assert c.deps(s.t_max - 1e-9) > 0 > c.deps(s.t_max + 1e-9)
        # and eps is no larger 1e-9 away (to the 2 ulp with which eps ~ 1 - 1 is rounded)
        assert c.eps_direct(s.t_max + 1e-9) <= s.eps_max + 2 * np.finfo(float).eps
        assert c.eps_direct(s.t_max - 1e-9) <= s.eps_max + 2 * np.finfo(float).eps
        found[n] = s.t_max
    assert len({round(t, 6) for t in found.values()}) > 1


def test_positive_fraction_against_dense_sampling():
    c = Compaction(get_kernel("morris"), 6, 20, 1.0)
    s = c.stats()
    M = 1 << 18
    dense = float(np.mean(c.eps(np.arange(M) / M) > 0))
    assert abs(s.positive_fraction - dense) < 1e-4
    assert 0 < s.positive_fraction < 1


@pytest.mark.parametrize("kernel, n, k", [("morris", 6, 1.0), ("monaghan", 4, 1.0)])
def test_positive_fraction_roots_match_a_scalar_root_finder(kernel, n, k):
    """The vectorised bisection locates every sign change where scipy's brentq does, one by
    one, to the resolution round-off allows: a sum of ~100 terms near 1 is known to about
    1e-14, which moves a root by 1e-14 / |d eps/d tau| (morris n = 6 has a crossing with
    slope 2e-4: 5e-11). A wrong side of a bracket would be off by up to 1/M ~ 1e-3."""
    from scipy.optimize import brentq

    c = Compaction(get_kernel(kernel), n, 20, k)
    M = c.samples_needed()
    tau = np.arange(M) / M
    e = c.eps(tau)
    pos = e > 0
    total = float(np.count_nonzero(pos & np.roll(pos, -1))) / M
    changes = np.nonzero(pos != np.roll(pos, -1))[0]
    assert changes.size >= 2
    resolution = 0.0
    for i in changes:
        a, b = tau[i], tau[i] + 1.0 / M
        fa, fb = float(c.eps_direct(a)), float(c.eps_direct(b))
        if (fa > 0) == (fb > 0):
            total += 1.0 / M if fa > 0 else 0.0
            continue
        root = brentq(lambda t: float(c.eps_direct(t)), a, b, xtol=1e-15)
        total += (root - a) if fa > 0 else (b - root)
        resolution += 2e-15 + 1e-14 / abs(float(c.deps(root)))
    assert c._positive_fraction(tau, e) == pytest.approx(total, abs=resolution)


def test_wall_layers_are_modelled_not_extrapolated():
    K = get_kernel("morris")
    H = support_radius(K.R, 1.0)
    rows = layer_rows(19, 20, H)
    walls = [r for r in rows if r.wall]
    assert [r.l for r in walls] == [2, 3]
    assert all(r.freq == -(20**2 - 19**2) for r in walls)
    s19 = Compaction(K, 19, 20, 1.0).stats()
    s10 = Compaction(K, 10, 20, 1.0).stats()
    assert s19.eps_half != pytest.approx(s10.eps_half, abs=1e-9)


def test_periods_are_commensurate_with_T():
    n, N = 3, 20
    T = row_periods(n, N, 3.0, d=0.5, U=2.0)
    full = 0.5 * N**2 / 2.0
    for l, Tl in T.items():
        if math.isfinite(Tl):
            ratio = full / Tl
            assert ratio == pytest.approx(round(ratio), abs=1e-9)
            assert round(ratio) == (abs(l * (2 * n + l)) if abs(n + l) <= N else N * N - n * n)


# -- properties -------------------------------------------------------------------------------

KERNELS = ["monaghan", "morris", "wendland-c2"]


@settings(max_examples=25, deadline=None)
@given(
    name=st.sampled_from(KERNELS),
    k=st.floats(0.5, 2.0),
    N=st.integers(2, 30),
    data=st.data(),
)
@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_properties_periodic_mean_bounded_and_shift_invariant(name, k, N, data):
    n = data.draw(st.integers(0, N))
    c = Compaction(get_kernel(name), n, N, k)
    tau = np.random.default_rng(n).random(64)
    e = c.eps(tau)
    assert np.allclose(c.eps(tau + 1.0), e, rtol=0, atol=1e-13)  # T-periodic
    assert np.allclose(c.eps(tau + 3.0), e, rtol=0, atol=1e-13)
    if c.samples_needed() <= 1 << 16:
        s = c.stats()
        assert s.eps_min - 1e-15 <= s.eps_mean <= s.eps_max + 1e-15
        assert s.eps_min - 1e-15 <= s.eps_0 <= s.eps_max + 1e-15
    # shifting every row by whole cells changes nothing
    shifts = {r.l: data.draw(st.floats(0, 1)) for r in c.rows}
    whole = {l: s + data.draw(st.integers(-5, 5)) for l, s in shifts.items()}
    assert abs(float(c.from_shifts(shifts)) - float(c.from_shifts(whole))) < 1e-13
