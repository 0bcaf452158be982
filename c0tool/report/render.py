"""What the commands print for people: rich tables and plain lines (no computing here).

Every piece of text that goes into a rich table or a printed line passes through
:func:`markup.escape <rich.markup.escape>` (via :func:`table` and :func:`line`), so that
``[ms]`` in a header or a kernel expression such as ``q[1]`` is printed as written
instead of being taken for rich markup and swallowed. Colour only at a terminal: the
console is rich's, which writes plain text to a pipe or file.
"""

from __future__ import annotations

import math


def escape(text: str) -> str:
    """``text`` with rich markup escaped (rich is imported only when something is drawn,
    so that ``--json`` output, which uses :func:`solve_summary`, starts without it)."""
    from rich.markup import escape as _escape

    return _escape(text)

__all__ = ["console", "table", "line", "UNITS", "solve_summary", "scene_words", "recommendation_line", "paper_line",
           "c0x_lines", "engine_lines", "print_kernels", "print_eps", "print_solve",
           "print_table2", "table2_markdown", "print_bench"]

#: what the number c0 is, and where it goes in an engine
UNITS = (
    "Units: c0 is in the units of U (kappa = c0/U; d cancels), so c0 = kappa U_max of your flow. In an engine: "
    "PySPH, the c0 argument of its schemes and equations of state (e.g. WCSPHScheme(c0=...), whose own answer "
    "--scheme wcsph gives: the engine's answer is for the scheme its first line names); DualSPHysics, "
    "SpeedSound (or CoefSound = SpeedSound / SpeedSystem, SpeedSystem being the maximum system speed, by "
    "default sqrt(g H_swl)); SPHinXsys, c_f of WeaklyCompressibleFluid(rho0_f, c_f, mu_f)."
)


def console():
    from rich.console import Console

    return Console(highlight=False)


def table(title: str | None, columns, justify: str | None = None):
    """A rich table whose title and headers are printed as written (markup escaped)."""
    from rich.table import Table

    t = Table(title=None if title is None else escape(title))
    for col in columns:
        t.add_column(escape(col), justify=justify or "left")
    return t


def add_row(t, *cells) -> None:
    t.add_row(*(escape(str(c)) for c in cells))


def line(con, text: str, bold: str | None = None) -> None:
    """Print one line as written; ``bold`` is an escaped prefix printed in bold."""
    con.print((f"[bold]{escape(bold)}[/bold]" if bold else "") + escape(text))


# -- kernels, eps ------------------------------------------------------------------------------------

def print_kernels(rows: list[dict]) -> None:
    t = table("Kernels (2-D, q = r/h)", ("name", "R", "W(r, h)", "|int W dA - 1|"))
    for r in rows:
        if r["available"]:
            add_row(t, r["name"], f"{r['R']:g}", r["formula"], f"{r['normalisation_error']:.1e}")
        else:
            add_row(t, r["name"], f"{r['R']:g}", "not available: " + r["note"], "-")
    console().print(t)


def print_eps(out: dict) -> None:
    t = table(f"eps_rho for {out['kernel']} (R = {out['R']:g}), k = {out['k']:g}, layer n = {out['layer']} "
              f"of N = {out['layers']}", ("quantity", "value", "meaning"))
    t.columns[1].justify = "right"
    for key, meaning in [
        ("eps_0", "natural lattice, t = 0"),
        ("eps_half", "t = T/2 (odd rows shifted by d/2)"),
        ("eps_mean", "exact mean over T"),
        ("eps_max", f"maximum over T, at t/T = {out['t_max']:.12f}"),
        ("eps_min", f"minimum over T, at t/T = {out['t_min']:.12f}"),
        ("positive_fraction", "fraction of T with eps > 0 (P_i > 0 by (13))"),
    ]:
        add_row(t, key, f"{out[key]:.9f}" if key != "positive_fraction" else f"{out[key]:.6f}", meaning)
    con = console()
    con.print(t)
    line(con, f"layer: {out['layer_note']}")


# -- solve ---------------------------------------------------------------------------------------------

def _pc(x: float) -> str:
    return f"{100 * x:.3g} %"


def _pc_under(x: float, tol: float | None) -> str:
    """A compaction that met ``tol``, with the digits it takes to print below it (0.9996 % at
    a 1 % tolerance, not "1 %", which reads as the tolerance itself)."""
    for digits in (3, 4, 5):
        text = f"{100 * x:.{digits}g}"
        if tol is None or x > tol or float(text) < 100 * tol:
            return f"{text} %"
    return f"{100 * x:.6g} %"  # at the tolerance itself, or a hair below it


