"""What ``verify`` and ``tune`` print for people: the engine's runs as rich tables.

Like :mod:`c0tool.report.render` (whose :func:`~c0tool.report.render.table`,
:func:`~c0tool.report.render.add_row` and :func:`~c0tool.report.render.line` escape every
cell), nothing here computes: the numbers come from the engine's result objects and
their JSON documents.
"""

from __future__ import annotations

import math

from .render import add_row, console, line, table

__all__ = ["print_verify_case", "print_sweeps", "print_tune"]


def _pc(x) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.3g}"


def _pct(x) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.3g} %"


# -- verify ------------------------------------------------------------------------------------------

#: the rows of one verify run's table: key in ``measured``, format, meaning
_VERIFY_ROWS = (
    ("compaction_max", ".6f", "max |rho/rho0 - 1|, interior particles, over the window"),
    ("compaction_mean", ".6f", "mean |rho/rho0 - 1|"),
    ("eps_max", ".6f", "max (rho/rho0 - 1): compared with eps0"),
    ("eps_max_rest", ".6f", "max (rho/rho_rest - 1), rho_rest the rest lattice's density"),
    ("eps_min", ".6f", "min (rho/rho0 - 1)"),
    ("u_err_l2", ".4f", "velocity error against (7), relative L2 of the window mean"),
    ("flow_rate_ratio", ".4f", "flow rate / that of (7)"),
    ("run_time_s", ".3g", "wall time of the time stepping, s"),
    ("compile_time_s", ".3g", "PySPH code generation and build, s"),
)


def print_verify_case(kernel: str, scheme: str, tool, r: dict) -> None:
    """One verify run: the problem, the window, the measurements and the verdict."""
    con = console()
    m, w = r["measured"], r["window"]
    line(con, f" ({scheme} scheme): c0 = {r['c0']:.6g} U ({r['c0_source']})", bold=f"PySPH check of c0 for {kernel}")
    line(con, f"problem: N = {tool.N}, k = {tool.k:g}, alpha = {tool.alpha:g} (nu = {tool.nu:.6g}, p = {tool.p:.6g}), "
              f"Laplacian {tool.laplacian}; " + (f"tool's c0 = {tool.c0:.6g} U for eps0 = {tool.eps0:.6g}" if tool.c0
                                                 else "the tool needs no c0 > 0"))
    line(con, f"window: t = {w['t_settle']:.6g} .. {w['t_end']:.6g} ({w['periods']:.3g} T), "
              f"dt = {r['dt']:.4g} ({r['dt_limit']} limit)")
    t = table(None, ("measured", "value", "meaning"))
    t.columns[1].justify = "right"
    for key, fmt, meaning in _VERIFY_ROWS:
        v = m.get(key)
        add_row(t, key, "n/a" if v is None else format(v, fmt), meaning)
    add_row(t, "steps", f"{r['steps']}", "time steps")
    add_row(t, "kinematic eps max", f"{tool.kinematic['eps_max']:.6f}", "eps_rho over T for the ideal lattice motion (15)")
    con.print(t)
    line(con, r["verdict"])
    for note in r["notes"]:
        line(con, f"note: {note}")


def print_sweeps(sweeps: list[dict]) -> None:
    """Each sweep of a verify results document: one table, then its verdict."""
    from ..engine.results import sweep_verdict, table_rows

    con = console()
    for sw in sweeps:
        pb = sw["problem"]
        t = table(f"{sw['kernel']} ({sw['scheme']}): N = {pb['N']}, k = {pb['k']:g}, alpha = {pb['alpha']:g}, "
                  f"Re = {pb['Re']:g}, eps0 = {sw['eps0']:.4g}, tool's c0 = {sw['tool']['c0']:.4g} U",
                  ("c0", "c0/U", "max |eps|", "mean |eps|", "max eps / eps0", "u error", "window t", "steps",
                   "time / 10 U"), justify="right")
        for r in table_rows(sw):
            add_row(t, r["label"], f"{r['c0_over_U']:.4g}", f"{r['compaction_max']:.5f}", f"{r['compaction_mean']:.5f}",
                    f"{r['eps_max_over_eps0']:.3g}", f"{r['u_err_l2']:.4f}", f"{r['t_settle']:.4g}..{r['t_end']:.4g}",
                    f"{r['steps']}", f"{r['time_vs_10U']:.3g}")
        con.print(t)
        text, _ = sweep_verdict(sw)
        if text:
            line(con, text)


# -- tune --------------------------------------------------------------------------------------------

