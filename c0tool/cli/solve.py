"""``c0tool solve``: the recommended c0 with its evidence, the paper's c0 beside the practitioners'
rules, and the engine's verdict on each c0 it measured."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.assembly import Laplacian
from ..core.errors import InputError
from .common import (
    C0Pick,
    JsonOpt,
    KernelExprOpt,
    KernelOpt,
    KernelUse,
    KOpt,
    LayersOpt,
    Mass,
    Scheme,
    SupportOpt,
    emit_json,
    finite,
    kernel_from_options,
    settings,
    wants_json,
)


def _engine_json(verdict: dict | None, rec: dict) -> dict | None:
    """The engine's answer for --json: the committed verdict (``file``: its results file) with
    ``source``: ``committed`` (this scene is measured), ``model`` (predicted between the
    committed scenes, ``model_error`` its leave-one-scene-out factor) or ``none`` (neither;
    the verdict shown, if any, is another scene's), and ``scene_distance`` to that scene. A
    disordered start (``--jitter``) answered by its committed seeds has ``files``, ``file`` null;
    a scene answered by its own unfinished tune has ``unfinished`` true and no verdict."""
    if rec.get("disordered"):  # a disordered start: its committed seeds, no single file
        return {"source": "committed", "file": None, "files": rec["disordered"]["sources"], "scene_distance": 0.0,
                "model_error": None}
    if rec.get("unfinished") and rec["basis"] == "measured":  # this scene's unfinished tune: its runs, no verdict
        return {"source": "committed", "file": rec["file"], "unfinished": True,
                "runs_in_file": rec["unfinished"]["runs"], "scene_distance": 0.0, "model_error": None}
    if verdict is None:
        return None
    source = {"measured": "committed", "model": "model"}.get(rec["basis"], "none")
    return {**verdict, "file": verdict["source"], "source": source, "scene_distance": verdict.get("scene_distance"),
            "model_error": rec.get("model_error")}


def solve_cmd(
    ctx: typer.Context,
    kernel: Optional[str] = KernelOpt,
    kernel_expr: Optional[str] = KernelExprOpt,
    support: Optional[float] = SupportOpt,
    eps: Optional[float] = typer.Option(None, "--eps", help="Allowed compaction 0 < eps0 < 1, e.g. 0.01 for 1 % (default: the layer's maximal eps_rho, = eps_rho(T/2) at k = 1, as in Table 2)."),
    k: float = KOpt,
    alpha: float = typer.Option(0.1, "--alpha", min=0.0, help="Artificial viscosity coefficient alpha (31)."),
    laplacian: Laplacian = typer.Option(Laplacian.SEED, "--laplacian", help="seed: eq. 14 as printed (no factor 2; reproduces the paper's tables); morris: with the factor 2 (the engine's viscous term, as tune computes the paper's c0)."),
    gamma: float = typer.Option(1.0, "--gamma", help="EOS exponent gamma (3); 1: the cut-off linear EOS (13)."),
    U: float = typer.Option(1.0, "--U", help="Centre-line velocity U."),
    layers: int = LayersOpt,
    d: float = typer.Option(1.0, "--d", help="Particle size d."),
    p: Optional[float] = typer.Option(None, "--p", help="Driving force per unit mass p (9)."),
    nu: Optional[float] = typer.Option(None, "--nu", help="Kinematic viscosity nu; then p = 2 nu U / B^2."),
    re: Optional[float] = typer.Option(None, "--re", help="Reynolds number U B / nu (as verify and tune take it); then nu = U B / Re."),
    layer: Optional[int] = typer.Option(None, "--layer", min=0, help="Solve for this layer only (default: the reference layer at k = 1, every interior layer otherwise)."),
    mass: Mass = typer.Option(Mass.RHO0, "--mass", help="Particle mass, as tune's: rho0, the paper's (11); lattice, the undisturbed lattice sums to rho0. Sets the kinematic compaction and which engine case answers, not the paper's c0."),
    scheme: Scheme = typer.Option(Scheme.SUMMATION, "--scheme", help="The engine's scheme the answer is for, as tune's: summation (c0tool's set-up) or wcsph (PySPH's WCSPHScheme, what most PySPH users run). Sets which engine case answers, not the paper's c0."),
    jitter: float = typer.Option(0.0, "--jitter", help="Disordered start, as tune's: the amplitude of the random start displacements, as a fraction of d (0: the perfect lattice). The answer is the committed seeds' of that amplitude, or none. Sets which engine case answers, not the paper's c0."),
    u_err: Optional[float] = typer.Option(None, "--u-err", help="Velocity tolerance (relative L2 error against the exact profile). Given, a measured scene's answer is the cheapest run meeting both it and eps0 where one did; otherwise, and by default at 0.05, the recommended c0's velocity error is warned against."),
    pick: C0Pick = typer.Option(C0Pick.RECOMMENDED, "--c0", help="Which c0 -q prints: recommended (the first line's) or paper (eq. 34 with this --laplacian)."),
    as_json: bool = JsonOpt,
):
    """The c0 to use for a tolerance eps0, first: the engine's measured cheapest c0 for this
    scene (committed c0tool tune results), else the model's prediction between the committed
    scenes with its measured error, else the practitioners' rule (marked as not measured,
    with the nearest committed case's c0 in the same time-step regime quoted beside it as
    another scene's, never as the answer), with its Mach number, measured compaction and velocity error, and its
    steps against c0 = 10 U; then c0x = 2 nu/h - U, below which every c0 costs the same
    step. Then the paper's c0 = kappa U from F_A = F_B (eq. 34): the SPH x-force in the
    natural lattice A equals the one in the arrangement of maximal compaction B, whose
    pressure field reacts to eps0 through the EOS (13)/(3), beside the 10 U rule
    U/sqrt(eps0) and Morris, Fox & Zhu (1997), each with its real time step.

    Examples:

    ```
    c0tool solve --kernel morris --eps 0.01 --layers 16 --re 10
    c0tool -q solve --kernel monaghan --eps 0.01 --layers 16 --re 10
    c0tool -q solve --kernel monaghan --eps 0.01 --c0 paper
    c0tool solve --kernel monaghan --eps 0.01 --layers 10 --re 100 --u-err 0.05
    c0tool solve --kernel monaghan --eps 0.01 --layers 16 --re 10 --jitter 0.01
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
    if u_err is not None:
        finite(u_err, "--u-err", positive=True)
    finite(jitter, "--jitter")
    if not 0 <= jitter < 0.5:  # tune's range (engine.tune.TuneCase)
        raise InputError.about("jitter", f"must be in [0, 0.5) (a fraction of d), got {jitter:g}")
    if re is not None:
        if p is not None or nu is not None:
            raise InputError("give one of --re, --p and --nu, not several")
        finite(re, "--re", positive=True)
    problem = Problem(kernel=K, k=k, layers=layers, d=d, U=U, p=p, nu=nu, re=re, alpha=alpha, eps0=eps,
                      gamma=gamma, laplacian=laplacian, layer=layer, mass=mass.value)
    quiet = settings(ctx).quiet and not as_json
    with KernelUse(kernel_expr):
        sol = solve(problem, with_equation=not quiet)
    if quiet and pick is C0Pick.PAPER:  # the paper's c0, for scripts that want it: --c0 paper
        sys.stdout.write(("none" if sol.c0 is None else f"{sol.c0:.6g}") + "\n")
        return
    from ..study.answer import engine_answer

    out = {**sol.as_dict(), "scheme": scheme.value, "jitter": jitter}
    answer = engine_answer(problem, sol, out, u_err)
    verdict, rec, paper_engine = answer["verdict"], answer["recommendation"], answer["paper_engine"]
    if quiet:  # just the answer, for shell scripts: c0=$(c0tool -q solve ...) is the first line's c0
        sys.stdout.write(("none" if rec["c0"] is None else f"{rec['c0']:.6g}") + "\n")
        return
    from ..report.render import UNITS, solve_summary

    if as_json:
        emit_json({**out, "summary": solve_summary(out, verdict, rec, paper_engine), "engine": _engine_json(verdict, rec),
                   "units": UNITS, "recommendation": rec, "paper_engine": paper_engine})
        return
    from ..report.render import print_solve

    print_solve(out, verdict, rec, paper_engine)