def scene_words(sol: dict) -> str:
    """The scene solve answered, in words: kernel, N, Re, alpha, k, the mass and the scheme (the
    engine's answer is the scheme's own: WCSPHScheme's cheapest c0 is not summation density's)."""
    re = f", Re = {sol['re']:.4g}" if sol.get("re") is not None else ""
    mass = ", lattice mass" if sol.get("mass") == "lattice" else ""
    start = f", start disordered by {sol['jitter']:g} d" if sol.get("jitter") else ""
    scheme = {"summation": ", summation density", "wcsph": ", PySPH's WCSPHScheme"}.get(sol.get("scheme", "summation"), f", scheme {sol.get('scheme')}")
    return f"{sol['kernel']}, N = {sol['layers']}{re}, alpha = {sol['alpha']:g}, k = {sol['k']:g}{mass}{start}{scheme}"


def _evidence(rec: dict, worst: str = "") -> str:
    """Mach, the measured compaction and velocity error, and the cost against 10 U (``worst``:
    words that say the measurements are the largest of several runs)."""
    parts = [f"Mach {rec['mach']:.3g}"]
    if rec["measured"]:
        parts += [f"max compaction {_pc_under(rec['eps_max'], rec.get('eps_tol'))}",
                  f"velocity error {_pc(rec['u_err_l2'])}{worst}"]
    else:
        parts += ["compaction and velocity error not measured"]
    from ..core.timestep import TIED

    binds = ("the viscous and cfl limits are equal there" if rec["dt_limit"] == TIED
             else f"{rec['dt_limit']} limit binds")
    parts.append(f"{rec['steps_vs_10U']:.3g} x the steps per unit time of c0 = 10 U ({binds})")
    return ", ".join(parts)


def same_cost_words(ranges) -> str:
    """"from 0.0514 U to 0.0902 U and from 0.379 U to 25 U costs the same steps (the viscous limit
    binds; runs between these ranges failed)": where failures split the c0 of equal cost, the
    sentence names each range, so that it never reads as one."""
    parts = [f"from {lo:.3g} U to {hi:.3g} U" if f"{lo:.3g}" != f"{hi:.3g}" else f"at {lo:.3g} U" for lo, hi in ranges]
    return (" and ".join(parts) + " costs the same steps (the viscous limit binds"
            + ("; runs between these ranges failed)" if len(parts) > 1 else ")"))


def _duration(seconds: float) -> str:
    """A wall time as a user reads one: minutes below 1.5 h, hours above."""
    return f"{seconds / 60:.2g} min" if seconds < 5400 else f"{seconds / 3600:.2g} h"


def _outside_n(N: int, span) -> str:
    """What the committed tunes' N range says of a tune at N outside it (more particles and more
    steps per period take longer; no more than that is measured)."""
    if not span or span[0] <= N <= span[1]:
        return ""
    lo, hi = span
    more = "longer" if N > hi else "less"
    return f", all at N = {lo} to {hi}: at N = {N} expect {more}"


def _seeds_words(d: dict, sol: dict) -> str:
    """Where a disordered start's c0 comes from: every seed's scan, and each seed's own cheapest."""
    n = len(d["seeds"])
    own = [p["cheapest_c0_over_U"] for p in d["seeds"] if p["cheapest_c0_over_U"] is not None]
    each = ", ".join(f"{x:.3g}" for x in own)
    spread = (f"; the seeds' own cheapest: {each} U, median {d['median_c0_over_U']:.3g} U" if n > 1 else "")
    if len(own) < n:
        spread += f" ({n - len(own)} of the {n} found none)"
    if own and max(own) < d["c0_over_U"] * (1 - 1e-9):  # why the largest of them is not the answer
        top = next(p for p in d["seeds"] if p["cheapest_c0_over_U"] == max(own))
        spread += f"; {max(own):.3g} U, the largest of them, {_elsewhere(top['elsewhere'])}"
    tol = ("" if math.isclose(d["eps_tol"], sol["eps0"], rel_tol=1e-9) else f", at the committed tolerance {d['eps_tol']:g}")
    grid = "" if d["refined"] else ", on the grid of their runs (the searches refined other tolerances)"
    top = "; it is the top of every seed's scan: no larger c0 was run" if d.get("at_scan_top") else ""
    return (f"measured in this scene from a start disordered by {d['jitter']:g} d, {n} seed{'s' if n != 1 else ''}"
            f" ({_files(d['sources'])}{tol}): the cheapest c0 that every seed ran and met"
            f"{grid}{spread}{top}")


#: the criterion line of the paper's c0 as the engine runs it (solve's engine verdict and the seeds')
PAPER_ENGINE_LABEL = "paper's c0 (34) with the engine's Laplacian morris, as tune computes it"


def _seeds_named(ks) -> str:
    """'seed 1' / 'seeds 2, 3'."""
    return f"seed{'s' if len(ks) > 1 else ''} {', '.join(map(str, ks))}"