def _run_cells(case, result, i: int, r, marks: dict) -> list[str]:
    eps = r.eps_max if case.reference == "rho0" else r.eps_max_rest
    verdicts = []
    for v in result.verdicts:
        if not r.stable or r.truncated:
            verdicts.append("unstable" if not r.stable else "capped")
        else:
            verdicts.append("pass" if v.feasible[i] else "fail")
    return [f"{r.c0:.4g}", _pc(eps), _pc(r.compaction_mean), _pc(r.u_err_l2),
            "n/a" if not math.isfinite(r.flow_rate_ratio) else f"{r.flow_rate_ratio:.3f}",
            f"{r.steps}", r.dt_limit[:4], "n/a" if not math.isfinite(r.wall_time_s) else f"{r.wall_time_s:.3g}",
            *verdicts, " ".join(marks.get(r.c0, []))]


def _print_tolerance(con, case, result, v) -> None:
    """One tolerance's verdict: the feasible ranges, the cheapest c0 and each criterion."""
    from ..core.criteria import CRITERIA, LABELS
    from ..engine.tune import steps_per_time

    tol = f"max eps <= {v.eps_tol:g}" + (f" and u err <= {case.u_err_tol:g}" if case.u_err_tol else "")
    if v.cheapest is None:
        line(con, ": no c0 in the scan is feasible.", bold=tol)
        if v.closest is not None:
            c = v.closest
            line(con, f"  closest run: c0 = {c.c0:.4g} U, max eps {_pct(c.eps_max)}, u err {_pct(c.u_err_l2)}")
    else:
        c = v.cheapest
        top = result.runs[-1].c0
        ranges = ", ".join(f"[{lo:.4g}, {hi:.4g}" + (" = top of the scan]" if hi >= top else "]")
                           for lo, hi in v.ranges)
        line(con, f": feasible c0/U in {ranges}; cheapest c0 = {c.c0:.4g} U "
                  f"(max eps {_pct(c.eps_max)}, u err {_pct(c.u_err_l2)}, dt limit {c.dt_limit}, "
                  f"{steps_per_time(case, c):.4g} steps per unit time)", bold=tol)
        if len(v.same_cost) > 1:
            line(con, f"  the viscous limit binds: c0 = {min(v.same_cost):.4g} .. {max(v.same_cost):.4g} U "
                      f"cost the same; the one with the smallest max eps is taken")
    for name in CRITERIA:
        cr = v.criteria[name]
        if cr.c0 is None:
            line(con, f"  {LABELS[name]}: no c0")
            continue
        r = cr.run
        if r is None:
            line(con, f"  {LABELS[name]}: c0 = {cr.c0:.4g} U, not run (--criteria all runs it)")
            continue
        cost = "" if cr.steps_vs_cheapest is None else f", {cr.steps_vs_cheapest:.3g} x the cheapest's steps"
        line(con, f"  {LABELS[name]}: c0 = {cr.c0:.4g} U, {'feasible' if cr.feasible else 'NOT feasible'} "
                  f"(max eps {_pct(r.eps_max)}, u err {_pct(r.u_err_l2)}{cost})")


def print_tune(result, doc: dict) -> None:
    """A tune: the scene, one row per run, then each tolerance's verdict and the cost of the tune."""
    from rich import box

    from ..core.criteria import SHORT_LABELS

    con = console()
    if not con.is_terminal:  # a file or a pipe: the whole table, not columns cut to 80
        con.width = max(con.width, 150)
    case = result.case
    marks: dict[float, list[str]] = {}
    for v in result.verdicts:
        for name, c in v.criteria.items():
            if c.c0 is not None:
                marks.setdefault(c.c0, []).append(f"{SHORT_LABELS[name]}@{v.eps_tol:g}")
    visc = f"Re = {doc['re']:.4g} (nu = {doc['nu']:.4g})"
    line(con, f", scheme {case.scheme}: N = {case.N}, {visc}, alpha = {case.alpha:g}, "
              f"k = {case.k:g}, jitter = {case.jitter:g}, mass {case.mass}, compaction against {case.reference}; "
              f"window {case.window_periods:g} T after settling", bold=f"tune {case.kernel}")
    t = table(None, ("c0/U", "max eps %", "mean|eps| %", "u err %", "Q/Q7", "steps", "dt lim", "wall s",
                     *[f"<={e:g}" for e in case.eps_tols], "criterion"), justify="right")
    t.box, t.pad_edge, t.padding, t.show_header = box.SIMPLE_HEAD, False, (0, 1), True
    for i, r in enumerate(result.runs):
        add_row(t, *_run_cells(case, result, i, r, marks))
    con.print(t)
    line(con, "criterion: " + ", ".join(f"{SHORT_LABELS[n]} = {d}" for n, d in
                                        (("paper", "the paper's c0 (34)"), ("rule_10U", "U/sqrt(eps)"),
                                         ("morris1997", "Morris, Fox & Zhu 1997"))) + ", @ tolerance")
    for v in result.verdicts:
        _print_tolerance(con, case, result, v)
    line(con, f"{doc['runs_used']} runs ({result.runs_new} new, {doc['runs_used'] - result.runs_new} from the results "
              f"file) in {result.rounds} rounds; tune took {result.tune_wall_time_s:.1f} s")

