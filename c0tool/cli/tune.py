"""``c0tool tune``: the cheapest c0 that meets the tolerances, measured in the engine.

The Typer command over :func:`c0tool.engine.tune.tune` (the search and the results file
live there; this module checks the options, draws the progress bar on a terminal, prints
the table and writes the figure). Registered on the group by :mod:`c0tool.cli`.
"""

from __future__ import annotations

import dataclasses
import shlex
import sys
from pathlib import Path
from typing import Optional

import typer

from ..core.errors import InputError
from ..engine.spec import DEFAULT_WINDOW_PERIODS, REFINE_REL_TOL
from .common import (Criteria, EngineKernel, Find, Mass, Metric, Reference, Scheme, Steps, emit_json, interactive,
                     output_folder, settings, wants_json)

__all__ = ["tune_cmd", "DASK_MISSING", "MISSES"]

DASK_MISSING = "--scheduler needs Dask distributed: pip install '.[dask]'"


class _GrowingSteps(Steps):
    """The progress bar of a search whose number of runs grows as it learns: it counts the
    runs as they finish (``done``) against those known to be needed (``planned``)."""

    def update(self, done: int, planned: int, text: str) -> None:
        if self._bar:
            self._bar.update(self._task, completed=done, total=max(planned, 1), description=f"tune: {text}")


#: what each goal can miss, said in the output and in docs/tune.md
MISSES = {
    "cheapest": "a passing band narrower than the scan step below the answer (--points sets the density); "
                "on the viscous plateau, a c0 below c0x that meets a tolerance c0x fails",
    "smallest": "a feasible band below a failing scan point, and one narrower than the scan step (--points)",
    "map": "a passing band narrower than the scan step (--points)",
}

def _command(case, jobs: int, scheduler: Optional[str], out: str, warm_start: bool = False) -> str:
    """The canonical command line of a case (stored with its results, printed to resume)."""
    from ..engine.tune import TuneCase

    default = TuneCase(kernel=case.kernel)
    parts = ["c0tool tune", f"--kernel {case.kernel}"] + [f"--eps {e:g}" for e in case.eps_tols]
    options = [("u_err_tol", "--u-err"), ("scheme", "--scheme"), ("N", "--layers"), ("re", "--re"),
               ("nu", "--nu"), ("alpha", "--alpha"), ("k", "--k"), ("jitter", "--jitter"),
               ("seed", "--seed"), ("mass", "--mass"), ("reference", "--reference"),
               ("points", "--points"), ("rel_tol", "--bracket"), ("c0_min", "--c0-min"),
               ("c0_max", "--c0-max"), ("window_periods", "--window"), ("ncols", "--columns"),
               ("max_steps", "--max-steps"), ("find", "--find"), ("criteria", "--criteria"),
               ("metric", "--metric")]
    for attr, opt in options:
        value = getattr(case, attr)
        if value is not None and (value != getattr(default, attr) or attr in ("N", "re", "nu")):
            parts.append(f"{opt} {value:g}" if isinstance(value, float) else f"{opt} {value}")
    if warm_start:
        parts.append("--warm-start")
    if jobs != 1:
        parts.append(f"--jobs {jobs}")
    if scheduler:
        parts.append(f"--scheduler {scheduler}")
    parts.append(f"--out {shlex.quote(out)}")
    return " ".join(parts)