def _elsewhere(e: dict) -> str:
    """'failed in seeds 2, 3' / 'was not run in seed 1': what a seed's own cheapest did in the others."""
    near = e.get("nearest") or []
    close = ("" if not near else " (their nearest runs: " + "; ".join(
        f"seed {n['seed']}, {n['c0_over_U']:.5g} U, {'met it' if n['met'] else 'failed'}" for n in near) + ")")
    parts = ([f"failed in {_seeds_named(e['failed_in'])}"] if e["failed_in"] else []) + (
        [f"was not run in {_seeds_named(e['not_run_in'])}{close}"] if e["not_run_in"] else [])
    return " and ".join(parts) or "met it in every seed"


def seed_lines(d: dict) -> list[str]:
    """The engine's verdict on a disordered start, seed by seed (``solve --jitter``)."""
    from ..study.scan import span

    out = [f"Engine verdict, this scene from a start disordered by {d['jitter']:g} d ({len(d['seeds'])} "
           f"seed{'s' if len(d['seeds']) != 1 else ''}, tolerance {d['eps_tol']:g}):"]
    for p in d["seeds"]:
        c = p["cheapest_c0_over_U"]
        got = (f"cheapest c0 meeting {d['eps_tol']:g} = {c:.4g} U (max eps {_pc(p['eps_max'])}, velocity error "
               f"{_pc(p['u_err_l2'])})" if c is not None else f"no c0 of its scan met {d['eps_tol']:g}")
        if c is not None and p.get("failed_above"):
            lo, hi = p["failed_above"]
            got += f", and its run{'s' if lo != hi else ''} at {span(lo, hi, ' U')} above it failed"
        if c is not None and p.get("elsewhere") and (p["elsewhere"]["failed_in"] or p["elsewhere"]["not_run_in"]):
            got += f"; {c:.4g} U {_elsewhere(p['elsewhere'])}"
        out.append(f"  seed {p['seed']} ({p['source']}): {got}; its scan reached {p['scan_top']:.3g} U")
    return out + _criteria_over_seeds(d)


def _criteria_over_seeds(d: dict) -> list[str]:
    """What the paper's c0 and the rules did in each seed, beside the seeds' own answer."""
    from ..core.criteria import LABELS

    out = []
    for name, v in (d.get("criteria") or {}).items():
        label = PAPER_ENGINE_LABEL if name == "paper" else LABELS.get(name, name)
        said = ([f"meets {d['eps_tol']:g} in {_seeds_named(v['met_in'])}"] if v["met_in"] else []) + (
            [f"does not meet {d['eps_tol']:g} in {_seeds_named(v['failed_in'])}"] if v["failed_in"] else []) + (
            [f"not run in {_seeds_named(v['not_run_in'])}"] if v["not_run_in"] else [])
        lo_hi = v.get("eps_max")
        meas = "" if not lo_hi else f" (max eps {_pc(lo_hi[0])}" + (
            "" if _pc(lo_hi[0]) == _pc(lo_hi[1]) else f" to {_pc(lo_hi[1])}") + " where the run went to the end)"
        out.append(f"  {label} = {v['c0_over_U']:.4g} U: " + "; ".join(said) + meas)
    return out


def _files(sources: list[str]) -> str:
    """Files that differ only in the seed as one name with the seeds in braces (``...s{1,2,3}_...``)."""
    import re

    parts = [re.fullmatch(r"(.*_j[0-9.]+s)(\d+)(_.*)", x) for x in sources]
    if len(sources) > 1 and all(parts) and len({(m.group(1), m.group(3)) for m in parts}) == 1:
        return parts[0].group(1) + "{" + ",".join(m.group(2) for m in parts) + "}" + parts[0].group(3)
    return ", ".join(sources)


def holdout_words(rec: dict, kind: str) -> str:
    """What the leave-one-scene-out record (:func:`c0tool.study.holdout.record`) says of answers of
    this kind, as a sentence; empty without a record."""
    h = rec.get("holdout")
    if not h or "met" not in h:
        return ""
    rest = [f"{h[k]} {w}" for k, w in (("failed", "failed it"),
                                        ("between", "lay between a run that met it and one that failed"),
                                        ("above_scan", "lay above the top of its scan"),
                                        ("below_scan", "lay below its scan")) if h.get(k)]
    return (f" In a leave-one-scene-out check of the committed study, {kind} met the held-out scene's compaction "
            f"tolerance in {h['met']} of {h['answers']} answers ("
            + "; ".join([", ".join(rest)] * bool(rest) + ["measured on an earlier state of the study"] * (not h["current"])
                        + [h["file"]]) + ").")


