"""Smoothing kernels W(r, h) in two dimensions, each generated from one description.

A kernel is described once, by its *shape* f(q) (a sympy expression in q = r/h,
possibly a ``Piecewise``) and its dimensionless support R. Everything else is
derived from that description, never written by hand:

* the 2-D normalisation  sigma = 1 / (2 pi int_0^R f(q) q dq), so that
  W(r, h) = sigma / h^2 * f(r/h) integrates to 1 over the plane;
* W and dW/dr as exact sympy expressions;
* fast vectorised numpy versions of f(q) and f'(q) (piecewise polynomials are
  evaluated by Horner's rule on each interval, in a basis local to the interval,
  so that the spline pieces do not lose digits to cancellation near the edge of
  the support).

The support is closed: f is evaluated for 0 <= q <= R, and is zero for q > R, so
a kernel that does not vanish at q = R (allowed for user kernels) is treated as
the paper's sums do (neighbours with r_ij <= H). Points on the boundary in exact
arithmetic are recognised with a relative tolerance ``SUPPORT_RTOL``.

sympy is imported only when a kernel is first built, so that importing this module
stays cheap. The numeric description of a piecewise polynomial kernel (R, sigma, the
breakpoints, the coefficients of every piece, the formula text) is kept in the on-disk
cache of :mod:`c0tool.core.cache`, keyed by the shape, the support and the code and library
versions; a kernel loaded from there builds its exact (sympy) forms only when they are
asked for, from the same description.
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property
from tokenize import TokenError
from typing import Callable

import numpy as np

from .errors import InputError

#: Relative tolerance on the support radius: a point with r <= H (1 + SUPPORT_RTOL)
#: is inside the closed support. Lattice distances that equal H in exact arithmetic
#: differ from it by a few ulps after rounding; distances that are really outside
#: are at least ~1e-3 H away for any lattice and k of practical interest.
SUPPORT_RTOL = 1e-9


@contextmanager
def _shape_errors(spec: KernelSpec):
    """sympy, lambdify or mpmath could not handle the shape (or its derivative): the
    formula is the cause, so it is bad input (KernelError), not the tool's fault."""
    try:
        yield
    except (NameError, NotImplementedError, TypeError, AttributeError, RecursionError,
            OverflowError, ZeroDivisionError) as exc:
        raise KernelError(f"kernel expression {spec.shape!r} cannot be used ({type(exc).__name__}: {exc})") from None


class KernelError(InputError):
    """A kernel description is invalid or the kernel is not available (bad input: exit 2)."""


@dataclass(frozen=True)
class KernelSpec:
    """The one description of a kernel: its shape f(q) and support R.

    Parameters
    ----------
    name : str
        Identifier used on the command line.
    shape : str
        sympy-parsable expression in ``q`` for the unnormalised shape f(q) on
        0 <= q <= R (may be a ``Piecewise``).
    support : str
        Dimensionless support radius R (as text, so that "2" stays exact).
    title, reference : str
        Human-readable name and literature reference.
    printed_norm : str or None
        The normalisation as printed in the literature (text), checked against
        the derived one in the tests.
    available : bool
        False for a kernel that is known by name only (see ``unavailable_reason``).
    c0_refusal : str
        Non-empty for a kernel that serves eps_rho but not the c0 equation (34): the
        one-line reason, raised as ``SolveError`` by :mod:`c0tool.core.solve`.
    """

    name: str
    shape: str
    support: str
    title: str = ""
    reference: str = ""
    printed_norm: str | None = None
    available: bool = True
    unavailable_reason: str = ""
    c0_refusal: str = ""

    @property
    def solvable(self) -> bool:
        """True when the c0 equation (34) can be set up with this kernel."""
        return self.available and not self.c0_refusal


