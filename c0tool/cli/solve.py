"""``c0tool solve``: the paper's c0 beside the practitioners' rules and the engine's verdict."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.assembly import Laplacian
from ..core.errors import InputError
from .common import (
    JsonOpt,
    KernelExprOpt,
    KernelOpt,
    KernelUse,
    KOpt,
    LayersOpt,
    SupportOpt,
    emit_json,
    finite,
    kernel_from_options,
    settings,
    wants_json,
)


def _verdict(sol) -> dict | None:
    """The committed engine verdict for this solve (:func:`c0tool.study.calibration.engine_verdict`)."""
    from ..core.channel import reynolds
    from ..core.kernels import builtin_names
    from ..study.calibration import engine_verdict

    if sol.kernel not in builtin_names(solvable=True) or sol.gamma != 1.0:
        return None  # the engine runs the built-in kernels with the linear EOS only
    re = reynolds(sol.nu, sol.layers, sol.d, sol.U)
    return engine_verdict(sol.kernel, sol.layers, re, sol.alpha, sol.k, sol.eps0)


def solve_cmd(
    ctx: typer.Context,
    kernel: Optional[str] = KernelOpt,
    kernel_expr: Optional[str] = KernelExprOpt,
    support: Optional[float] = SupportOpt,
    eps: Optional[float] = typer.Option(None, "--eps", help="Allowed compaction 0 < eps0 < 1, e.g. 0.01 for 1 % (default: the layer's maximal eps_rho, = eps_rho(T/2) at k = 1, as in Table 2)."),
    k: float = KOpt,
    alpha: float = typer.Option(0.1, "--alpha", min=0.0, help="Artificial viscosity coefficient alpha (31)."),
    laplacian: Laplacian = typer.Option(Laplacian.SEED, "--laplacian", help="seed: eq. 14 as printed (no factor 2); morris: with the factor 2."),
    gamma: float = typer.Option(1.0, "--gamma", help="EOS exponent gamma (3); 1: the cut-off linear EOS (13)."),
    U: float = typer.Option(1.0, "--U", help="Centre-line velocity U."),
    layers: int = LayersOpt,
    d: float = typer.Option(1.0, "--d", help="Particle size d."),
    p: Optional[float] = typer.Option(None, "--p", help="Driving force per unit mass p (9)."),
    nu: Optional[float] = typer.Option(None, "--nu", help="Kinematic viscosity nu; then p = 2 nu U / B^2."),
    re: Optional[float] = typer.Option(None, "--re", help="Reynolds number U B / nu (as verify and tune take it); then nu = U B / Re."),
    layer: Optional[int] = typer.Option(None, "--layer", min=0, help="Solve for this layer only (default: the reference layer at k = 1, every interior layer otherwise)."),
    as_json: bool = JsonOpt,
):
    """The model sound speed c0 = kappa U from F_A = F_B (paper eq. 34): the SPH x-force in
    the natural lattice A equals the one in the arrangement of maximal compaction B, whose
    pressure field reacts to the allowed compaction eps0 through the EOS (13)/(3). Beside
    it, for the same eps0: the 10 U rule U/sqrt(eps0) and Morris, Fox & Zhu (1997), each
    with its time step (the smaller of the CFL and viscous limits) and its cost; only the
    engine (c0tool tune) tells which of them meets eps0.

    Examples:

    ```
    c0tool solve --kernel morris --eps 0.01
    c0tool -q solve --kernel monaghan --eps 0.01 --layers 16 --re 10
    c0tool solve --kernel-expr "(1-q)**4*(1+4*q)" --support 1 --k 1.5 --json
    ```
    """
    from ..core.solve import Problem, solve

    as_json = wants_json(ctx, as_json)
    K = kernel_from_options(kernel, kernel_expr, support)
    for value, name in ((k, "--k"), (alpha, "--alpha"), (gamma, "--gamma"), (U, "--U"), (d, "--d")):
        finite(value, name)
    if eps is not None:
        finite(eps, "--eps")
    if re is not None:
        from ..core.channel import viscosity

        if p is not None or nu is not None:
            raise InputError("give one of --re, --p and --nu, not several")
        finite(re, "--re", positive=True)
        nu = viscosity(re, layers, d, U)
    with KernelUse(kernel_expr):
        sol = solve(Problem(kernel=K, k=k, layers=layers, d=d, U=U, p=p, nu=nu, alpha=alpha, eps0=eps,
                            gamma=gamma, laplacian=laplacian, layer=layer))
    if settings(ctx).quiet and not as_json:  # just the answer, for shell scripts: c0=$(c0tool -q solve ...)
        sys.stdout.write(("none" if sol.c0 is None else f"{sol.c0:.6g}") + "\n")
        return
    from ..report.render import UNITS, solve_summary

    out = sol.as_dict()
    verdict = _verdict(sol)
    summary = solve_summary(out, verdict)
    if as_json:
        emit_json({**out, "summary": summary, "engine": verdict, "units": UNITS})
        return
    from ..report.render import print_solve

    print_solve(out, verdict, summary)