def nearest_words(rec: dict) -> str:
    """The nearest committed case's c0 quoted beside a rule's answer (``rec["nearest"]``), as
    another scene's measurement with how such c0s fared held out; empty where none is quoted."""
    near = rec.get("nearest")
    if not near:
        return ""
    from ..study.caveats import growth_clause

    c, got = near["case"], near.get("record")
    farther = got is not None and near["scene_distance"] > got["farthest"] * (1 + 1e-9)
    low = near.get("eps_min")
    fell = ("" if low is None or -low <= near["eps0"] else
            f", min (rho/rho0 - 1) {_pc(low)} (below rho0 by more than eps0 = {near['eps0']:g}, which bounds the "
            "compression only)")
    how = "; ".join([f"Mach {near['mach']:.3g}, max eps {_pc(near['eps_max'])}{fell}, velocity error {_pc(near['u_err_l2'])}",
                     f"{near['steps_vs_10U']:.3g} x the steps of 10 U in this scene"] + near["chosen"])
    return (f" Another scene's c0, not the answer: the nearest committed case, N = {c['layers']}, Re = {c['re']:.3g} "
            f"({near['file']}; {near['scene_distance']:.3g} away in |ln N ratio| + |ln Re ratio|"
            + (f", farther than the {got['farthest']:.3g} the record's cases lay within" if farther else "")
            + ("" if not (o := near.get("nearer_other_regime")) else
               f"; the nearest of this scene's time-step regime: a nearer one, N = {o['layers']}, Re = {o['re']:.3g}, "
               f"{o['scene_distance']:.3g} away, lies in the other")
            + f"), met {near['eps_tol']:g} at {near['c0_over_U']:.4g} U ({how})."
            + ("" if not (g := near.get("growth")) else
               f" Its compaction there had not settled in that case's window: {growth_clause(g, near['eps0'])}.")
            + ("" if got is None else
               f" Held out one scene at a time, such a c0 met the held-out scene's compaction tolerance in "
               f"{got['borrowed_met']} of {got['answers']} answers, the rule's in {got['rule_met']} of the same "
               f"{got['answers']}" + ("" if got["current"] else " (measured on an earlier state of the study)") + "."))


def recommendation_line(sol: dict, verdict: dict | None, rec: dict) -> str:
    """The first line of ``solve``: the recommended c0, its source and its evidence."""
    from ..study.scan import costs_least, span, unjudged_words
    from ..study.table import tied_ranges

    head = f"Summary for eps0 = {sol['eps0']:.4g} ({scene_words(sol)}): "
    tol = ("" if rec["eps_tol"] is None or abs(rec["eps_tol"] - sol["eps0"]) <= 1e-12 * sol["eps0"]
           else f", at the committed tolerance {rec['eps_tol']:g}")
    took = rec.get("tune_wall_time_s")
    spent = (rec.get("unfinished") or {}).get("spent_s")
    expect = ("" if not took else f" (expected about {_duration(took['median_s'])}{' in all' if spent else ''}"
              f": {took['words']}" + _outside_n(sol["layers"], took.get("N_range"))
              + (f"; its sessions so far took {_duration(spent)}" if spent else "")
              # an estimate already overrun is the fit's, not this scene's: its rest is not known
              + (", more than the estimate: how much is left is not known" if spent and spent > took["median_s"] else "")
              + ")")
    measure = ((f" Refine it at this tolerance: {rec['tune_command']}{expect}." if rec["tune_command"] else "")
               if rec.get("refined_at")
               else f" Measure this scene: {rec['tune_command']}{expect}." if rec["tune_command"]
               else "" if rec["basis"] in ("none", "measured") else
               " The engine does not run this scene (kernel or EOS), so c0tool tune cannot measure it.")
    if rec["c0"] is None:
        return head + f"no c0 to recommend: {rec['reason']}." + measure
    c0 = f"use c0 = {rec['c0_over_U']:.4g} U"
    if rec.get("disordered"):
        d = rec["disordered"]
        refine = ("" if not rec["tune_command"] else
                  f" The seeds' runs that compressed more than {d['eps_tol']:g} were stopped early, so a cheaper c0 may "
                  f"meet {sol['eps0']:g}: "
                  f"refine it at this tolerance, one seed per run: {rec['tune_command']} (and --seed 2, 3){expect}.")
        return (head + f"{c0}, {_seeds_words(d, sol)}: {_evidence(rec, worst=' (the largest over the seeds)')}."
                + refine)
    only = rec.get("compaction_only")
    both = ("" if not only else
            f" It is the cheapest run of the scan meeting --u-err {rec['u_err_tol']:g} too; the cheapest meeting the "
            f"compaction tolerance alone, {only['c0_over_U']:.4g} U, had a velocity error of {_pc(only['u_err_l2'])}.")
    if rec["basis"] == "measured" and rec.get("unfinished"):
        part = rec["unfinished"]
        resume = f" Resume it: {rec['tune_command']}{expect}." if rec["tune_command"] else ""
        least = costs_least(sol, rec["c0_over_U"])
        tied = part.get("same_cost")
        same = "" if not tied or only else f" Every run of it meeting eps0 {same_cost_words(tied)}; this one compresses least."
        return (head + f"{c0}, measured in this scene's unfinished tune ({part['file']}, {part['runs']} runs so far: "
                "the cheapest of them meeting eps0; its search has not finished, "
                + ("but no c0 costs fewer steps here, the viscous limit binding up to c0x" if least
                   else "so a cheaper c0 may meet it") + f"): {_evidence(rec)}.{same}{both}{resume}")
    if rec["basis"] == "measured" and rec.get("refined_at"):
        return (head + f"{c0}, measured in this scene ({rec['file']}: the cheapest of its runs meeting eps0 = "
                f"{sol['eps0']:.4g} itself; its search refined the tolerance {rec['refined_at']:g}, not this one"
                + ("; no c0 costs fewer steps, the viscous limit binding up to c0x"
                   if costs_least(sol, rec["c0_over_U"]) else "")
                + ("" if not rec.get("unjudged_cheaper") else
                   unjudged_words(rec["unjudged_cheaper"], rec["refined_at"], sol["eps0"])) + "): "
                f"{_evidence(rec)}." + both + measure)
    if rec["basis"] == "measured":
        # the verdict's tie is this scene's only where the verdict is (not for an unfinished tune's runs)
        tied = [] if rec.get("unfinished") else (verdict or {}).get("same_cost_c0_over_U") or []
        same = (f" Every feasible c0 {same_cost_words(tied_ranges(tied, verdict['feasible_ranges']))}; this one "
                "compresses least." if len(tied) > 1 and not only else "")
        unjudged = ("" if not rec.get("unjudged_cheaper") else
                    unjudged_words(rec["unjudged_cheaper"], rec["eps_tol"], sol["eps0"]))
        refine = f" Refine it at this tolerance: {rec['tune_command']}{expect}." if rec["tune_command"] else ""
        island = rec.get("alone")
        alone = ("" if not island else
                 f" Not the cheaper {island['c0_over_U']:.4g} U, which met it alone ("
                 + (f"its nearest runs below and above, at {island['below']:.4g} and {island['above']:.4g} U, failed"
                    if island["below"] is not None else
                    f"the lowest run of its scan; the next above, at {island['above']:.4g} U, failed")
                 + "): a c0 that met a tolerance in one run between failures is no c0 to rely on.")
        return (head + f"{c0}, measured in this scene ({rec['file']}{tol}{unjudged}): {_evidence(rec)}.{same}{alone}{both}"
                f"{refine}")
    if rec["basis"] == "model":
        return head + f"{c0}, {rec['source']}: {_evidence(rec)}." + holdout_words(rec, "c0s from the model") + measure
    return (head + f"{c0} ({rec['source']}: {rec['reason']}): {_evidence(rec)}."
            + holdout_words(rec, "the rule's c0, where solve gave it for a held-out scene,") + nearest_words(rec)
            + measure)


