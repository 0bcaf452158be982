"""What ``verify`` and ``tune`` print for people: the engine's runs as rich tables.

Like :mod:`c0tool.report.render` (whose :func:`~c0tool.report.render.table`,
:func:`~c0tool.report.render.add_row` and :func:`~c0tool.report.render.line` escape every
cell), nothing here computes: the numbers come from the engine's result objects and
their JSON documents.
"""

from __future__ import annotations

import math

from .render import add_row, console, line, table

__all__ = ["print_verify_case", "print_sweeps", "print_tune", "print_tune_answer"]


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


def print_verify_case(kernel: str, scheme: str, paper, r: dict) -> None:
    """One verify run: the problem, the window, the measurements and the verdict."""
    con = console()
    m, w = r["measured"], r["window"]
    line(con, f" ({scheme} scheme): c0 = {r['c0']:.6g} U ({r['c0_source']})", bold=f"PySPH check of c0 for {kernel}")
    line(con, f"problem: N = {paper.N}, k = {paper.k:g}, alpha = {paper.alpha:g} (nu = {paper.nu:.6g}, p = {paper.p:.6g}), "
              f"Laplacian {paper.laplacian}; " + (f"tool's c0 = {paper.c0:.6g} U for eps0 = {paper.eps0:.6g}" if paper.c0
                                                 else "the tool needs no c0 > 0"))
    line(con, f"window: t = {w['t_settle']:.6g} .. {w['t_end']:.6g} ({w['periods']:.3g} T), "
              f"dt = {r['dt']:.4g} ({r['dt_limit']} limit)")
    t = table(None, ("measured", "value", "meaning"))
    t.columns[1].justify = "right"
    for key, fmt, meaning in _VERIFY_ROWS:
        v = m.get(key)
        add_row(t, key, "n/a" if v is None else format(v, fmt), meaning)
    add_row(t, "steps", f"{r['steps']}", "time steps")
    add_row(t, "kinematic eps max", f"{paper.kinematic['eps_max']:.6f}", "eps_rho over T for the ideal lattice motion (15)")
    con.print(t)
    line(con, r["verdict"])
    for note in r["notes"]:
        line(con, f"note: {note}")


def print_sweeps(sweeps: list[dict]) -> None:
    """Each sweep of a verify results document: one table, then its verdict."""
    from ..engine.results import paper_run_outcome, table_rows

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
        text, _ = paper_run_outcome(sw)
        if text:
            line(con, text)


# -- tune --------------------------------------------------------------------------------------------

def _run_cells(case, result, i: int, r, marks: dict) -> list[str]:
    eps = r.eps_max if case.reference == "rho0" else r.eps_max_rest
    verdicts = []
    for v in result.verdicts:
        if not r.stable or r.truncated:
            verdicts.append("unstable" if not r.stable else "capped")
        elif r.stopped_early is not None:
            verdicts.append("fail, stopped")
        else:
            verdicts.append("pass" if v.feasible[i] else "fail")
    tags = list(marks.get(r.c0, []))
    if case.c0x is not None and abs(r.c0 / case.c0x - 1) < 1e-9:
        tags.insert(0, "c0x")
    if (r.details.get("replay") or {}).get("interpolated"):
        tags.append("interpolated")
    stop = r.stopped_early
    eps_text = _pc(eps) if stop is None else f">{_pc(eps)}"  # a stopped run's max so far: a lower bound
    return [f"{r.c0:.4g}", eps_text, _pc(r.compaction_mean), _pc(r.u_err_l2),
            "n/a" if not math.isfinite(r.flow_rate_ratio) else f"{r.flow_rate_ratio:.3f}",
            f"{r.steps}" + ("" if stop is None else f" (stop t={stop['t']:.0f})"), r.dt_limit[:4],
            "n/a" if not math.isfinite(r.wall_time_s) else f"{r.wall_time_s:.3g}", *verdicts, " ".join(tags)]


def _tolerance_text(case, v) -> str:
    return f"max eps <= {v.eps_tol:g}" + (f" and u err <= {case.u_err_tol:g}" if case.u_err_tol else "")


def _cheapest_line(con, case, result, v) -> None:
    """One tolerance's answer: the cheapest c0 with its evidence, or why there is none."""
    from ..engine.tune import steps_per_time, steps_vs_10U

    tol = _tolerance_text(case, v)
    # the paper's lattice cannot meet such a tolerance; the engine's particles may relax from it
    below = (f"The tolerance is at or below the undisturbed lattice's own compaction, "
             f"{100 * result.lattice_floor:.4g} % against {case.reference}: only particles that relax from the "
             "lattice meet it; --mass lattice or --reference rest measures against the lattice's own density."
             if v.below_floor else "")
    if v.cheapest is None:
        line(con, ": no c0 in the scan is feasible." + (f" {below}" if below else ""), bold=tol)
        if v.closest is not None:
            c = v.closest
            line(con, f"  closest run: c0 = {c.c0:.4g} U, max eps {_pct(c.eps_max)}, u err {_pct(c.u_err_l2)}")
        return
    c = v.cheapest
    where = ""
    if case.c0x is not None and abs(c.c0 / case.c0x - 1) < 1e-9:
        where = " = c0x, the top of the viscous plateau (every c0 below it costs the same step)"
    line(con, f": cheapest c0 = {c.c0:.4g} U{where}, measured in this scene (max eps {_pct(c.eps_max)}, "
              f"u err {_pct(c.u_err_l2)}, Mach {1.0 / c.c0:.3g}, dt limit {c.dt_limit}, "
              f"{steps_per_time(case, c):.4g} steps per unit time, {steps_vs_10U(case, c):.3g} x those of c0 = 10 U)"
              + (f". {below}" if below else ""), bold=tol)


