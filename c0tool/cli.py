"""The c0tool command line: a thin Typer layer over the pure core.

Exit codes: 0 success, 2 bad usage or bad input (one line on stderr), 1 internal error.
Machine output (``--json``) goes to stdout as one JSON object; tables are drawn with
rich only for people (no colour when stdout is not a terminal).
"""

from __future__ import annotations

import json
import math
import sys
from typing import Optional

import typer

from . import __version__

app = typer.Typer(
    name="c0tool",
    help="The model sound speed c0 for weakly compressible SPH shear flow, derived rather than guessed.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


class InputError(ValueError):
    """Bad input from the user: reported in one line, exit code 2."""


# -- shared option handling ------------------------------------------------------------------

KernelOpt = typer.Option(None, "--kernel", help="Built-in kernel: monaghan, morris, wendland-c2, wendland-c4 (composite: not available).")
KernelExprOpt = typer.Option(None, "--kernel-expr", help="User kernel shape f(q), q = r/h, e.g. \"(1-q)**4*(1+4*q)\"; normalised in 2-D.")
SupportOpt = typer.Option(None, "--support", help="Support R of --kernel-expr (the kernel is zero for q > R).")
JsonOpt = typer.Option(False, "--json", help="Print one JSON object instead of a table.")


def _kernel(name: Optional[str], expr: Optional[str], support: Optional[float]):
    from .kernels import get_kernel, user_kernel

    if name is not None and expr is not None:
        raise InputError("--kernel and --kernel-expr are mutually exclusive")
    if expr is not None:
        if support is None:
            raise InputError("--kernel-expr needs --support R")
        return user_kernel(expr, support)
    if support is not None:
        raise InputError("--support goes with --kernel-expr, not with --kernel")
    if name is None:
        raise InputError("choose a kernel with --kernel NAME or --kernel-expr EXPR --support R")
    return get_kernel(name)


def _finite(value: float, option: str, positive: bool = False) -> float:
    if not math.isfinite(value):
        raise InputError(f"{option} must be a finite number, got {value}")
    if positive and value <= 0:
        raise InputError(f"{option} must be positive, got {value}")
    return value


def _console():
    from rich.console import Console

    return Console(highlight=False)


def _emit_json(obj) -> None:
    sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")


# -- commands ------------------------------------------------------------------------------------

@app.command("kernels")
def kernels_cmd(as_json: bool = JsonOpt):
    """List the kernels: name, support R, normalised formula W = sigma/h^2 f(q) (paper eqs. 22-24)
    and the check that W integrates to 1 over the plane."""
    from .kernels import KernelError, builtin_names, builtin_spec, get_kernel

    rows = []
    for name in builtin_names():
        spec = builtin_spec(name)
        if not spec.available:
            rows.append({"name": name, "R": float(spec.support), "available": False,
                         "formula": None, "normalisation_error": None,
                         "title": spec.title, "reference": spec.reference, "note": spec.unavailable_reason})
            continue
        try:
            K = get_kernel(name)
        except KernelError as exc:  # pragma: no cover - built-ins are tested
            raise InputError(str(exc)) from None
        rows.append({"name": name, "R": K.R, "available": True, "formula": K.formula(),
                     "normalisation_error": K.normalisation_error(),
                     "title": spec.title, "reference": spec.reference, "note": ""})
    if as_json:
        _emit_json({"kernels": rows})
        return
    from rich.table import Table

    table = Table(title="Kernels (2-D, q = r/h)")
    for col in ("name", "R", "W(r, h)", "|int W dA - 1|"):
        table.add_column(col)
    for r in rows:
        if r["available"]:
            table.add_row(r["name"], f"{r['R']:g}", r["formula"], f"{r['normalisation_error']:.1e}")
        else:
            table.add_row(r["name"], f"{r['R']:g}", "not available: " + r["note"], "-")
    _console().print(table)


@app.command("eps")
def eps_cmd(
    kernel: Optional[str] = KernelOpt,
    kernel_expr: Optional[str] = KernelExprOpt,
    support: Optional[float] = SupportOpt,
    k: float = typer.Option(1.0, "--k", help="Smoothing ratio k = h/d."),
    layer: Optional[int] = typer.Option(None, "--layer", help="Layer n, 0 <= n <= N (default N // 2)."),
    layers: int = typer.Option(20, "--layers", help="Rows N in the half channel (B = N sqrt(3)/2 d)."),
    as_json: bool = JsonOpt,
):
    """The compaction eps_rho(t, n) = rho_i/rho0 - 1 of a particle in layer n over one
    period T = d N^2 / U (paper eqs. 15-19): at t = 0 and T/2, exact mean, max and min
    with their times, and the fraction of the period with eps > 0 (pressure, eq. 13)."""
    from .compaction import Compaction

    K = _kernel(kernel, kernel_expr, support)
    _finite(k, "--k", positive=True)
    if layers < 1:
        raise InputError(f"--layers must be >= 1, got {layers}")
    n = layers // 2 if layer is None else layer
    if not 0 <= n <= layers:
        raise InputError(f"--layer must satisfy 0 <= n <= N = {layers}, got {n}")
    st = Compaction(K, n, layers, k).stats()
    out = {
        "kernel": K.name, "R": K.R, "k": k, "layer": n, "layers": layers,
        "eps_0": st.eps_0, "eps_half": st.eps_half, "eps_mean": st.eps_mean,
        "eps_max": st.eps_max, "t_max": st.t_max, "eps_min": st.eps_min,
        "positive_fraction": st.positive_fraction,
    }
    if as_json:
        _emit_json(out)
        return
    from rich.table import Table

    table = Table(title=f"eps_rho for {K.name} (R = {K.R:g}), k = {k:g}, layer n = {n} of N = {layers}")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("meaning")
    for key, meaning in [
        ("eps_0", "natural lattice, t = 0"),
        ("eps_half", "t = T/2 (odd rows shifted by d/2)"),
        ("eps_mean", "exact mean over T"),
        ("eps_max", f"maximum over T, at t/T = {st.t_max:.12f}"),
        ("eps_min", f"minimum over T, at t/T = {st.t_min:.12f}"),
        ("positive_fraction", "fraction of T with eps > 0 (P_i > 0 by (13))"),
    ]:
        table.add_row(key, f"{out[key]:.9f}" if key != "positive_fraction" else f"{out[key]:.6f}", meaning)
    _console().print(table)


@app.callback(invoke_without_command=True)
def _root(ctx: typer.Context, version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True)):
    """c0tool: the model sound speed c0 that a chosen kernel, resolution and allowed
    compaction need (plane Poiseuille flow, triangular lattice)."""
    if version:
        sys.stdout.write(f"c0tool {__version__}\n")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        sys.stdout.write(ctx.get_help() + "\n")
        raise typer.Exit(0)