def paper_line(sol: dict, verdict: dict | None, paper_engine: dict | None) -> str:
    """The paper's c0 (34) as solve computed it, its cost, and whether the engine ran that c0."""
    paper = sol["criteria"]["paper"]
    if paper["c0"] is None:
        return "The paper's criterion asks for no c0 > 0 here."
    # the criteria's steps_vs_10U is against the rule's c0 = U/sqrt(eps0), which is 10 U at 1 % only;
    # named, so that it does not read as the c0 = 10 U of the recommendation's cost
    rule = sol["criteria"]["rule_10U"]["c0_over_U"]
    text = (f"The paper's c0 (34, Laplacian {sol['laplacian']}) = {paper['c0_over_U']:.4g} U would take "
            f"{paper['steps_vs_10U']:.3g} x the steps of the 10 U rule"
            + ("" if math.isclose(rule, 10.0, rel_tol=1e-9) else f" (U/sqrt(eps0) = {rule:.4g} U here)"))
    if paper["c0"] < sol["U"]:
        text += ", but it is below U (supersonic)"
    measured = (paper_engine or {}).get("verdict") if sol["laplacian"] == "morris" else None
    if measured:
        return text + (f"; in the engine this scene {'met' if measured['feasible'] else 'did not meet'} "
                       f"{measured['eps_tol']:g} at this c0 (max eps {_pc(measured['eps_max'])}).")
    return text + ("; the engine did not run this c0" + (" (the engine's own paper c0, Laplacian morris, and its "
                                                          "verdict are below)" if verdict else "") + ".")