def tune_cmd(
    ctx: typer.Context,
    kernel: Optional[EngineKernel] = typer.Option(None, "--kernel", help="The kernel (PySPH CubicSpline, QuinticSpline, WendlandQuintic)."),
    eps: Optional[list[float]] = typer.Option(None, "--eps", help="Compaction tolerance on max(rho/rho_ref - 1), e.g. 0.01; repeat it for several (one search serves all; the first is the headline)."),
    u_err: Optional[float] = typer.Option(None, "--u-err", help="Tolerance on the velocity error against (7) (relative L2 of the window-mean profile), co-equal with --eps: a c0 must meet both."),
    find: Find = typer.Option(Find.CHEAPEST, "--find", help="cheapest: the cheapest feasible c0 (c0x first where the viscous limit binds); smallest: also the lower end of the feasible range that holds it; map: every pass/fail crossing of the scan."),
    criteria: Criteria = typer.Option(Criteria.TEN_U, "--criteria", help="The criteria run beside the search: 10U (the 10 U rule, U/sqrt(eps)), all (also the paper's c0 and Morris 1997) or none."),
    scheme: Scheme = typer.Option(Scheme.SUMMATION, "--scheme", help="summation: c0tool's set-up (summation density, cut-off linear EOS); wcsph: PySPH's WCSPHScheme."),
    layers: int = typer.Option(16, "--layers", help="Rows N in the half channel, B = N sqrt(3)/2 d."),
    re: Optional[float] = typer.Option(None, "--re", help="Reynolds number U B / nu (default 10); p = 2 nu U / B^2 (9)."),
    nu: Optional[float] = typer.Option(None, "--nu", help="Kinematic viscosity instead of --re (units d U)."),
    alpha: float = typer.Option(0.1, "--alpha", help="Artificial viscosity coefficient alpha (31)."),
    k: float = typer.Option(1.0, "--k", help="Smoothing ratio k = h/d."),
    jitter: float = typer.Option(0.0, "--jitter", help="Random start displacements, as a fraction of d (fixed --seed)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the --jitter displacements."),
    mass: Mass = typer.Option(Mass.RHO0, "--mass", help="rho0: m = sqrt(3)/2 d^2 rho0 (the paper's); lattice: m such that the rest lattice sums to rho0."),
    reference: Reference = typer.Option(Reference.RHO0, "--reference", help="Compaction against rho0 (the paper's) or rest (the rest lattice's own summation density)."),
    metric: Metric = typer.Option(Metric.MAX, "--metric", help="The compaction --eps bounds: max over the interior particles and the window (the paper's; default), its 99th percentile p99, the mean |rho/rho0 - 1|, or abs, the max of |rho/rho0 - 1| (rarefaction too, which the cut-off EOS does not resist). On a disordered start a few particles set the max."),
    points: int = typer.Option(12, "--points", help="Log-spaced c0 values of the scan (a passing band narrower than its step can be missed)."),
    bracket: float = typer.Option(REFINE_REL_TOL, "--bracket", help="Refine each crossing the goal needs until hi/lo <= 1 + this."),
    c0_min: Optional[float] = typer.Option(None, "--c0-min", help="Lowest c0 of the scan, units of U (default: half the smallest paper's c0)."),
    c0_max: Optional[float] = typer.Option(None, "--c0-max", help="Highest c0 of the scan (default: 1.25 x the largest criterion, at least 12.5 U)."),
    window: float = typer.Option(DEFAULT_WINDOW_PERIODS, "--window", help="Measurement window after settling, in periods T = d N^2 / U (19); default 3, the engine's measured rule (docs/engine-convergence.md)."),
    columns: Optional[int] = typer.Option(None, "--columns", help="Periodic width in lattice spacings d (default: the narrowest the kernel allows)."),
    max_steps: Optional[int] = typer.Option(None, "--max-steps", help="Cap on the steps of a run (a capped run counts as failing)."),
    warm_start: bool = typer.Option(False, "--warm-start", help="Start each refinement run from the settled state of the nearest c0 already run (settles only acoustically); see docs/tune.md for what it saves and changes."),
    jobs: int = typer.Option(1, "--jobs", help="Runs in parallel local processes (the code is compiled once, before they start)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a Dask distributed scheduler to run on (extra [dask])."),
    out: str = typer.Option("reports/tune", "--out", help="Folder of the results file and figure (one file per case; a rerun resumes it)."),
    build_dir: Optional[str] = typer.Option(None, "--build-dir", help="Folder for PySPH's compiled code, kept for later tunes (default: temporary, removed on every exit)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (the contract in the README) instead of a table."),
):
    """Measure, in the engine, the cheapest c0 that keeps max(rho/rho0 - 1) within each
    tolerance (and the velocity error within --u-err). Where the viscous limit binds
    (c0x = 2 nu/h - U > 0) it runs c0x first; a tolerance c0x meets is answered there.
    Otherwise it scans c0 upwards in cost and refines the bracket below the first pass.
    The answer is printed and saved as soon as it is known; the criteria runs follow.
    Each run is saved at once; rerunning the same command resumes, also after SIGTERM or
    Ctrl-C. Needs the optional extra: pip install '.\\[verify]'.

    Examples:

    ```
    c0tool tune --kernel morris --eps 0.01 --layers 16 --re 10 --jobs 2
    c0tool tune --kernel monaghan --eps 0.01 --layers 10 --re 100 --find smallest
    c0tool tune --kernel wendland-c2 --eps 0.01 --mass lattice --criteria all
    c0tool tune --kernel monaghan --eps 0.01 --u-err 0.02 --find map --json
    ```
    """
    from ..engine.runner import Interrupted

    as_json = wants_json(ctx, as_json)
    case, target = _case(kernel, eps, u_err, find, criteria, scheme, layers, re, nu, alpha, k, jitter, seed, mass,
                         reference, metric, points, bracket, c0_min, c0_max, window, columns, max_steps, out, build_dir)
    engine = _engine(case, jobs, scheduler)
    command = _command(case, jobs, scheduler, out, warm_start)
    human = not as_json and not settings(ctx).quiet
    try:
        result = _run(ctx, case, engine, jobs, scheduler, target, build_dir, command, warm_start, as_json, human)
    except Interrupted as exc:
        where = f" in {exc.results_path}" if exc.results_path else ""
        sys.stderr.write(f"c0tool: interrupted by {exc}: {exc.new_runs} new runs, {exc.runs_kept} runs kept{where}; "
                         f"resume with: {command}\n")
        raise typer.Exit(exc.exit_code) from None
    _report(ctx, result, target, out, as_json)