def print_tune_answer(result, misses: str) -> None:
    """The answer as soon as the search has it, before the criteria runs that remain."""
    con = console()
    t = result.time_to_answer_s
    line(con, f" after {t:.1f} s" + ("; the criteria runs follow" if not result.complete else ""),
         bold=f"answer ({result.case.find})")
    for v in result.verdicts:
        _cheapest_line(con, result.case, result, v)
    line(con, f"  --find {result.case.find} can miss {misses}")


def _print_tolerance(con, case, result, v) -> None:
    """One tolerance's verdict: the answer, the feasible ranges the runs show, each criterion."""
    from ..core.criteria import CRITERIA, LABELS

    _cheapest_line(con, case, result, v)
    if v.ranges:
        top = result.runs[-1].c0
        ranges = ", ".join(f"[{lo:.4g}, {hi:.4g}" + (" = top of the runs]" if hi >= top else "]")
                           for lo, hi in v.ranges)
        scope = "" if case.find == "map" else f" (as far as --find {case.find} ran; --find map maps them)"
        line(con, f"  feasible c0/U in {ranges}{scope}")
    if len(v.same_cost) > 1:
        line(con, f"  the viscous limit binds: c0 = {min(v.same_cost):.4g} .. {max(v.same_cost):.4g} U cost the "
                  f"same; the one with the smallest joint margin max(eps/eps_tol, u_err/u_err_tol) is taken")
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
        stopped = " (stopped early: a lower bound)" if r.stopped_early else ""
        line(con, f"  {LABELS[name]}: c0 = {cr.c0:.4g} U, {'feasible' if cr.feasible else 'NOT feasible'} "
                  f"(max eps {_pct(r.eps_max)}{stopped}, u err {_pct(r.u_err_l2)}{cost})")


def print_tune(result, doc: dict, misses: str = "") -> None:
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
            if c.c0 is not None and c.run is not None:
                marks.setdefault(c.c0, []).append(f"{SHORT_LABELS[name]}@{v.eps_tol:g}")
    visc = f"Re = {doc['re']:.4g} (nu = {doc['nu']:.4g})"
    plateau = f"c0x = {case.c0x:.4g} U" if case.c0x is not None else "no viscous plateau (the CFL limit binds)"
    line(con, f", scheme {case.scheme}: N = {case.N}, {visc}, alpha = {case.alpha:g}, "
              f"k = {case.k:g}, jitter = {case.jitter:g}, mass {case.mass}, compaction against {case.reference}; "
              f"window {case.window_periods:g} T after settling; {plateau}; --find {case.find}",
         bold=f"tune {case.kernel}")
    t = table(None, ("c0/U", "max eps %", "mean|eps| %", "u err %", "Q/Q7", "steps", "dt lim", "wall s",
                     *[f"<={e:g}" for e in case.eps_tols], "note"), justify="right")
    t.box, t.pad_edge, t.padding, t.show_header = box.SIMPLE_HEAD, False, (0, 1), True
    for i, r in enumerate(result.runs):
        add_row(t, *_run_cells(case, result, i, r, marks))
    con.print(t)
    line(con, "note: " + ", ".join(f"{SHORT_LABELS[n]} = {d}" for n, d in
                                   (("paper", "the paper's c0 (34)"), ("rule_10U", "U/sqrt(eps)"),
                                    ("morris1997", "Morris, Fox & Zhu 1997"))) + ", @ tolerance; "
              "a stopped run failed every tolerance before its window ended (its max eps is a lower bound)")
    for v in result.verdicts:
        _print_tolerance(con, case, result, v)
    if misses:
        line(con, f"--find {case.find} can miss {misses}")
    answer = "" if result.time_to_answer_s is None else f"answer after {result.time_to_answer_s:.1f} s, "
    line(con, f"{doc['runs_used']} runs used ({doc['runs_made']} made now, {doc['runs_reused']} from the results "
              f"file; {doc['steps_simulated']} steps simulated); {answer}this tune {result.tune_wall_time_s:.1f} s "
              f"in all its sessions")


# -- study -------------------------------------------------------------------------------------------

def print_study(outcome) -> None:
    """A study: one row per scene (case, status, runs, new runs, wall time), then the total."""
    con = console()
    if not con.is_terminal:
        con.width = max(con.width, 150)
    t = table(f"study {outcome.plan}", ("#", "case", "status", "runs", "new", "wall s", "note"))
    for s in outcome.scenes:
        add_row(t, s.index + 1, s.case, s.status, s.runs_used, s.runs_new, f"{s.wall_time_s:.1f}", s.note)
    con.print(t)
    done = sum(s.status == "done" for s in outcome.scenes)
    line(con, f"{done} of {len(outcome.scenes)} scenes tuned, {sum(s.runs_new for s in outcome.scenes)} new runs; "
              f"the study took {outcome.wall_time_s:.1f} s")