def c0x_lines(sol: dict, rec: dict | None = None) -> list[str]:
    """What the time-step rule says about a larger c0 for this scene: the free range up to
    c0x = 2 nu/h - U, what a larger c0 buys and what it costs (at the recommended c0,
    else at 10 U)."""
    from ..core.timestep import time_step, viscous_crossover

    U, h, nu, alpha = sol["U"], sol["k"] * sol["d"], sol["nu"], sol["alpha"]
    c0x = sol.get("c0x")
    from ..core.criteria import RULE_OF_THUMB_EPS, rule_10U

    at, where = ((rec["c0"], "the recommended c0") if rec and rec.get("c0") is not None
                 else (rule_10U(U, RULE_OF_THUMB_EPS), "10 U"))
    cost = (f"a larger c0 buys less compaction (|rho/rho0 - 1| ~ (U/c0)^2) and costs artificial viscosity "
            f"alpha c0 h ({alpha * at * h:.3g} at {where}, {alpha * at * h / nu:.3g} x nu), which lowers the "
            "velocity's accuracy, and in schemes with a background pressure (p0 = rho0 c0^2 in PySPH's TVF) a "
            "larger p0.")
    if c0x is None:
        raw = viscous_crossover(U, h, nu, signed=True)
        return [f"No free range: c0x = 2 nu/h - U = {raw / U:.3g} U <= 0, so the CFL limit binds for every c0 and "
                f"each larger c0 costs more steps (dt = 0.25 h/(c0 + U)); {cost}"]
    return [f"Free range: up to c0x = 2 nu/h - U = {c0x / U:.4g} U the viscous limit binds, so every c0 up to there "
            f"costs the same step (dt = 0.125 h^2/nu = {time_step(c0x, U, h, nu).dt_visc:.4g}); {cost}"]


def engine_lines(sol: dict, verdict: dict | None, paper_engine: dict | None) -> list[str]:
    """The committed engine verdict, each criterion's verdict beside the c0 it was measured at."""
    from ..core.criteria import LABELS
    from ..study.scan import nearest_case_words

    if verdict is None:
        return []
    c = verdict["case"]
    tol = f"{verdict['eps_tol']:.4g}"
    extra = verdict.get("runs_in_file")
    runs = (f"{verdict['runs']} runs" + (f" of its search ({extra} in the file)" if extra and extra > verdict["runs"] else "")
            + f", tolerance {tol}")
    if verdict["this_scene"]:
        head = f"Engine verdict, this scene ({verdict['source']}, {runs}):"
    else:
        head = (f"Engine verdict of another scene, {nearest_case_words(verdict)}, {verdict['scene_distance']:.3g} "
                f"away ({verdict['source']}, {runs}); not this scene's:")
    out = [head]
    best = verdict.get("cheapest")
    if best:
        top = verdict.get("scan_top")
        ranges = ", ".join(f"[{lo:.3g}, {hi:.3g}" + (" = the highest c0 its search ran]" if top and hi >= top else "]")
                           for lo, hi in verdict["feasible_ranges"])
        out.append(f"  cheapest c0 meeting {tol} = {best['c0_over_U']:.4g} U (max eps {_pc(best['eps_max'])}, "
                   f"velocity error {_pc(best['u_err_l2'])}); feasible c0/U {ranges}")
    else:
        out.append(f"  no run of the scan met {tol}")
    for name, v in (verdict.get("criteria") or {}).items():
        if not (isinstance(v, dict) and "feasible" in v) or v.get("c0_over_U") is None:
            continue
        label = LABELS.get(name, name)
        if name == "paper":
            label = (PAPER_ENGINE_LABEL
                     + ("" if verdict["this_scene"] else " for that scene"))
        if v.get("feasible") is None:  # the tune did not run this criterion (--criteria): no verdict to print
            out.append(f"  {label} = {v['c0_over_U']:.4g} U: not run by that tune (c0tool tune --criteria all "
                       "measures it)")
            continue
        meas = (" (the run blew up)" if v.get("stable") is False else
                "" if v.get("eps_max") is None else
                f" (max eps at least {_pc(v['eps_max'])}: stopped early)" if v.get("stopped_early") else
                f" (max eps {_pc(v['eps_max'])})")
        out.append(f"  {label} = {v['c0_over_U']:.4g} U: {'meets' if v['feasible'] else 'does not meet'} {tol} "
                   f"in the engine{meas}")
    pe = paper_engine or {}
    if pe.get("c0_over_U") is not None and pe.get("verdict") is None:
        out.append(f"  this scene's paper's c0 with the engine's Laplacian morris = {pe['c0_over_U']:.4g} U: not run "
                   "by the engine")
    paper = sol["criteria"]["paper"]
    if sol["laplacian"] != "morris" and paper["c0"] is not None:
        x = paper["c0_over_U"]
        inside = [r for r in verdict["feasible_ranges"] if r[0] <= x <= r[1]] if verdict["this_scene"] else []
        where = f"; it lies between runs that met {tol}, in [{inside[0][0]:.4g}, {inside[0][1]:.4g}]" if inside else ""
        out.append(f"  solve's paper's c0 (Laplacian {sol['laplacian']}, eq. 14 as printed) = {x:.4g} U: not run by "
                   f"the engine{where}")
    return out