_BUILTIN_SPECS: dict[str, KernelSpec] = {
    spec.name: spec
    for spec in [
        KernelSpec(
            name="monaghan",
            shape="Piecewise((2/3 - q**2 + q**3/2, q < 1), ((2 - q)**3/6, True))",
            support="2",
            title="Monaghan cubic spline",
            reference="Monaghan & Lattanzio 1985; Monaghan 1992, ARA&A 30, 543 (paper eq. 23)",
            printed_norm="15/(7*pi)",
        ),
        KernelSpec(
            name="morris",
            shape=(
                "Piecewise(((3 - q)**5 - 6*(2 - q)**5 + 15*(1 - q)**5, q < 1),"
                " ((3 - q)**5 - 6*(2 - q)**5, q < 2), ((3 - q)**5, True))"
            ),
            support="3",
            title="Morris quintic spline",
            reference="Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214 (paper eq. 24)",
            printed_norm="7/(478*pi)",
        ),
        KernelSpec(
            name="wendland-c2",
            shape="(1 - q/2)**4*(2*q + 1)",
            support="2",
            title="Wendland C2",
            reference="Wendland 1995, Adv. Comput. Math. 4, 389; Dehnen & Aly 2012",
            printed_norm="7/(4*pi)",
        ),
        KernelSpec(
            name="wendland-c4",
            shape="(1 - q/2)**6*(35*q**2/12 + 3*q + 1)",
            support="2",
            title="Wendland C4",
            reference="Wendland 1995, Adv. Comput. Math. 4, 389; Dehnen & Aly 2012",
            printed_norm="9/(4*pi)",
        ),
        KernelSpec(
            name="composite",
            # (22a) as read from the source (docs/method.md, "Kernels"): the printed factor
            # 15/(13 d^2) with the shape constant 4 - 52/(5 pi) normalises it exactly
            shape="(1 - q**2)**2*(1 - (4 - 52/(5*pi))*q**2)",
            support="1",
            title="Composite kernel (22a)",
            reference="Potapov & Reshetnikova 2021 (paper eq. 22a)",
            printed_norm="15/13",
            c0_refusal=(
                "the composite kernel has no c0 equation: the gradient function (22b) the paper "
                "uses with it is illegible in the source, and dW/dr of (22a) vanishes at r = d, "
                "so (34) has no solution; pass your own kernel with --kernel-expr EXPR --support R"
            ),
        ),
    ]
}


def builtin_names(*, available: bool = False, solvable: bool = False) -> list[str]:
    """Names of the kernels c0tool knows, in a fixed order.

    Parameters
    ----------
    available : bool
        Only kernels that can be built (they serve eps_rho, Table 1 and the figures).
    solvable : bool
        Only kernels that also serve the c0 equation (34) (``solve``, Table 2's c0).

    Examples
    --------
    >>> builtin_names()
    ['monaghan', 'morris', 'wendland-c2', 'wendland-c4', 'composite']
    >>> builtin_names(solvable=True)
    ['monaghan', 'morris', 'wendland-c2', 'wendland-c4']
    """
    return [name for name, spec in _BUILTIN_SPECS.items()
            if (spec.available or not (available or solvable)) and (spec.solvable or not solvable)]


def builtin_spec(name: str) -> KernelSpec:
    try:
        return _BUILTIN_SPECS[name]
    except KeyError:
        raise KernelError(
            f"unknown kernel {name!r}; choose one of {', '.join(_BUILTIN_SPECS)}"
        ) from None


@dataclass
class _Piece:
    """f on [lo, hi) as a polynomial in (q - origin): coefficients, highest power first."""

    lo: float
    hi: float
    coeffs: np.ndarray
    origin: float


def _horner_evaluator(pieces: list[_Piece], support: float) -> Callable[[np.ndarray], np.ndarray]:
    """Vectorised evaluator of a piecewise polynomial on [0, support], zero beyond."""
    edges = np.array([p.lo for p in pieces[1:]], dtype=float)
    degree = max(len(p.coeffs) for p in pieces) - 1
    table = np.zeros((len(pieces) + 1, degree + 1))  # last row: zero polynomial beyond R
    for i, p in enumerate(pieces):
        table[i, degree + 1 - len(p.coeffs):] = p.coeffs
    origins = np.array([p.origin for p in pieces] + [0.0])
    limit = support * (1.0 + SUPPORT_RTOL)

    def evaluate(q):
        q = np.asarray(q, dtype=float)
        idx = np.searchsorted(edges, q, side="right")
        idx = np.where(q > limit, len(pieces), idx)
        u = np.minimum(q, support) - origins[idx]
        c = table[idx]  # gathers one row of coefficients per point
        out = c[..., 0].copy()
        for j in range(1, degree + 1):
            out *= u
            out += c[..., j]
        return out

    return evaluate


