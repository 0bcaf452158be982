import math

import numpy as np
import pytest
import sympy as sp

from c0tool.core.kernels import KernelError, builtin_names, get_kernel, user_kernel

AVAILABLE = ["monaghan", "morris", "wendland-c2", "wendland-c4", "composite"]


@pytest.mark.parametrize("name", AVAILABLE)
def test_derived_normalisation_equals_the_printed_one(name):
    K = get_kernel(name)
    assert sp.simplify(K.sigma_exact - sp.sympify(K.spec.printed_norm)) == 0


@pytest.mark.parametrize("name", AVAILABLE)
def test_kernel_integrates_to_one_over_the_plane(name):
    assert get_kernel(name).normalisation_error() < 1e-12


@pytest.mark.parametrize("name", AVAILABLE)
def test_numpy_forms_match_the_exact_forms(name):
    K = get_kernel(name)
    W = sp.lambdify(K.q, K.shape, "mpmath")
    dW = sp.lambdify(K.q, K.dshape, "mpmath")
    q = np.linspace(0, K.R, 997)
    f_ref = np.array([float(W(x)) for x in q])
    df_ref = np.array([float(dW(x)) for x in q])
    scale = abs(f_ref).max()
    assert np.max(np.abs(K.f(q) - f_ref)) < 1e-13 * scale
    assert np.max(np.abs(K.df(q) - df_ref)) < 1e-13 * np.abs(df_ref).max()


def test_kernel_is_zero_outside_its_support_and_W_scales_with_h():
    K = get_kernel("morris")
    assert K.f(np.array([3.0001, 4.0, 100.0])).tolist() == [0.0, 0.0, 0.0]
    r, h = 0.7, 0.35
    assert K.W(r, h) == pytest.approx(K.sigma / h**2 * float(K.f(r / h)), rel=1e-15)
    assert K.dW(r, h) == pytest.approx(K.sigma / h**3 * float(K.df(r / h)), rel=1e-15)
    # W' < 0 inside the support (docs/method.md sign convention)
    assert np.all(K.df(np.linspace(0.01, 2.99, 100)) < 0)


def test_monaghan_values_by_hand():
    K = get_kernel("monaghan")
    # 15/(7 pi) * (2-q)^3/6 at q = 1.5
    assert float(K.W(1.5)) == pytest.approx(15 / (7 * math.pi) * 0.5**3 / 6, rel=1e-14)
    assert float(K.W(0.0)) == pytest.approx(10 / (7 * math.pi), rel=1e-14)


def test_composite_shape_constant_is_the_one_that_normalises_the_printed_factor():
    # (22a): W = 15/(13 d^2) (1 - q^2)^2 (1 - c q^2); the OCR shows "(4 - 5..)" and "52" for c.
    # With the printed factor 15/13, int W dA = 1 fixes c, and it is 4 - 52/(5 pi).
    q, c = sp.symbols("q c", positive=True)
    total = sp.Rational(15, 13) * 2 * sp.pi * sp.integrate((1 - q**2) ** 2 * (1 - c * q**2) * q, (q, 0, 1))
    assert sp.solve(sp.Eq(total, 1), c) == [4 - sp.Rational(52, 5) / sp.pi]
    K = get_kernel("composite")
    assert K.spec.printed_norm == "15/13" and K.R == 1.0
    assert sp.simplify(K.shape - (1 - K.q**2) ** 2 * (1 - (4 - sp.Rational(52, 5) / sp.pi) * K.q**2)) == 0


def test_composite_gradient_vanishes_at_the_six_neighbours():
    # the reason (34) has no solution with (22a): W'(d) = 0 at every natural-lattice neighbour
    K = get_kernel("composite")
    assert K.dW_exact(1) == 0 and float(K.df(np.array(1.0))) == 0.0
    assert K.spec.c0_refusal and "(22b)" in K.spec.c0_refusal and "--kernel-expr" in K.spec.c0_refusal


def test_builtin_names_filters():
    assert builtin_names() == ["monaghan", "morris", "wendland-c2", "wendland-c4", "composite"]
    assert builtin_names(available=True) == builtin_names()
    assert "composite" not in builtin_names(solvable=True)
    assert builtin_names(solvable=True) == ["monaghan", "morris", "wendland-c2", "wendland-c4"]


def test_user_kernel_is_normalised_and_closed_at_its_support():
    K = user_kernel("(1-q)**4*(1+4*q)", 1)
    assert K.sigma_exact == 7 / sp.pi
    assert K.normalisation_error() < 1e-12
    edge = user_kernel("1 - q/2", 1)  # non-zero at q = R
    assert float(edge.f(1.0)) == 0.5
    assert float(edge.f(1.0 + 1e-13)) == 0.5  # rounding of an exact boundary point
    assert float(edge.f(1.001)) == 0.0


def test_user_kernel_without_closed_form_integral_uses_quadrature():
    K = user_kernel("exp(-q**2)", 3)
    assert K.normalisation_error() < 1e-12


def test_discontinuous_user_kernel():
    K = user_kernel("Piecewise((1, q < 0.5), (0.25, True))", 1)
    # 2 pi (1 * 0.125 + 0.25 * (0.5 - 0.125)) = 7 pi / 16
    assert sp.simplify(K.sigma_exact - 16 / (7 * sp.pi)) == 0
    assert K.normalisation_error() < 1e-12


@pytest.mark.parametrize(
    "expr, support, message",
    [
        ("(1-q", 1, "not valid syntax"),
        ("q*x", 1, "not a function of q alone"),
        ("-(1-q)", 1, "not positive"),
        ("0", 1, "not positive"),
        ("q**-3", 1, "not real and finite"),
        ("log(q)", 1, "not real and finite"),
        ("sqrt(q-0.5)", 1, "not real and finite"),
        ("1-q", 0, "positive finite"),
        ("1-q", -1, "positive finite"),
        ("1-q", float("inf"), "positive finite"),
        ("", 1, "empty"),
    ],
)
def test_user_kernel_errors_name_the_problem(expr, support, message):
    with pytest.raises(KernelError, match=message):
        user_kernel(expr, support)


def test_unknown_kernel():
    with pytest.raises(KernelError, match="unknown kernel 'foo'"):
        get_kernel("foo")


@pytest.mark.parametrize("expr", ["-(Piecewise((q, q < 0.5), (True, True)))", "(q < 1)*(1 - q)", "1 - q + True"])
def test_a_condition_outside_a_piecewise_pair_is_refused(expr):
    # found by the CLI fuzz (a boolean Piecewise value made sympy warn, which is exit 1 under -W error)
    with pytest.raises(KernelError, match="only as the condition of a Piecewise pair"):
        user_kernel(expr, 1.0)


def test_piecewise_conditions_are_still_accepted():
    K = user_kernel("Piecewise(((1 - q)**2, q < 1), (0, True))", 1.0)
    assert abs(K.normalisation_error()) < 1e-12
