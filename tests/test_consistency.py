"""Consistency diagnostics checked against an independent point cloud built here."""

import math
from fractions import Fraction

import numpy as np
import pytest

from c0tool.core.consistency import consistency
from c0tool.core.kernels import get_kernel


def _cloud(shift_odd: float, R: float, k: float):
    """An infinite triangular lattice around the origin (d = 1), odd rows shifted by shift_odd."""
    H = R * k
    rows = int(H / (math.sqrt(3) / 2)) + 2
    pts = []
    for l in range(-rows, rows + 1):
        off = (0.5 if l % 2 else 0.0) + (shift_odd if l % 2 else 0.0)
        for j in range(-int(H) - 3, int(H) + 4):
            pts.append((j + off, l * math.sqrt(3) / 2))
    P = np.array(pts)
    r = np.hypot(P[:, 0], P[:, 1])
    keep = (r <= H * (1 + 1e-9)) & (r > 0)
    return P[keep], r[keep]


@pytest.mark.parametrize("name", ["monaghan", "morris", "wendland-c2", "wendland-c4"])
@pytest.mark.parametrize("tau, shift", [(Fraction(0), 0.0), (Fraction(1, 2), 0.5)])
def test_ratios_match_sums_over_an_independent_lattice(name, tau, shift):
    K = get_kernel(name)
    c = consistency(K, 1.0, tau, N=20)
    P, r = _cloud(shift, K.R, 1.0)
    V = math.sqrt(3) / 2
    x, y = P[:, 0], P[:, 1]
    gradW = K.dW(r, 1.0)[:, None] * (-P) / r[:, None]  # grad_i W(r_i - r_j), i at the origin
    # (12) for f = x, f = y: (m/rho) sum (f_i + f_j) grad_i W, f_i = 0
    assert c.neighbours == len(r)
    assert c.zeroth == pytest.approx(V * (K.W(0.0, 1.0) + K.W(r, 1.0).sum()), rel=1e-13)
    assert c.grad_x == pytest.approx(V * (x * gradW[:, 0]).sum(), rel=1e-12)
    assert c.grad_y == pytest.approx(V * (y * gradW[:, 1]).sum(), rel=1e-12)
    # (14) for u = y^2 as printed: m sum (u_i - u_j) W'/(rho_j r), exact value 2
    lap_seed = V * ((0.0 - y**2) * K.dW(r, 1.0) / r).sum()
    assert c.lap_y_seed == pytest.approx(lap_seed / 2, rel=1e-12)
    assert c.lap_y_morris == pytest.approx(2 * lap_seed / 2, rel=1e-12)


def test_the_printed_laplacian_is_about_half_and_the_factor_two_restores_it():
    for name in ("monaghan", "morris"):
        c = consistency(get_kernel(name))
        assert abs(c.lap_y_seed - 0.5) < 0.01 and abs(c.lap_y_morris - 1) < 0.01


def test_consistency_improves_with_more_neighbours():
    K = get_kernel("morris")
    errs = [abs(consistency(K, k, Fraction(0), N=40).grad_x - 1) for k in (0.8, 1.0, 1.5)]
    assert errs[2] < errs[0]


def test_no_interior_layer_is_a_clear_error():
    with pytest.raises(ValueError, match="no interior layer"):
        consistency(get_kernel("morris"), 1.0, Fraction(0), N=2)