class Kernel:
    """A 2-D smoothing kernel W(r, h) = sigma / h^2 f(r/h), support r <= R h.

    Built from a :class:`KernelSpec`; see the module docstring for what is derived.
    Units: r and h are lengths in the same unit; W has units 1/length^2 and dW/dr
    1/length^3. With use_cache (default) the numeric description of a piecewise
    polynomial kernel is read from, or written to, the on-disk cache; ``fingerprint``
    then identifies it in the keys of results cached from it (None otherwise).
    """

    def __init__(self, spec: KernelSpec, use_cache: bool = True):
        if not spec.available:
            raise KernelError(spec.unavailable_reason)
        self.spec = spec
        self.name = spec.name
        self._sym: dict | None = None
        data = _load_numeric(spec) if use_cache else None
        if data is None:
            data = self._derive()
            if use_cache and data["pieces"] is not None:
                from . import cache

                cache.store("kernel", _cache_inputs(spec), data, libraries=_KERNEL_LIBRARIES)
        self._adopt(data)

    def _derive(self) -> dict:
        """Everything numeric from the description, with sympy (the cold path)."""
        spec = self.spec
        sp = _sympy()
        q = sp.Symbol("q", nonnegative=True)
        try:
            R_exact = sp.nsimplify(sp.sympify(spec.support), rational=True)
        except (sp.SympifyError, SyntaxError, TypeError, ValueError):
            raise KernelError(f"support {spec.support!r} is not a number") from None
        if not R_exact.is_number or not R_exact.is_real:
            raise KernelError(f"support {spec.support!r} is not a real number")
        R = float(R_exact)
        if not math.isfinite(R) or R <= 0:
            raise KernelError(f"support R must be a positive finite number, got {spec.support}")
        shape = _parse_shape(spec.shape, q)
        with _shape_errors(spec):
            shape = _rescaled(shape, q, R, spec.shape)
            breakpoints = _breakpoints(shape, q, R)
            _check_finite(shape, q, R, spec.shape)
            sigma_exact = _normalisation(shape, q, R_exact, breakpoints)
            self._sym = {"q": q, "R_exact": R_exact, "shape": shape, "sigma_exact": sigma_exact}
            pieces = _polynomial_pieces(shape, q, R, breakpoints)
            return {
                "R": R,
                "breakpoints": breakpoints,
                "sigma": float(sigma_exact),
                "pieces": None if pieces is None else [[p.lo, p.hi, [float(c) for c in p.coeffs], p.origin]
                                                       for p in pieces],
                # the formula of a non-polynomial kernel is made on demand (it is not cached)
                "formula": None if pieces is None else self._formula_text(),
            }

    def _adopt(self, data: dict) -> None:
        """Set the numeric attributes from a derived or cached description."""
        self.R = float(data["R"])
        self.breakpoints = [float(b) for b in data["breakpoints"]]
        self.sigma = float(data["sigma"])
        self._formula = data["formula"]
        #: True when f, f' are evaluated by Horner's rule on polynomial pieces (accurate to a
        #: few ulps of their own size); False for lambdified shapes (accurate only absolutely)
        self.polynomial = data["pieces"] is not None
        if data["pieces"] is not None:
            pieces = [_Piece(float(lo), float(hi), np.array(c, dtype=float), float(o)) for lo, hi, c, o in data["pieces"]]
            # np.polyder of a constant is empty: keep the zero polynomial (step kernels)
            dpieces = [_Piece(p.lo, p.hi, np.polyder(p.coeffs) if len(p.coeffs) > 1 else np.zeros(1), p.origin)
                       for p in pieces]
            self.f, self.df = _horner_evaluator(pieces, self.R), _horner_evaluator(dpieces, self.R)
            # identifies the numeric kernel in the keys of results cached from it
            self.fingerprint = hashlib.sha256(
                json.dumps([self.spec.shape, self.spec.support, data], sort_keys=True).encode()).hexdigest()
        else:
            with _shape_errors(self.spec):
                self.f, self.df = _lambdified(self.shape, self.q, self.R), _lambdified(self.dshape, self.q, self.R)
            self.fingerprint = None

    def _symbolic(self) -> dict:
        """q, R_exact, shape, sigma_exact: rebuilt from the description (sympy) on first use
        after a kernel was loaded from the cache; the description was checked when cached."""
        if self._sym is None:
            self._derive()
        return self._sym

    @property
    def q(self):
        return self._symbolic()["q"]

    @property
    def R_exact(self):
        """R, exact (sympy)."""
        return self._symbolic()["R_exact"]

    @property
    def shape(self):
        """f(q), exact (sympy)."""
        return self._symbolic()["shape"]

    @property
    def sigma_exact(self):
        """sigma = 1 / (2 pi int_0^R f q dq), exact where sympy can integrate (sympy)."""
        return self._symbolic()["sigma_exact"]

    # -- exact forms -----------------------------------------------------------------
    @cached_property
    def dshape(self):
        """f'(q), exact."""
        return _sympy().diff(self.shape, self.q)

    def W_expr(self, r, h):
        """W(r, h) = sigma/h^2 f(r/h) as a sympy expression (valid for r <= R h)."""
        return self.sigma_exact / h**2 * self.shape.subs(self.q, r / h)

    def dW_expr(self, r, h):
        """dW/dr = sigma/h^3 f'(r/h) as a sympy expression (valid for r <= R h)."""
        return self.sigma_exact / h**3 * self.dshape.subs(self.q, r / h)

    def W_exact(self, q):
        """sigma f(q) at an exact point q (so W(r, h) = W_exact(r/h) / h^2)."""
        sp = _sympy()
        q = sp.nsimplify(q)
        if q > self.R_exact:
            return sp.Integer(0)
        return _tidy(self.sigma_exact) * self.shape.subs(self.q, q)

    def dW_exact(self, q):
        """sigma f'(q) at an exact point q (so dW/dr = dW_exact(r/h) / h^3)."""
        sp = _sympy()
        q = sp.nsimplify(q)
        if q > self.R_exact:
            return sp.Integer(0)
        return self.sigma_exact * self.dshape.subs(self.q, q)

    def piece_at(self, q):
        """The exact (sympy) polynomial or expression f takes on the piece of [0, R] that
        holds the exact point q (q strictly inside a piece; a breakpoint is ambiguous)."""
        piece = _piece_at(self.shape, self.q, _sympy().nsimplify(q))
        if piece is None:
            raise KernelError(f"the shape of {self.name} has no single piece at q = {q}")
        return piece

    # -- fast numeric forms ----------------------------------------------------------
    def W(self, r, h=1.0):
        """W(r, h) in 1/length^2, vectorised over r."""
        return self.sigma / h**2 * self.f(np.asarray(r, dtype=float) / h)

    def dW(self, r, h=1.0):
        """dW/dr in 1/length^3, vectorised over r (one-sided from inside at r = R h)."""
        return self.sigma / h**3 * self.df(np.asarray(r, dtype=float) / h)

    def formula(self) -> str:
        """The normalised kernel as text: sigma/h^2 * f(q)."""
        if self._formula is None:
            self._formula = self._formula_text()
        return self._formula

    def _formula_text(self) -> str:
        sp = _sympy()
        return f"{sp.sstr(_tidy(self.sigma_exact))}/h**2 * ({sp.sstr(self.shape)}), q = r/h <= {sp.sstr(self.R_exact)}"

    def normalisation_error(self) -> float:
        """|2 pi int_0^R W(q) q dq - 1|, by adaptive quadrature of the numpy form."""
        from scipy.integrate import quad

        edges = [0.0] + [b for b in self.breakpoints if 0 < b < self.R] + [self.R]
        total = 0.0
        with warnings.catch_warnings():
            # quad warns when it reaches round-off before its tolerance; the check
            # below is what decides, so the warning must not reach the user
            warnings.simplefilter("ignore")
            for a, b in zip(edges[:-1], edges[1:]):
                # one piece at a time, so that jumps at the edges (discontinuous user
                # kernels) do not disturb the quadrature
                val, _ = quad(lambda x: float(self.f(np.array(x))) * x, a, b, epsabs=1e-15, epsrel=1e-13, limit=200)
                total += val
        return abs(2 * math.pi * self.sigma * total - 1.0)

    def __repr__(self) -> str:
        return f"Kernel({self.name!r}, R={self.R:g})"