def _case(kernel, eps, u_err, find, criteria, scheme, layers, re, nu, alpha, k, jitter, seed, mass, reference, metric,
          points, bracket, c0_min, c0_max, window, columns, max_steps, out, build_dir):
    """The case the options describe, and the output folder: every check before any engine work."""
    from ..engine.tune import TuneCase

    if kernel is None:
        raise InputError(f"choose a kernel with --kernel NAME ({', '.join(k.value for k in EngineKernel)})")
    if not eps:
        raise InputError("give a tolerance with --eps TOL (e.g. --eps 0.01)")
    if re is not None and nu is not None:
        raise InputError("--re and --nu are mutually exclusive")
    target = output_folder(out, "--out")
    if build_dir is not None:
        output_folder(build_dir, "--build-dir")
    case = TuneCase(kernel=kernel.value, eps_tols=tuple(eps), u_err_tol=u_err, scheme=scheme.value, N=layers,
                    re=10.0 if re is None and nu is None else re, nu=nu, alpha=alpha, k=k,
                    jitter=jitter, seed=seed, mass=mass.value, reference=reference.value, points=points,
                    rel_tol=bracket, c0_min=c0_min, c0_max=c0_max, window_periods=window,
                    ncols=columns, max_steps=max_steps, find=find.value, criteria=criteria.value,
                    metric=metric.value).validate()
    return case, target


def _engine(case, jobs: int, scheduler: Optional[str]):
    """The engine (C0TOOL_TUNE_ENGINE or PySPH), refused before any work if the machine cannot run the case."""
    from ..engine.tune import check_engine, default_engine, engine_from_env, pysph_available

    if jobs < 1:
        raise InputError(f"--jobs must be a positive integer, got {jobs}")
    if jobs > 1 and scheduler:
        raise InputError("--jobs and --scheduler are mutually exclusive (the cluster sets the parallelism)")
    if scheduler:
        try:
            import distributed  # noqa: F401  (only whether it is there)
        except ImportError:
            raise InputError(DASK_MISSING) from None
    engine = engine_from_env()
    if engine is None:
        if not pysph_available():
            from ..engine.pysph_run import UNAVAILABLE_MESSAGE  # the one install message

            raise InputError(UNAVAILABLE_MESSAGE)
        engine = default_engine()
    check_engine(engine, case, jobs, scheduler)  # the memory a run needs, against the machine's
    return engine


def _run(ctx, case, engine, jobs, scheduler, target, build_dir, command, warm_start, as_json, human):
    from ..engine.tune import tune

    with _GrowingSteps(interactive(ctx, as_json), 1, "tune") as bar:
        on_answer = (lambda res: _print_answer(res, bar)) if human else None
        try:
            return tune(case, engine=engine, jobs=jobs, scheduler=scheduler, out_dir=target,
                        build_dir=build_dir, command=command, warm_start=warm_start, progress=bar.update,
                        on_answer=on_answer)
        except OSError as exc:
            raise InputError(f"--out {target}: cannot write the results ({exc.strerror or exc})") from None


def _print_answer(result, bar) -> None:
    """The answer, printed the moment the search has it (the criteria runs follow)."""
    from ..report.render_engine import print_tune_answer

    if bar._bar is not None:
        bar._bar.stop()  # print below a stopped bar, then let it draw again
    print_tune_answer(result, MISSES[result.case.find])
    if bar._bar is not None:
        bar._bar.start()


def _report(ctx, result, target: Path, out: str, as_json: bool) -> None:
    doc = result.to_json()
    figure = _write_figure(doc, target / f"{result.case.name()}.png", out, dataclasses.asdict(result.case))
    if as_json:
        emit_json(doc)
        return
    if settings(ctx).quiet:  # just the answer, as solve: c0=$(c0tool -q tune ...) (in units of U)
        sys.stdout.write(("none" if doc["cheapest"] is None else f"{doc['cheapest']['c0']:.6g}") + "\n")
        return
    from ..report.render_engine import print_tune

    print_tune(result, doc, MISSES[result.case.find])
    sys.stdout.write(f"{result.results_path}\n{figure}\n")


def _write_figure(doc: dict, path: Path, out: str, case: dict | None = None) -> Path:
    from ..report import plots

    try:
        return plots.save(plots.tune_figure(doc, case=case), path)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write the figure ({exc.strerror or exc})") from None
