"""What the commands print for people: rich tables and plain lines (no computing here).

Every piece of text that goes into a rich table or a printed line passes through
:func:`markup.escape <rich.markup.escape>` (via :func:`table` and :func:`line`), so that
``[ms]`` in a header or a kernel expression such as ``q[1]`` is printed as written
instead of being taken for rich markup and swallowed. Colour only at a terminal: the
console is rich's, which writes plain text to a pipe or file.
"""

from __future__ import annotations


def escape(text: str) -> str:
    """``text`` with rich markup escaped (rich is imported only when something is drawn,
    so that ``--json`` output, which uses :func:`solve_summary`, starts without it)."""
    from rich.markup import escape as _escape

    return _escape(text)

__all__ = ["console", "table", "line", "UNITS", "solve_summary", "print_kernels", "print_eps", "print_solve",
           "print_table2", "table2_markdown", "print_bench"]

#: what the number c0 is, and where it goes in an engine
UNITS = (
    "Units: c0 is in the units of U (kappa = c0/U; d cancels), so c0 = kappa U_max of your flow. In an engine: "
    "PySPH, the c0 argument of its schemes and equations of state (e.g. WCSPHScheme(c0=...)); DualSPHysics, "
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

def _cost(c: dict) -> str:
    return f"{c['steps_vs_10U']:.3g} x the steps of the 10 U rule ({c['dt_limit']} limit binds)"


def _nearest(verdict: dict) -> str:
    """The committed case a verdict comes from, and its answer, in words."""
    c = verdict["case"]
    best = verdict.get("cheapest")
    what = (f"its cheapest c0 meeting {verdict['eps_tol']:.3g} was {best['c0_over_U']:.4g} U" if best
            else f"no c0 of its scan met {verdict['eps_tol']:.3g}")
    return (f"the nearest committed case (N = {c['layers']}, Re = {c['re']:.3g}, alpha = {c['alpha']:g}, "
            f"k = {c['k']:g}, tolerance {verdict['eps_tol']:.3g}) is {verdict['source']}: {what}")


def solve_summary(sol: dict, verdict: dict | None) -> str:
    """One line: which c0 to use for the tolerance, and what the alternatives cost.

    Without an engine verdict the advice is the larger of the two rules (they are what
    practitioners rely on); the paper's c0 is shown with its cost and, when c0 < U, as
    supersonic and unverified.
    """
    crit, eps0 = sol["criteria"], sol["eps0"]
    paper, r10, morris = crit["paper"], crit["rule_10U"], crit["morris1997"]
    rule = morris if morris["c0"] > r10["c0"] else r10
    rule_name = "Morris 1997" if rule is morris else "the 10 U rule"
    other = r10 if rule is morris else morris
    other_name = "the 10 U rule" if rule is morris else "Morris 1997"
    head = f"Summary for eps0 = {eps0:.4g}: "
    exact = bool(verdict and verdict.get("exact", True))
    if verdict and exact and verdict.get("cheapest"):
        best = verdict["cheapest"]
        tied = verdict.get("same_cost_c0_over_U") or []
        head += (f"use c0 = {best['c0_over_U']:.4g} U, the cheapest c0 that met eps0 in the engine "
                 f"({verdict['source']}"
                 + (f"; every feasible c0 from {min(tied):.3g} U to {max(tied):.3g} U costs the same steps, the "
                    "viscous limit binds, and this one compresses least" if len(tied) > 1 else "") + "); ")
    elif verdict and exact:
        head += (f"no c0 of the committed engine scan ({verdict['source']}) met eps0: loosen the tolerance; "
                 f"{rule_name} gives {rule['c0_over_U']:.4g} U; ")
    else:
        head += (f"use c0 = {rule['c0_over_U']:.4g} U ({rule_name}; {other_name}: {other['c0_over_U']:.4g} U, "
                 f"{other['steps_vs_10U']:.3g} x the steps of 10 U) until the engine shows a cheaper one meets it"
                 + (f" (run c0tool tune for this scene; {_nearest(verdict)})" if verdict else "") + "; ")
    if paper["c0"] is None:
        return head + "the paper's criterion asks for no c0 > 0 here."
    tail = f"the paper's c0 = {paper['c0_over_U']:.4g} U would take {paper['steps_vs_10U']:.3g} x the steps of 10 U"
    if paper["c0"] < sol["U"]:
        tail += ", but it is below U (supersonic)" + ("" if verdict else " and not checked by the engine")
    return head + tail + "."


def print_solve(sol: dict, verdict: dict | None, summary: str) -> None:
    con = console()
    line(con, summary)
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
    if verdict is None:
        line(con, "Only the engine tells which of these keeps the compaction within eps0: run c0tool tune for this "
                  "case (no committed calibration in reports/tune matches it).")
    else:
        best = verdict.get("cheapest")
        if not verdict.get("exact", True):
            line(con, f"No committed calibration is this scene; {_nearest(verdict)}.")
        tol = f"{verdict.get('eps_tol', sol['eps0']):.4g}"
        line(con, f"Engine verdict ({verdict['source']}, {verdict['runs']} runs): " + (
            f"cheapest c0 meeting {tol} = {best['c0_over_U']:.4g} U (max eps {best['eps_max']:.4g})" if best
            else f"no run of the scan met {tol}"))
        for name, v in (verdict.get("criteria") or {}).items():
            if isinstance(v, dict) and v.get("feasible") is not None:  # None: tune did not run it
                line(con, f"  {name}: {'meets' if v['feasible'] else 'does not meet'} {tol} in the engine")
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