# -- construction helpers ----------------------------------------------------------------

#: the libraries whose versions can change a derived kernel (part of its cache key)
_KERNEL_LIBRARIES = ("sympy", "numpy")


def _cache_inputs(spec: KernelSpec) -> dict:
    """What a kernel's numeric description depends on besides code and library versions."""
    return {"shape": spec.shape, "support": spec.support}


def _load_numeric(spec: KernelSpec) -> dict | None:
    """The cached numeric description of a kernel, or None (then it is derived)."""
    from . import cache

    data = cache.load("kernel", _cache_inputs(spec), libraries=_KERNEL_LIBRARIES)
    if data is None:
        return None
    try:  # a well-formed entry has exactly these fields
        if not (isinstance(data["pieces"], list) and isinstance(data["formula"], str)
                and isinstance(data["breakpoints"], list) and float(data["R"]) > 0 and float(data["sigma"]) > 0):
            return None
    except (KeyError, TypeError, ValueError):
        return None
    return data


def _sympy():
    import sympy

    return sympy


#: functions a kernel expression may call (parse_expr evaluates the text, so it gets only
#: names from this list; each has a numpy and an mpmath form and a derivative that has too)
SHAPE_FUNCTIONS = frozenset({
    "Piecewise", "exp", "log", "sqrt", "cbrt", "sin", "cos", "tan", "sinh", "cosh", "tanh",
    "asin", "acos", "atan", "erf", "Abs", "Min", "Max",
})
SHAPE_NAMES = frozenset({"q", "pi", "E", "True", "False"})
#: a constant exponent above this (or a power tower in an exponent) is refused: sympy would
#: try to expand (1 - q)**(10**9) or evaluate 10**10**10 and never come back
MAX_EXPONENT = 64
MAX_SHAPE_TEXT = 2000


