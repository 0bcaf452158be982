"""``c0tool table``: the paper's Table 2."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.assembly import Laplacian
from ..core.errors import InputError
from .common import JsonOpt, KOpt, LayersOpt, Metric, emit_json, finite, kernel_from_options, settings, wants_json


def table_cmd(
    ctx: typer.Context,
    kernels: Optional[list[str]] = typer.Option(None, "--kernels", help="Kernels to list (default: all built-ins); several: --kernels morris monaghan."),
    k: float = KOpt,
    alpha: float = typer.Option(0.1, "--alpha", min=0.0, help="alpha at which kappa is evaluated."),
    layers: int = LayersOpt,
    p: Optional[float] = typer.Option(None, "--p", help="Driving force per unit mass (default: Re = 100)."),
    laplacian: Laplacian = typer.Option(Laplacian.SEED, "--laplacian", help="seed or morris."),
    md: bool = typer.Option(False, "--md", help="Print a Markdown table."),
    engine: bool = typer.Option(False, "--engine", help="The engine's c0 table instead: per committed tune scene and tolerance pair, the cheapest feasible c0, its regime, its cost against 10 U, the velocity error there and the smallest feasible c0 (Markdown; --json, --csv)."),
    csv_out: bool = typer.Option(False, "--csv", help="With --engine: CSV instead of Markdown."),
    metric: Metric = typer.Option(Metric.MAX, "--metric", help="With --engine: the compaction a tolerance bounds, max (default), p99 or mean |rho/rho0 - 1| over the interior particles, or abs, the max of |rho/rho0 - 1| (rarefaction too)."),
    tune_dir: Optional[str] = typer.Option(None, "--tune-dir", help="With --engine: folder of tune results (default: the committed study)."),
    as_json: bool = JsonOpt,
):
    """The paper's Table 2: eps0 = eps_rho(T/2) and c0 = kappa U for each kernel, kappa as a
    closed form in alpha and Pi = p d / U^2 with numerical coefficients, and evaluated on
    the reference layer (printed), with the real time step against that of c0 = 10 U.

    Examples:

    ```
    c0tool table --md
    c0tool table --kernels morris monaghan --json
    ```
    """
    from ..core.kernels import builtin_names, builtin_spec, get_kernel
    from ..core.solve import PAPER_TABLE2_EPS0, Problem, Table2Row, kappa_closed_form, table2_row

    as_json = wants_json(ctx, as_json)
    if sum((md, csv_out, as_json)) > 1:  # one output format
        raise InputError("--md, --csv and --json are mutually exclusive")
    if engine:
        # these shape the paper's table only: given with --engine they were ignored, the whole table
        # printed as if they had selected it (--kernels selects the engine's rows too)
        given = [opt for name, opt in (("k", "--k"), ("alpha", "--alpha"), ("layers", "--layers"), ("p", "--p"),
                                       ("laplacian", "--laplacian"))
                 # (by name: the click that typer runs on need not be the one importable as click)
                 if getattr(ctx.get_parameter_source(name), "name", "DEFAULT") not in ("DEFAULT", "DEFAULT_MAP")]
        if given:
            raise InputError(f"{given[0]} does not go with --engine: its table lists every committed scene "
                             "(--kernels selects kernels)")
        for name in kernels or []:
            if name not in builtin_names():
                kernel_from_options(name, None, None, option="--kernels")  # raises, naming the option
        _engine_table(csv_out, as_json, metric.value, tune_dir, quiet=settings(ctx).quiet, kernels=kernels)
        return
    if csv_out or tune_dir is not None or metric is not Metric.MAX:
        raise InputError("--csv, --metric and --tune-dir go with --engine")
    finite(k, "--k", positive=True)
    finite(alpha, "--alpha")
    names = kernels or builtin_names()
    rows = []
    for name in names:
        if name not in builtin_names():
            kernel_from_options(name, None, None, option="--kernels")  # raises, naming the option
        spec = builtin_spec(name)
        if not spec.available:
            rows.append(Table2Row(kernel=name, available=False, eps0=PAPER_TABLE2_EPS0.get(name),
                                  eps0_source="published (paper Table 2), not computed",
                                  note=spec.unavailable_reason))
            continue
        P = Problem(kernel=get_kernel(name), k=k, layers=layers, p=p, alpha=alpha, laplacian=laplacian)
        # the full table keeps a row for a kernel without a c0 equation (eps0 and the reason);
        # naming that kernel with --kernels asks for its c0, which is refused (exit 2)
        rows.append(kappa_closed_form(P) if kernels else table2_row(P))
    if as_json:
        from dataclasses import asdict

        emit_json({"table": [asdict(r) for r in rows]})
        return
    from ..report.render import print_table2, table2_markdown

    if md:
        sys.stdout.write(table2_markdown(rows))
        return
    print_table2(rows)


def _engine_table(csv_out: bool, as_json: bool, metric: str, tune_dir: Optional[str], quiet: bool = False,
                  kernels: Optional[list[str]] = None) -> None:
    from pathlib import Path

    from ..study.calibration import load_studies, unreadable_files
    from ..study.plan import committed_plan_path, load_plan
    from ..study.table import engine_table, table_csv, table_json, table_markdown

    if tune_dir is not None and not Path(tune_dir).is_dir():
        raise InputError(f"--tune-dir {tune_dir}: no such folder")
    plan = load_plan(committed_plan_path())
    studies = load_studies(tune_dir)
    if not studies and not quiet:  # an empty table, said (on stderr: stdout stays the table)
        print(f"note: no finished c0tool tune results in {tune_dir or 'the committed study'}: the table is empty",
              file=sys.stderr)
    bad = unreadable_files(tune_dir)
    if bad and not quiet:  # skipped, said (a corrupt file is a scene missing from the table)
        print(f"note: {len(bad)} results file(s) could not be read as JSON and were skipped: {', '.join(bad)}",
              file=sys.stderr)
    from ..study.calibration import unfinished_scans

    part = [s.source for s in unfinished_scans(tune_dir)
            if not kernels or s.case.get("kernel") in kernels]
    if part and not quiet:  # left out, said: a scene being measured is not a scene missing from the study
        print(f"note: {len(part)} scene(s) whose tune has not finished are not in the table (c0tool solve answers "
              f"from their runs so far, marked so): {', '.join(part)}", file=sys.stderr)
    rows = engine_table(studies, plan.eps, (None, *plan.u_err), metric)
    if kernels:
        rows = [r for r in rows if r.kernel in kernels]
        if not rows and studies and not quiet:  # an empty table, said
            print(f"note: no committed scene of {', '.join(kernels)}: the table is empty", file=sys.stderr)
    if as_json:
        emit_json(table_json(rows))
    else:
        sys.stdout.write(table_csv(rows) if csv_out else table_markdown(rows))
