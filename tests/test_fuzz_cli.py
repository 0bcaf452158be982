"""Hypothesis fuzzing of the command line (issue 6): numeric options and kernel expressions.

Whatever the input, c0tool exits 0 (then stdout is one JSON object with finite numbers and
no c0 <= 0, stderr empty) or 2 (then stderr is exactly one line starting with
"c0tool: error:" and stdout is empty); never 1 (internal error), never a traceback, never
a hang (each example has a time limit, enforced with SIGALRM).

Most examples call c0tool.cli.main in process with captured output; a few run
``python -m c0tool`` as a subprocess to check that the process behaves the same.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import signal

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from c0tool.cli import main

#: seconds one example may take before it counts as a hang
TIME_LIMIT = 30


class Hang(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: int):
    def on_alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _finite_numbers(obj):
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _finite_numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _finite_numbers(v)


def run_in_process(argv: list[str]):
    out, err = io.StringIO(), io.StringIO()
    with time_limit(TIME_LIMIT), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def check_contract(argv, code, out, err):
    assert code in (0, 2), f"exit {code} for {argv}: {err}"
    assert "Traceback" not in err
    if code == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("c0tool: error:") and err.endswith("\n"), (argv, err)
        assert out == "", argv
    else:
        assert err == "", (argv, err)  # no warning or note leaks to stderr
        obj = json.loads(out)
        assert all(math.isfinite(x) for x in _finite_numbers(obj)), (argv, out)
        if "c0" in obj:
            assert obj["c0"] is None or obj["c0"] > 0, (argv, obj["c0"])


# -- strategies -----------------------------------------------------------------------------------

SPECIAL = ["nan", "NaN", "inf", "-inf", "+inf", "Infinity", "1e999", "-1e999", "1e308", "-1e308",
           "1e-320", "-1e-320", "5e-324", "0", "-0", "0.0", "--", "-", "", " ", "abc", "1e", "e5",
           "0x10", "1_000", "1,5", "½", "١", "1e-12", "0.5", "3", "-3", "99999999999999999999999"]


def number_text(lo_sane: float, hi_sane: float, slow_band=None):
    """Text for a numeric option: specials, floats of every size, ints, and sane values."""
    floats = st.floats(allow_nan=True, allow_infinity=True)
    if slow_band is not None:  # values that are valid but take long (wide supports)
        floats = floats.filter(lambda x: not (slow_band[0] < abs(x) < slow_band[1]))
    return st.one_of(
        st.sampled_from(SPECIAL),
        floats.map(repr),
        st.integers(-10**25, 10**25).map(str),
        st.floats(lo_sane, hi_sane).map(repr),
    )


def int_text():
    # N between ~10^2 and ~3 10^5 is valid and makes eps search a long period (up to 2^24
    # samples, tens of seconds to minutes): slow, not wrong, so kept out of the fuzz
    big = st.integers(-10**25, 10**25).filter(lambda n: not 100 < n < 300_000)
    return st.one_of(st.sampled_from(SPECIAL), big.map(str), st.integers(-3, 40).map(str))


# option -> strategy for its text; --k avoids valid wide supports (seconds each, not errors)
SOLVE_OPTIONS = {
    "--eps": number_text(1e-12, 0.5),
    "--k": number_text(0.5, 1.5, slow_band=(1.6, 60.0)),
    "--alpha": number_text(0.0, 1.0),
    "--gamma": number_text(0.5, 7.0),
    "--U": number_text(1e-3, 1e3),
    "--d": number_text(1e-3, 1e3),
    "--p": number_text(1e-6, 1.0),
    "--nu": number_text(1e-6, 1.0),
    "--re": number_text(1.0, 1e3),
    "--layers": int_text(),
    "--layer": int_text(),
}
EPS_OPTIONS = {key: SOLVE_OPTIONS[key] for key in ("--k", "--layers", "--layer")}


@st.composite
def solve_argv(draw):
    chosen = draw(st.lists(st.sampled_from(sorted(SOLVE_OPTIONS)), min_size=1, max_size=3, unique=True))
    argv = ["solve", "--kernel", draw(st.sampled_from(["monaghan", "wendland-c2"])), "--json"]
    for opt in chosen:
        argv += [opt, draw(SOLVE_OPTIONS[opt])]
    return argv


@st.composite
def eps_argv(draw):
    chosen = draw(st.lists(st.sampled_from(sorted(EPS_OPTIONS)), min_size=1, max_size=3, unique=True))
    argv = ["eps", "--kernel", draw(st.sampled_from(["monaghan", "morris"])), "--json"]
    for opt in chosen:
        argv += [opt, draw(EPS_OPTIONS[opt])]
    return argv


FUNCTIONS = ["exp", "log", "sqrt", "sin", "cos", "tanh", "Abs", "Heaviside", "gamma", "besselj",
             "factorial", "__import__", "eval", "Integral", "floor", "Min", "Max", "erf", "zeta"]
ATOMS = ["q", "q", "q", "1", "2", "0.5", "3", "0", "pi", "E", "x", "y", "1e400", "1e-400", "1e150",
         "10**9", "(10**10**10)", "oo", "nan", "zoo", "I", "True", "'q'", "[q]", "q.real", "_"]


def expr_text():
    """Random sympy-ish formulas in q: numbers, names, functions, operators, Piecewise."""
    atom = st.sampled_from(ATOMS) | st.floats(allow_nan=False, allow_infinity=False).map(repr) | \
        st.integers(-10**12, 10**12).map(str)

    def extend(inner):
        binop = st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "**", "^", "%", "<", "&"]), inner).map(
            lambda t: f"({t[0]}){t[1]}({t[2]})")
        call = st.tuples(st.sampled_from(FUNCTIONS), inner).map(lambda t: f"{t[0]}({t[1]})")
        call2 = st.tuples(st.sampled_from(["Min", "Max", "besselj"]), inner, inner).map(
            lambda t: f"{t[0]}({t[1]}, {t[2]})")
        neg = inner.map(lambda s: f"-({s})")
        piecewise = st.tuples(inner, st.sampled_from(["0.5", "1", "1.5", "q", "x"]), inner).map(
            lambda t: f"Piecewise(({t[0]}, q < {t[1]}), ({t[2]}, True))")
        return binop | call | call2 | neg | piecewise

    formula = st.recursive(atom, extend, max_leaves=8)
    garbage = st.text(alphabet="q()+-*/^.,0123456789eE xIP[]{}'\"_=!<>", max_size=30)
    broken = formula.map(lambda s: s + ")") | formula.map(lambda s: "(" + s) | formula.map(lambda s: s[: len(s) // 2])
    huge_powers = st.sampled_from(["q**(10**9)", "(1-q)**(10**9)", "(1-q)**1000000", "q**q**q**q",
                                   "exp(q**100)", "exp(exp(exp(q)))", "(1-q)**10**10", "2**2**2**2**2**2",
                                   "(1-q)**4*(1+4*q)", "1e150*(1-q)**4*(1+4*q)", "1/(1-q)", "1/0", "0/0",
                                   "log(0)", "sqrt(-1)", "q/0", "Piecewise((1, q<0.5))"])
    return formula | garbage | broken | huge_powers


# -- the fuzz tests -----------------------------------------------------------------------------------

FUZZ = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FUZZ_EXPR = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FUZZ_SLOW = settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _solve_contract(argv):
    code, out, err = run_in_process(argv)
    check_contract(argv, code, out, err)


@FUZZ
@given(solve_argv())
def test_fuzz_solve_numeric_options(argv):
    _solve_contract(argv)


@FUZZ
@given(eps_argv())
def test_fuzz_eps_numeric_options(argv):
    _solve_contract(argv)


def _kernel_argv(expr, support, command):
    argv = [command, "--kernel-expr", expr, "--support", support, "--layers", "6", "--json"]
    if command == "solve":
        argv += ["--eps", "0.01"]
    return argv


@FUZZ_EXPR
@given(expr_text(), st.sampled_from(["1", "2", "0.5", "1.5", "3", "0", "-1", "nan", "1e300", "x"]),
       st.sampled_from(["eps", "solve"]))
@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_fuzz_kernel_expressions(expr, support, command):
    _solve_contract(_kernel_argv(expr, support, command))


@pytest.mark.slow
@FUZZ_SLOW
@given(solve_argv())
def test_fuzz_solve_numeric_options_slow(argv):
    _solve_contract(argv)


@pytest.mark.slow
@FUZZ_SLOW
@given(eps_argv())
def test_fuzz_eps_numeric_options_slow(argv):
    _solve_contract(argv)


@pytest.mark.slow
@FUZZ_SLOW
@given(expr_text(), st.sampled_from(["1", "2", "0.5", "1.5", "3"]), st.sampled_from(["eps", "solve"]))
def test_fuzz_kernel_expressions_slow(expr, support, command):
    _solve_contract(_kernel_argv(expr, support, command))


# -- a few of the same as real processes -------------------------------------------------------------

@pytest.mark.parametrize("args", [
    ["solve", "--kernel", "monaghan", "--d", "1e-300", "--json"],
    ["eps", "--kernel-expr", "(1-q)**(10**9)", "--support", "1", "--json"],
    ["solve", "--kernel-expr", "1e400*(2-q)**4*(1+2*q)", "--support", "2", "--json"],
])
def test_subprocess_exit_codes(run_cli, args):
    code, out, err = run_cli(*args)
    check_contract(args, code, out, err)


def test_kernel_expression_cannot_run_code(run_cli, tmp_path):
    marker = tmp_path / "ran"
    expr = f"__import__('os').system('touch {marker}')"
    code, out, err = run_cli("eps", "--kernel-expr", expr, "--support", "1", "--json")
    check_contract(["eps", expr], code, out, err)
    assert code == 2 and not marker.exists()