def _check_shape_text(text: str) -> None:
    """Refuse, before sympy evaluates anything, a kernel text that is not a plain formula in q.

    The text is parsed by Python's ``ast`` only: names must be q, pi, E or a function of
    SHAPE_FUNCTIONS, no attribute access, subscripts, lambdas or strings, and exponents must be
    small constants or expressions without powers of constants (no 10**10**10).
    """
    # longer than 60 lines and read better whole: one allow-list walk over the expression tree; the cases are the grammar
    import ast

    if len(text) > MAX_SHAPE_TEXT:
        raise KernelError(f"kernel expression is too long ({len(text)} characters, limit {MAX_SHAPE_TEXT})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        raise KernelError(f"kernel expression {text!r} is not valid syntax") from None
    allowed_ops = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.BitXor, ast.BitAnd, ast.BitOr,
                   ast.USub, ast.UAdd, ast.Invert, ast.Lt, ast.LtE, ast.Gt, ast.GtE)

    def bad(why: str):
        return KernelError(f"kernel expression {text!r}: {why}")

    def exponent_ok(node) -> bool:
        for sub in ast.walk(node):
            if isinstance(sub, ast.BinOp) and isinstance(sub.op, (ast.Pow, ast.BitXor)):
                return False
            if isinstance(sub, ast.Constant) and isinstance(sub.value, (int, float)) and abs(sub.value) > MAX_EXPONENT:
                return False
        return True

    # a condition (a comparison, True, False) may stand only as the condition of a
    # Piecewise pair: elsewhere sympy would multiply a boolean as if it were a number
    conditions = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "Piecewise":
            for arg in node.args:
                if isinstance(arg, ast.Tuple) and len(arg.elts) == 2:
                    conditions.update(id(sub) for sub in ast.walk(arg.elts[1]))

    def is_condition(node) -> bool:
        return (isinstance(node, ast.Compare)
                or (isinstance(node, ast.Constant) and isinstance(node.value, bool))
                or (isinstance(node, ast.Name) and node.id in ("True", "False")))

    for node in ast.walk(tree):
        if is_condition(node) and id(node) not in conditions:
            raise bad("a comparison or True/False may stand only as the condition of a Piecewise pair")
        if isinstance(node, (ast.Expression, ast.Load, ast.Tuple)) or isinstance(node, allowed_ops):
            pass
        elif isinstance(node, (ast.BinOp, ast.UnaryOp, ast.Compare)):
            ops = node.ops if isinstance(node, ast.Compare) else [node.op]
            if not all(isinstance(o, allowed_ops) for o in ops):
                raise bad(f"operator {type(ops[0]).__name__} is not allowed")
            if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Pow, ast.BitXor)) and not exponent_ok(node.right):
                raise bad(f"exponents must be constants of at most {MAX_EXPONENT} in size, without powers")
        elif isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float)):  # bool is an int: Piecewise's True
                raise bad("only numbers are allowed as constants")
        elif isinstance(node, ast.Name):
            if node.id not in SHAPE_NAMES and node.id not in SHAPE_FUNCTIONS:
                raise KernelError(
                    f"kernel expression {text!r} is not a function of q alone (it contains {node.id}; "
                    f"names allowed: q, pi, E and the functions {', '.join(sorted(SHAPE_FUNCTIONS))})"
                )
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in SHAPE_FUNCTIONS or node.keywords:
                raise bad("only calls of " + ", ".join(sorted(SHAPE_FUNCTIONS)) + " are allowed")
        else:
            raise bad(f"{type(node).__name__} is not allowed in a formula")