def main(argv: Optional[list[str]] = None) -> int:
    """Console entry point: maps every failure to an exit code and one line on stderr."""
    from .kernels import KernelError

    click_exc = _click_exceptions()
    _EXIT_TYPES = tuple({typer.Exit, getattr(click_exc, "Exit", typer.Exit)})
    try:
        app(args=argv, prog_name="c0tool", standalone_mode=False)
    except _EXIT_TYPES as exc:
        return exc.exit_code
    except (typer.Abort, KeyboardInterrupt):
        sys.stderr.write("c0tool: aborted\n")
        return 1
    except click_exc.ClickException as exc:  # usage errors: bad option, bad number
        sys.stderr.write(f"c0tool: error: {_one_line(exc.format_message())}\n")
        return 2
    except (InputError, KernelError, ValueError) as exc:
        sys.stderr.write(f"c0tool: error: {_one_line(str(exc))}\n")
        return 2
    except BrokenPipeError:
        return 0
    except Exception as exc:  # the tool's own fault: still one line, exit 1
        sys.stderr.write(f"c0tool: internal error: {type(exc).__name__}: {_one_line(str(exc))}\n")
        return 1
    return 0


def _click_exceptions():
    try:  # typer >= 0.20 vendors click
        from typer._click import exceptions
    except ImportError:  # pragma: no cover - older typer with click installed
        from click import exceptions
    return exceptions


def _one_line(text: str) -> str:
    return " ".join(text.split())


def run() -> None:
    sys.exit(main())
