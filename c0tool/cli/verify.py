"""``c0tool verify``: the paper's c0 checked in PySPH, one run or a sweep."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.errors import InputError
from .common import JsonOpt, Steps, emit_json, finite, interactive, settings, wants_json


def verify_cmd(
    ctx: typer.Context,
    kernels: Optional[list[str]] = typer.Option(None, "--kernel", help="monaghan, morris or wendland-c2 (PySPH CubicSpline, QuinticSpline, WendlandQuintic); with --sweep it may be repeated."),
    eps: Optional[float] = typer.Option(None, "--eps", help="Allowed compaction eps0 (default: the layer's maximal eps_rho (15), = eps_rho(T/2) at k = 1)."),
    layers: int = typer.Option(8, "--layers", help="Rows N in the half channel, B = N sqrt(3)/2 d (the fluid rows are |l| <= N - 1, row N is the wall)."),
    c0: Optional[float] = typer.Option(None, "--c0", help="Run with this c0 (units of U)."),
    c0_rule: Optional[str] = typer.Option(None, "--c0-rule", help="tool: the tool's c0 from (34) (default); 10U: the rule of thumb (4)."),
    time: Optional[float] = typer.Option(None, "--time", help="Length of the measurement window (default: --periods full periods T = d N^2 / U (19))."),
    periods: Optional[float] = typer.Option(None, "--periods", help="Length of the measurement window in periods T (19), when --time is not given (default 3, the engine's rule: see docs/engine-convergence.md)."),
    re: float = typer.Option(10.0, "--re", help="Reynolds number U B / nu; p = 2 nu U / B^2 (9)."),
    alpha: float = typer.Option(0.1, "--alpha", help="Artificial viscosity coefficient alpha (31)."),
    k: float = typer.Option(1.0, "--k", help="Smoothing ratio k = h/d."),
    scheme: str = typer.Option("summation", "--scheme", help="summation: c0tool's set-up (summation density (11), cut-off EOS (13), velocity Verlet); wcsph: PySPH's WCSPHScheme (continuity density, Tait EOS, its integrator)."),
    columns: Optional[int] = typer.Option(None, "--columns", help="Particles per row (periodic width in d; default: the narrowest the kernel allows, ceil(2H/d) + 1, at Re <= 10 from the ideal lattice, else twice that and at least 10)."),
    jitter: float = typer.Option(0.0, "--jitter", help="Random displacement of the fluid particles at the start, as a fraction of d (fixed seed)."),
    mass: str = typer.Option("rho0", "--mass", help="rho0: m = sqrt(3)/2 d^2 rho0 (11); lattice: m such that the undisturbed lattice sums to rho0."),
    do_sweep: bool = typer.Option(False, "--sweep", help="Run c0 = 0.5, 1, 2 x the tool's c0 and 10 U; write the table, the plot and the results file."),
    out: str = typer.Option("reports/verify", "--out", help="Folder for the --sweep results: verify.json and verify_sweep.png."),
    build_dir: Optional[str] = typer.Option(None, "--build-dir", help="Folder for PySPH's generated and compiled code, reused by later runs (default: a temporary folder, removed)."),
    as_json: bool = JsonOpt,
):
    """Check the predicted c0 in PySPH: the paper's channel (plane Poiseuille flow (7), (9),
    triangular lattice, h = k d, fixed wall rows), summation density (11), the cut-off
    linear EOS (13), Monaghan's artificial viscosity (31) and the Morris viscous term
    (or PySPH's own WCSPHScheme with --scheme wcsph).
    The fluid starts on (7) and runs until steady; then over --periods periods T (19,
    default 3) it measures max and mean |rho/rho0 - 1| (15) of the interior particles
    (and the max in each period), the velocity error against
    (7), the steps and the wall time, and says whether max(rho/rho0 - 1) stayed within
    eps0. Needs the optional extra: pip install '.\\[verify]' (from a clone; c0tool\\[verify] once published)."""
    from pathlib import Path

    from ..engine import pysph_run as E

    as_json = wants_json(ctx, as_json)
    # every input check first: a bad option is exit 2 naming it, with or without PySPH
    if c0 is not None and c0_rule is not None:
        raise InputError("--c0 and --c0-rule are mutually exclusive")
    if c0_rule is not None and c0_rule not in ("tool", "10U"):
        raise InputError(f"--c0-rule must be tool or 10U, got {c0_rule!r}")
    names = _checked_kernels(kernels or [], do_sweep)
    if do_sweep and (c0 is not None or c0_rule is not None):
        raise InputError("--sweep chooses c0 itself: drop --c0 / --c0-rule")
    base, periods = _checked_scene(names, eps=eps, layers=layers, c0=c0, time=time, periods=periods, re=re,
                                   alpha=alpha, k=k, scheme=scheme, columns=columns, jitter=jitter, mass=mass)
    if build_dir is not None and Path(build_dir).exists() and not Path(build_dir).is_dir():
        raise InputError(f"--build-dir {build_dir}: exists and is not a folder")
    target = Path(out)
    if do_sweep and target.exists() and not target.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if not E.pysph_available():
        raise InputError(E.UNAVAILABLE_MESSAGE)
    show = interactive(ctx, as_json)
    if not do_sweep:
        _verify_one(base, eps=eps, c0=c0, c0_rule=c0_rule, build_dir=build_dir, as_json=as_json, show=show)
        return
    command = _sweep_command(names, base, eps=eps, time=time, periods=periods, columns=columns, out=out)
    json_path, png_path = _verify_sweeps(names, base, eps=eps, build_dir=build_dir, command=command,
                                         target=target, out=out, as_json=as_json, show=show)
    if not as_json and not settings(ctx).quiet:
        sys.stdout.write(f"{json_path}\n{png_path}\n")


def _checked_kernels(names: list[str], do_sweep: bool) -> list[str]:
    """The kernels asked for: each one the engine runs and has a c0 to check, none twice."""
    from ..core.kernels import builtin_names, builtin_spec
    from ..engine.kernelmap import KERNELS

    if not names:
        raise InputError(f"choose a kernel with --kernel NAME ({', '.join(KERNELS)})")
    for name in names:
        if name in builtin_names() and builtin_spec(name).c0_refusal:  # no c0 to check: say why
            raise InputError(f"--kernel {name}: {builtin_spec(name).c0_refusal}")
        if name not in KERNELS:
            raise InputError(f"--kernel {name}: not available for the PySPH run; choose one of {', '.join(KERNELS)}")
    if len(set(names)) != len(names):
        raise InputError("--kernel: a kernel is given twice")
    if not do_sweep and len(names) != 1:
        raise InputError("--kernel: give one kernel (several only with --sweep)")
    return names


def _checked_scene(names, *, eps, layers, c0, time, periods, re, alpha, k, scheme, columns, jitter, mass):
    """The run every kernel shares (c0 set per run) and the window in periods, checked."""
    from ..core.channel import period
    from ..engine.geometry import min_columns
    from ..engine.kernelmap import KERNELS
    from ..engine.spec import DEFAULT_WINDOW_PERIODS, RunParams, check_scene

    check_scene(scheme=scheme, mass=mass, jitter=finite(jitter, "--jitter"), alpha=finite(alpha, "--alpha"))
    if periods is None:
        periods = DEFAULT_WINDOW_PERIODS
    elif time is not None:
        raise InputError("--time and --periods are mutually exclusive")
    for value, name in ((re, "--re"), (k, "--k"), (periods, "--periods")):
        finite(value, name, positive=True)
    for value, name in ((eps, "--eps"), (c0, "--c0"), (time, "--time")):
        if value is not None:
            finite(value, name, positive=True)
    if layers < 2:
        raise InputError(f"--layers must be >= 2, got {layers}")
    if columns is not None:
        lo = max(min_columns(KERNELS[n]["R"] * k) for n in names)
        if columns < lo:
            raise InputError(f"--columns must be >= {lo} (ceil(2H/d) + 1), got {columns}")
    window_periods = periods if time is None else time / period(layers)
    base = RunParams(kernel=names[0], c0=1.0, scheme=scheme, N=layers, re=re, alpha=alpha, k=k,
                     ncols=columns, jitter=jitter, seed=0, mass=mass, window_periods=window_periods)
    return base, periods


def _verify_one(base, *, eps, c0, c0_rule, build_dir, as_json: bool, show: bool) -> None:
    """One run at the given c0, the 10 U rule or the paper's c0; print it or its JSON."""
    import dataclasses

    from ..engine import results as ER
    from ..engine import verify as EV

    paper = EV.paper_solution(base, eps)
    if c0 is not None:
        c0_used, source = float(c0), "given --c0"
    elif c0_rule == "10U":
        c0_used, source = EV.RULE_OF_THUMB, "rule of thumb c0 = 10 U (4)"
    else:
        if paper.c0 is None:
            raise InputError("the tool needs no c0 > 0 for this problem (no imbalance): give --c0")
        c0_used, source = paper.c0, "the tool's c0 (34)"
    with Steps(show, 1, "verify") as bar:
        bar.step(f"{base.kernel}: PySPH run")
        case = EV.verify_case(base.replace(c0=c0_used), paper, c0_source=source, build_dir=build_dir)
    if base.window_periods < 1 - 1e-9:
        case = dataclasses.replace(case, notes=case.notes + (
            f"the window {case.result.t_end - case.result.t_settle:.4g} is shorter than one period"
            f" T = {case.result.T:.4g}: the compaction is not sampled over a whole period",))
    record = ER.run_record(case)
    if as_json:
        emit_json({"kernel": base.kernel, "scheme": base.scheme, "eps0": case.eps0,
                   "problem": ER.sweep_record(_one_sweep(EV, case, paper, base))["problem"],
                   "tool": paper.to_dict(), **record})
        return
    from ..report.render_engine import print_verify_case

    print_verify_case(base.kernel, base.scheme, paper, record)


def _sweep_command(names, base, *, eps, time, periods, columns, out) -> str:
    """The canonical command line of a sweep, stored in its results file."""
    command = ["c0tool verify --sweep"] + [f"--kernel {n}" for n in names] + [
        f"--layers {base.N}", f"--re {base.re:g}", f"--alpha {base.alpha:g}", f"--k {base.k:g}"]
    if base.scheme != "summation":
        command.append(f"--scheme {base.scheme}")
    if columns is not None:
        command.append(f"--columns {columns}")
    if base.jitter:
        command.append(f"--jitter {base.jitter!r}")
    if base.mass != "rho0":
        command.append(f"--mass {base.mass}")
    if eps is not None:
        command.append(f"--eps {eps!r}")
    command.append(f"--time {time!r}" if time is not None else f"--periods {periods!r}")
    command.append(f"--out {out}")
    return " ".join(command)


def _verify_sweeps(names, base, *, eps, build_dir, command: str, target, out: str, as_json: bool,
                   show: bool) -> tuple[str, str]:
    """The sweep of every kernel, saved (results file and figure) and printed."""
    from ..engine import results as ER
    from ..engine import verify as EV
    from ..report.results import save_results

    with Steps(show, len(names) * (len(EV.SWEEP_FACTORS) + 1), "verify --sweep") as bar:
        sweeps = [EV.sweep(base.replace(kernel=name), eps0=eps, build_dir=build_dir, step=bar.step)
                  for name in names]
    doc = ER.results_document(sweeps, command)
    try:
        json_path, png_path = save_results(doc, target)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write the results ({exc.strerror or exc})") from None
    if as_json:
        emit_json({**doc, "files": [json_path, png_path]})
    else:
        from ..report.render_engine import print_sweeps

        print_sweeps(doc["sweeps"])
    return json_path, png_path


def _one_sweep(EV, case, paper, base):
    """A one-run Sweep, for the problem record of a single verify run."""
    from ..engine.geometry import lattice_viscous_factor

    return EV.Sweep(kernel=base.kernel, scheme=base.scheme, paper=paper, eps0=paper.eps0, cases=(case,),
                    viscous_lattice_factor=lattice_viscous_factor(base.kernel, base.k))