def _parse_shape(text: str, q):
    sp = _sympy()
    from sympy.parsing.sympy_parser import (
        convert_xor,
        parse_expr,
        standard_transformations,
    )

    if not text or not text.strip():
        raise KernelError("kernel expression is empty")
    _check_shape_text(text)
    local = {"q": q, "Piecewise": sp.Piecewise, "pi": sp.pi, "E": sp.E}
    try:
        expr = parse_expr(
            text, local_dict=local, transformations=standard_transformations + (convert_xor,)
        )
    except (SyntaxError, TypeError, ValueError, AttributeError, sp.SympifyError, TokenError) as exc:
        raise KernelError(f"kernel expression {text!r} is not valid syntax ({type(exc).__name__})") from None
    except Exception as exc:  # parse_expr evaluates; any failure there is bad input
        raise KernelError(f"kernel expression {text!r} could not be parsed: {exc}") from None
    if not isinstance(expr, sp.Expr):
        raise KernelError(f"kernel expression {text!r} is not an expression in q")
    extra = sorted(str(s) for s in expr.free_symbols if s != q)
    if extra:
        raise KernelError(
            f"kernel expression {text!r} is not a function of q alone (it contains {', '.join(extra)})"
        )
    if expr.has(sp.I) or expr.has(sp.zoo) or expr.has(sp.nan) or expr.has(sp.oo):
        raise KernelError(f"kernel expression {text!r} is not real and finite")
    return expr


def _tidy(x):
    """nsimplify(x) where it keeps the value (to 1e-14), else x itself.

    nsimplify works to an absolute tolerance, so it turns a tiny number (a shape given as
    1e-150*(...), or the sigma of one given as 1e150*(...)) into 0.
    """
    sp = _sympy()
    y = sp.nsimplify(x)
    try:
        fx, fy = complex(x.evalf(20)), complex(y.evalf(20))
    except (TypeError, ValueError):
        return x
    if fx == 0 or (fy != 0 and abs(fy / fx - 1) < 1e-14):
        return y
    return x


#: a shape whose largest value is beyond 10^(+-SHAPE_EXPONENT_LIMIT) is rescaled by a power
#: of 10 before anything is computed from it (the normalisation makes the scale irrelevant)
SHAPE_EXPONENT_LIMIT = 30