def solve_summary(sol: dict, verdict: dict | None, rec: dict, paper_engine: dict | None = None) -> str:
    """The answer in words: the recommended c0 with its evidence, then the paper's c0.

    ``rec`` is :func:`c0tool.study.recommend.recommend`'s; ``paper_engine`` the engine's
    paper c0 (Laplacian morris) with the engine's verdict on it where one was measured.
    """
    return recommendation_line(sol, verdict, rec) + " " + paper_line(sol, verdict, paper_engine)


def print_solve(sol: dict, verdict: dict | None, rec: dict, paper_engine: dict | None = None) -> None:
    """solve for people: the answer and what it does to the flow first, then the derivation."""
    con = console()
    line(con, recommendation_line(sol, verdict, rec))
    for w in rec["warnings"]:
        line(con, w, bold="warning: ")
    for text in c0x_lines(sol, rec):
        line(con, text)
    line(con, paper_line(sol, verdict, paper_engine))
    for text in engine_lines(sol, verdict, paper_engine):
        line(con, text)
    if rec.get("disordered"):
        for text in seed_lines(rec["disordered"]):
            line(con, text)
    elif verdict is None and sol.get("jitter"):
        line(con, f"No committed engine run of this scene from a start disordered by {sol['jitter']:g} d"
                  + (f": c0tool tune measures it, one seed per run ({rec['tune_command']}, and --seed 2, 3)"
                     if rec["tune_command"] else "") + ".")
    elif verdict is None:
        from ..study.calibration import TUNE_DIR_ENV

        scheme = sol.get("scheme", "summation")
        line(con, "No committed engine case of this kernel, alpha, k and mass"
                  + ("" if scheme == "summation" else f" with the {scheme} scheme")
                  + ": only the engine tells which c0 keeps "
                  "the compaction within eps0" + (f" (run {rec['tune_command']})" if rec["tune_command"] else "")
                  + f"; ${TUNE_DIR_ENV} names a folder of your own c0tool tune results.")
    line(con, f" (R = {sol['R']:g}, k = {sol['k']:g}), layer {sol['layer']}: {sol['layer_note']}",
         bold=f"c0 for {sol['kernel']}")
    line(con, f"Equation (34), F_A - F_B = 0:\n  {sol['equation']}")
    t = table(None, ("parameter", "value", "note"))
    t.columns[1].justify = "right"
    for r in [
        ("eps0", f"{sol['eps0']:.6g}", sol["eps0_source"]), ("alpha", f"{sol['alpha']:g}", "artificial viscosity (31)"),
        ("U", f"{sol['U']:g}", ""), ("N", f"{sol['layers']}", "rows in the half channel"), ("d", f"{sol['d']:g}", ""),
        ("p", f"{sol['p']:.6g}", sol["p_source"]), ("nu", f"{sol['nu']:.6g}", ""), ("laplacian", sol["laplacian"], ""),
        ("gamma", f"{sol['gamma']:g}", "EOS exponent"), ("t_B / T", f"{sol['t_B']:.9f}", "arrangement B"),
        ("a", f"{sol['a']:.6e}", "reaction term a c0^2"), ("b", f"{sol['b']:.6e}", "artificial viscosity b c0"),
        ("c", f"{sol['c']:.6e}", "external field + viscous imbalance"), ("branch", sol["branch"], sol["quadratic"]),
    ]:
        add_row(t, *r)
    con.print(t)
    if sol["c0"] is None:
        line(con, "No c0 > 0 is needed: the two arrangements are in balance (no imbalance).")
    else:
        line(con, f"c0 = {sol['c0']:.6g}  (kappa = c0/U = {sol['kappa']:.6g})")
        line(con, f"time step dt = min(0.25 h/(c0 + U), 0.125 h^2/nu) = {sol['dt']:.6g} ({sol['dt_limit']} limit binds; "
                  f"CFL {sol['dt_cfl']:.6g}, viscous {sol['dt_visc']:.6g}); {sol['dt_ratio_vs_10U']:.3g} x the step "
                  "of c0 = 10 U")
    t = table(f"c0 for eps0 = {sol['eps0']:.4g}, side by side (steps for the same simulated time)",
              ("criterion", "c0 / U", "dt", "limit", "steps per period", "steps vs 10 U rule"))
    for name, c in sol["criteria"].items():
        if c["c0"] is None:
            add_row(t, c["title"], "none", "-", "-", "-", "-")
        else:
            add_row(t, c["title"], f"{c['c0_over_U']:.4g}", f"{c['dt']:.4g}", c["dt_limit"],
                    f"{c['steps_per_period']:.4g}", f"{c['steps_vs_10U']:.3g}")
    con.print(t)
    line(con, UNITS)
    for w in sol["warnings"]:
        line(con, w, bold="warning: ")
    for note in sol["notes"]:
        line(con, f"note: {note}")


# -- table ---------------------------------------------------------------------------------------------

TABLE2_HEADER = ["kernel", "eps0", "c0 = kappa U", "kappa", "branch", "dt / dt(10 U)"]