def _rescaled(expr, q, R: float, text: str):
    """The shape divided by an exact power of 10 when its size is extreme.

    1e150*(2-q)**4 and 1e-150*(2-q)**4 are the same kernel once normalised, but their
    values overflow or underflow double precision (1e400 is inf, the self term of 1e-320
    is subnormal). The size is measured in mpmath, which has no exponent range limit.
    """
    sp = _sympy()
    import mpmath

    fn = sp.lambdify(q, expr, "mpmath")
    size = mpmath.mpf(0)
    with mpmath.workdps(20):
        for x in mpmath.linspace(0, R, 65):
            try:
                v = abs(fn(x))
            except (ZeroDivisionError, ValueError, TypeError, OverflowError):
                continue  # judged by _check_finite
            if mpmath.isfinite(v) and v > size:
                size = v
    if size == 0:
        return expr
    exponent = int(mpmath.floor(mpmath.log10(size)))
    if abs(exponent) <= SHAPE_EXPONENT_LIMIT or abs(exponent) > 4000:
        # beyond 10^4000 no factor brings the shape into range (exp(q**64) on [0, 2]), and
        # 10**(-10**19) would not even be built: _check_finite refuses the shape
        return expr
    # decimal literals made exact first, so that 1e-150 * 10^150 is exactly 1
    exact = sp.nsimplify(expr, rational=True)
    coeff, rest = exact.as_coeff_Mul()
    if coeff != 0 and abs(exponent - float(mpmath.log10(abs(mpmath.mpf(coeff))))) <= SHAPE_EXPONENT_LIMIT:
        return rest  # c * g(q): the kernel of g, the very same shape as without the factor
    return sp.piecewise_fold(exact * sp.Rational(10) ** (-exponent))  # into the branches