def _table2_body(rows) -> list[list[str]]:
    return [[r.kernel, "-" if r.eps0 is None else f"{r.eps0:.5f}",
             r.closed_form or "not available", "-" if r.kappa is None else f"{r.kappa:.6g}",
             r.branch or "-", "-" if r.dt_ratio_vs_10U is None else f"{r.dt_ratio_vs_10U:.3g} ({r.dt_limit})"]
            for r in rows]


def table2_markdown(rows) -> str:
    lines = ["| " + " | ".join(TABLE2_HEADER) + " |", "|" + "---|" * len(TABLE2_HEADER)]
    lines += ["| " + " | ".join(b) + " |" for b in _table2_body(rows)]
    return "\n".join(lines) + "\n"


def print_table2(rows) -> None:
    t = table("Table 2: c0 = kappa U, Pi = p d / U^2", TABLE2_HEADER)
    for b in _table2_body(rows):
        add_row(t, *b)
    con = console()
    con.print(t)
    for r in rows:
        if r.available:
            line(con, f"{r.kernel}: {r.note}")
    line(con, "dt / dt(10 U): the real step dt = min(0.25 h/(c0 + U), 0.125 h^2/nu) at this c0 over that at "
              "c0 = 10 U, with the limit that binds at this c0")


# -- bench ---------------------------------------------------------------------------------------------

def print_bench(result: dict) -> None:
    con = console()
    for acc in result["accuracy"]:
        unit = result["unit"][acc["kernel"]]
        ref = acc["reference"]
        t = table(f"{acc['kernel']}, k = {acc['k']:g}, layer {acc['layer']} of N = {acc['N']}: "
                  f"eps_max = {ref['eps_max']} at t/T = {ref['t_max']}, eps_mean = {ref['eps_mean']} "
                  f"({ref['digits']}-digit reference)",
                  ("quantity", "samples", "time [ms]", "time / unit", "|error|", "|t error| / T"), justify="right")
        for r in acc["max"]:
            add_row(t, f"max, {r['samples_per_cycle']}/cycle, sampled", r["samples"],
                    f"{r['seconds_sampled'] * 1e3:.3f}", f"{r['seconds_sampled'] / unit:.1f}", f"{r['error_sampled']:.1e}", "")
            add_row(t, f"max, {r['samples_per_cycle']}/cycle, refined", r["samples"],
                    f"{r['seconds_refined'] * 1e3:.3f}", f"{r['seconds_refined'] / unit:.1f}", f"{r['error_refined']:.1e}",
                    f"{r['t_error_refined']:.1e}")
        for r in acc["mean"]:
            add_row(t, f"mean, {r['method']}", "-" if r["samples"] is None else r["samples"],
                    f"{r['seconds'] * 1e3:.3f}", f"{r['seconds'] / unit:.1f}", f"{r['error']:.1e}", "")
        con.print(t)
    t = table("solve (numeric path, N = 20) and the symbolic assembly of F_A - F_B",
              ("kernel", "solve cold [s]", "solve warm [ms]", "symbolic sums [s]", "equation text [s]",
               "text cached [ms]"), justify="right")
    for r in result["solve"]:
        add_row(t, r["kernel"], f"{r['solve_numeric_cold_s']:.3f}", f"{r['solve_numeric_warm_s'] * 1e3:.2f}",
                f"{r['symbolic_imbalance_s']:.3f}", f"{r['equation_text_s']:.3f}", f"{r['equation_text_cached_s'] * 1e3:.2f}")
    con.print(t)
    t = table("sweep of kappa = c0/U over eps0 x alpha x p d/U^2 x N (target: 10^5 points < 0.5 s)",
              ("kernel", "points", "sums cold [s]", "sums cached [s]", "roots [s]", "total warm [s]", "points/s"),
              justify="right")
    for r in result["sweep"]:
        add_row(t, r["kernel"], r["points"], f"{r['sums_cold_s']:.3f}", f"{r['sums_from_cache_s']:.4f}",
                f"{r['roots_s']:.4f}", f"{r['total_warm_s']:.4f}", f"{r['points_per_s']:.3g}")
    con.print(t)
    e = result["eps_rho"]
    line(con, f"eps_rho over {e['points']} times ({e['kernel']}, layer {e['layer']} of {e['N']}): "
              f"{e['ratio_eps_to_kernel']:.1f} x one kernel evaluation over as many points (target <= 20); "
              f"direct sums {e['ratio_direct_to_kernel']:.1f} x; max |fast - direct| = {e['max_abs_difference_fast_vs_direct']:.1e}")
    s = result["startup"]
    if s is not None:
        line(con, f"start-up: {s['command']}: median {s['solve_json_s']:.3f} s = {s['ratio']:.2f} x "
                  f"python -c \"import numpy\" ({s['import_numpy_s']:.3f} s), median of {s['runs']}, warm cache "
                  f"(target <= {s['target_ratio']:g})")