def _check_finite(expr, q, R: float, text: str) -> None:
    """A kernel must be finite on the closed support (its self term W(0) included)."""
    sp = _sympy()
    fn = sp.lambdify(q, expr, "numpy")
    grid = np.linspace(0.0, R, 4097)
    with np.errstate(all="ignore"):
        try:
            vals = np.broadcast_to(np.asarray(fn(grid), dtype=complex), grid.shape)
        except (TypeError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise KernelError(f"kernel expression {text!r} cannot be evaluated on 0 <= q <= R ({exc})") from None
    bad = ~np.isfinite(vals) | (np.abs(vals.imag) > 0)
    if bad.any():
        raise KernelError(
            f"kernel expression {text!r} is not real and finite on 0 <= q <= {R:g} (at q = {grid[bad][0]:.6g})"
        )


def _breakpoints(expr, q, R: float) -> list[float]:
    """Points in (0, R) where a Piecewise shape may switch pieces."""
    sp = _sympy()
    points = set()
    for pw in expr.atoms(sp.Piecewise):
        for _, cond in pw.args:
            for rel in cond.atoms(sp.Rel) if not isinstance(cond, sp.Rel) else {cond}:
                for side in (rel.lhs, rel.rhs):
                    if side.is_number:
                        v = float(side)
                        if 0 < v < R:
                            points.add(v)
    return sorted(points)


def _normalisation(expr, q, R, breakpoints):
    """sigma = 1 / (2 pi int_0^R f q dq), exact where sympy can, else 30-digit quadrature."""
    sp = _sympy()
    integral = None
    if _polynomial_pieces(expr, q, float(R), breakpoints) is not None:
        integral = _tidy(sp.integrate(expr * q, (q, 0, R)))
    if integral is None or integral.has(sp.Integral) or not integral.is_number:
        import mpmath

        mpmath.mp.dps = 30
        fn = sp.lambdify(q, expr, "mpmath")
        pts = [0] + list(breakpoints) + [float(R)]
        try:
            val, err = mpmath.quad(lambda x: fn(x) * x, pts, error=True)
        except (ZeroDivisionError, ValueError, TypeError, OverflowError) as exc:
            raise KernelError(f"kernel normalisation could not be computed ({type(exc).__name__})") from None
        if not mpmath.isfinite(val) or err > 1e-12 * max(1, abs(val)):
            raise KernelError("kernel normalisation integral does not converge on 0 <= q <= R")
        if isinstance(val, mpmath.mpc):
            if abs(val.imag) > 1e-20 * max(1, abs(val.real)):
                raise KernelError("kernel expression is not real on 0 <= q <= R")
            val = val.real
        integral = sp.Float(val, 30)
    value = complex(integral.evalf(30))
    if abs(value.imag) > 1e-20 or not math.isfinite(value.real):
        raise KernelError("kernel normalisation integral is not finite")
    if value.real <= 0:
        raise KernelError(
            f"kernel normalisation integral 2 pi int_0^R f(q) q dq = {2 * math.pi * value.real:.6g} "
            "is not positive: cannot normalise"
        )
    sigma = 1 / (2 * sp.pi * integral)
    if not math.isfinite(float(sigma)) or float(sigma) <= 0:
        raise KernelError("kernel normalisation is not finite and positive")
    return _tidy(sigma) if integral.is_Rational else sigma


def _polynomial_pieces(expr, q, R: float, breakpoints) -> list[_Piece] | None:
    """The shape as polynomials on [b_i, b_{i+1}), or None if some piece is not polynomial."""
    sp = _sympy()
    edges = [0.0] + list(breakpoints) + [R]
    pieces = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mid = sp.nsimplify((lo + hi) / 2)
        piece = _piece_at(expr, q, mid)
        if piece is None or not piece.is_polynomial(q):
            return None
        u = sp.Symbol("u")
        # each half of the piece is expanded about its own end, so that a high-order zero
        # at an edge (the support edge above all) keeps its relative accuracy there
        for a, b, origin in ((lo, (lo + hi) / 2, lo), ((lo + hi) / 2, hi, hi)):
            shifted = sp.Poly(sp.expand(piece.subs(q, u + sp.nsimplify(origin))), u)
            coeffs = np.array([float(c) for c in shifted.all_coeffs()], dtype=float)
            pieces.append(_Piece(a, b, coeffs, origin))
    return pieces


def _piece_at(expr, q, point):
    """The expression that a (possibly nested) Piecewise takes near q = point."""
    sp = _sympy()

    def resolve(e):
        if isinstance(e, sp.Piecewise):
            for val, cond in e.args:
                c = cond.subs(q, point)
                if c == sp.true:
                    return resolve(val)
                if c != sp.false:
                    return None
            return None
        if e.has(sp.Piecewise):
            new_args = []
            for a in e.args:
                r = resolve(a)
                if r is None:
                    return None
                new_args.append(r)
            return e.func(*new_args)
        return e

    return resolve(expr)


def _lambdified(expr, q, R: float):
    sp = _sympy()
    fn = sp.lambdify(q, expr, "numpy")
    limit = R * (1.0 + SUPPORT_RTOL)

    def evaluate(x):
        x = np.asarray(x, dtype=float)
        with np.errstate(all="ignore"):
            # branches of a Piecewise are all evaluated; only the one that applies is kept
            val = np.broadcast_to(np.asarray(fn(np.minimum(x, R)), dtype=float), x.shape)
        return np.where(x > limit, 0.0, val)

    return evaluate


# -- public constructors -------------------------------------------------------------------

_CACHE: dict[tuple[str, str], Kernel] = {}


def get_kernel(name: str) -> Kernel:
    """The built-in kernel ``name`` (built once per process)."""
    spec = builtin_spec(name)
    return _cached(spec)


def user_kernel(expression: str, support: float | str, name: str = "user") -> Kernel:
    """A kernel from a user expression in q with support R, normalised in 2-D.

    Example: ``user_kernel("(1-q)**4*(1+4*q)", 1)``.
    """
    try:
        R = float(support)
    except (TypeError, ValueError):
        raise KernelError(f"support {support!r} is not a number") from None
    if not math.isfinite(R) or R <= 0:
        raise KernelError(f"support R must be a positive finite number, got {support}")
    spec = KernelSpec(name=name, shape=expression, support=str(support), title=f"user: {expression}")
    return _cached(spec)


def _cached(spec: KernelSpec) -> Kernel:
    key = (spec.shape, spec.support)
    if key not in _CACHE or _CACHE[key].spec != spec:
        _CACHE[key] = Kernel(spec)
    return _CACHE[key]
