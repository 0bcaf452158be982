"""The default report: a summary for the practitioner, Table 1 beside the paper, the period
statistics, the paper's claims checked, the c0 equation, Table 2 and figures.

Data first (:func:`report_data`, pure), then figures and text into a staging folder, then
every file moved into place with os.replace: a failed run never leaves a report half
overwritten, and a folder it made for the report is removed again.

The prose lives once, in ``templates/_prose.j2`` (Markdown-like text: paragraphs, `code`,
**bold**, lists); the Markdown template prints it as it is and the HTML template through
the :func:`prose_html` filter, and both print the tables of :func:`tables` through one
macro each. So the two formats say the same thing (``tests/test_report_prose.py``).
"""

from __future__ import annotations

import html
import json
import math
import os
import re
import shutil
import tempfile
from dataclasses import asdict
from fractions import Fraction
from pathlib import Path

from .. import __version__
from ..core import compare
from ..core.compaction import Compaction, with_mass
from ..core.errors import InputError
from ..core.kernels import builtin_names, get_kernel, user_kernel
from ..core.channel import half_width
from ..core.lattice import interior_layers, period, support_radius
from ..core.solve import PAPER_TABLE2_EPS0, Problem, driving_force, solve, table2_row
from ..core.timestep import TIED, time_step

#: docs/method.md sec. 3, the paper's Table 1 (k = 1, interior layer): eps(0), eps(T/2), mean
PAPER_TABLE_1 = {
    "composite": (-0.000740, 0.059568, 0.029873),
    "monaghan": (-0.004120, 0.001984, -0.001275),
    "morris": (-0.000131, 0.000094, -0.000043),
}
#: the tolerance of the report's summary: the density variation of the 10 U rule (Ma = 0.1)
SUMMARY_EPS0 = 0.01
#: the layer of Table 1 and the period table (an interior layer of N = 20 for every kernel)
TABLE1_LAYER = 5
#: how the number c0 tool computes is set in the engines users run
ENGINE_NAMES = [
    ("PySPH", "`c0`", "the `c0` argument of the scheme or equation of state (e.g. `WCSPHScheme(..., c0=...)`)"),
    ("DualSPHysics", "`SpeedSound`", "the speed of sound of the case (or `CoefSound` times the system speed)"),
    ("SPHinXsys", "`c_f`", "the `c_f` of `WeaklyCompressibleFluid(rho0_f, c_f, mu_f)`"),
]


def _templates_dir() -> Path:
    here = Path(__file__).resolve().parent
    for cand in (here.parent / "templates", here.parents[1] / "templates"):
        if (cand / "report.md.j2").exists():
            return cand
    raise FileNotFoundError("report templates not found (templates/report.md.j2)")


def report_data(layers: int = 20, alpha: float = 0.1, laplacian: str = "seed") -> dict:
    """Every number of the report (pure: no files, no printing)."""
    p, nu, p_source = driving_force(1.0, layers, 1.0, None, None)
    layer = TABLE1_LAYER
    drawn, solvable = builtin_names(available=True), builtin_names(solvable=True)
    table1, period, stats = [], [], {}
    for name in drawn:
        paper = PAPER_TABLE_1.get(name)
        st = Compaction(get_kernel(name), layer, layers, 1.0).stats()
        stats[name] = st
        row = {"kernel": name, "eps_0": st.eps_0, "eps_half": st.eps_half, "eps_mean": st.eps_mean}
        for key, idx in (("0", 0), ("half", 1), ("mean", 2)):
            if paper:
                value = row["eps_" + key]
                row["paper_" + key] = _f6(paper[idx])
                row["diff_" + key] = f"{round((value - paper[idx]) * 1e6):+d}e-6"
            else:
                row["paper_" + key] = "-"
                row["diff_" + key] = "-"
        table1.append(row)
        period.append({"kernel": name, "eps_max": st.eps_max, "t_max": st.t_max, "eps_min": st.eps_min,
                       "t_min": st.t_min, "positive_fraction": st.positive_fraction})
    composite = _composite_section(stats["composite"], layer, layers) if "composite" in stats else None
    claims = _claims(layers, stats)
    solves = []
    for name in solvable:
        s = solve(Problem(get_kernel(name), layers=layers, alpha=alpha, laplacian=laplacian), with_equation=False)
        solves.append({"kernel": name, "eps0": s.eps0, "a": s.a, "b": s.b, "c": s.c, "branch": s.branch,
                       "kappa": s.kappa, "dt_ratio_vs_10U": _steps_ratio(s.kappa, 10.0, nu)})
    table2 = []
    for name in drawn:
        r = table2_row(Problem(get_kernel(name), layers=layers, alpha=alpha, laplacian=laplacian))
        table2.append({"kernel": name, "available": r.available, "eps0": r.eps0, "closed_form": r.closed_form,
                       "kappa": r.kappa, "paper_eps0": PAPER_TABLE2_EPS0.get(name)})
    r1_text, r1_latex = _r1_equation(laplacian)
    return {
        "version": __version__,
        "p": {"layers": layers, "k": 1.0, "alpha": alpha, "p": p, "nu": nu, "p_source": p_source, "Pi": p,
              "laplacian": laplacian, "gamma": 1.0, "B": half_width(layers),
              "laplacian_note": "eq. 14 as printed, no factor 2" if laplacian == "seed" else "factor 2"},
        "summary": _summary(layers, alpha, laplacian, p, nu, stats),
        "engines": [{"engine": e, "name": n, "where": w} for e, n, w in ENGINE_NAMES],
        "table1_layer": layer, "table1": table1, "period": period, "composite": composite,
        "claims": claims, "solves": solves,
        "table2": table2, "r1_text": r1_text, "r1_latex": r1_latex,
        "consistency": (cons := _consistency_rows(layers)), "consistency_summary": _consistency_summary(cons),
        "figures": FIGURES,
        "options": f"layers = {layers}, alpha = {alpha}, laplacian = {laplacian}, U = 1, d = 1",
    }


def _steps_ratio(c0: float | None, c0_ref: float, nu: float, U: float = 1.0, h: float = 1.0) -> float | None:
    """Steps per unit time with c0 over those with c0_ref, by the real rule dt = min(CFL, viscous)."""
    if c0 is None:
        return None
    return time_step(c0_ref, U, h, nu).dt / time_step(c0, U, h, nu).dt


def _summary(layers: int, alpha: float, laplacian: str, p: float, nu: float, stats: dict) -> dict:
    """What c0 to use for the tolerance SUMMARY_EPS0 in the default channel, and what each choice costs.

    Costs are :func:`c0tool.core.compare.criteria`'s, the comparison ``solve`` prints: time steps
    per unit simulated time by the real rule (h = d = 1, U = 1), as a ratio to the 10 U rule,
    with the limit that binds.
    """
    eps0 = SUMMARY_EPS0
    choices = []

    def add(label: str, c: compare.Criterion, note: str):
        choices.append({"rule": label, "c0": c.c0, "dt": c.dt, "limit": c.dt_limit,
                        "steps_vs_10U": c.steps_vs_10U, "note": note})

    def costs(c0_paper):  # the solve command's comparison, for this channel (h = d = U = 1)
        return compare.criteria(c0_paper, U=1.0, eps0=eps0, nu=nu, p=p, B=half_width(layers), h=1.0,
                                T=period(layers))

    rules = costs(None)
    add("10 U rule, c0 = U / sqrt(eps0)", rules["rule_10U"], "Monaghan 1994; 10 U at eps0 = 1 %")
    add("Morris, Fox & Zhu 1997", rules["morris1997"], "sqrt(max(U^2, nu U/B, p B) / eps0)")
    for name in builtin_names(solvable=True):
        K = get_kernel(name)
        floor = stats[name].eps_max
        if floor >= eps0:
            lattice = with_mass(floor, stats[name].eps_0, "lattice")
            add(f"paper's (34), {name}", rules["paper"],
                f"none with the mass of (11): the lattice alone compresses {100 * floor:.2f} % (kinematic), above "
                f"eps0; with the lattice mass (--mass lattice) {100 * lattice:.3g} %")
            continue
        s = solve(Problem(K, layers=layers, alpha=alpha, laplacian=laplacian, eps0=eps0, nu=nu), with_equation=False)
        add(f"paper's (34), {name}", costs(s.c0)["paper"],
            f"branch {s.branch}" + ("; c0 < U (supersonic flow)" if s.c0 < 1 else ""))
    floors = [{"kernel": n, "eps_max": st.eps_max, "meets": st.eps_max < eps0,
               "lattice": with_mass(st.eps_max, st.eps_0, "lattice")} for n, st in stats.items()]
    paper = [c["c0"] for c in choices if c["rule"].startswith("paper") and c["c0"] is not None]
    return {"eps0": eps0, "nu": nu, "h": 1.0, "choices": choices, "floors": floors,
            "paper_below_U": bool(paper) and max(paper) < 1.0}


def verify_rows(verify: dict | None) -> list[dict]:
    """Per kernel of the committed PySPH sweep: max eps / eps0 with the paper's c0 and with
    10 U, and the 10 U run's max eps (the report's summary reads only these)."""
    out = []
    for sw in (verify or {}).get("sweeps", []):
        rows = sw.get("rows", [])
        tool = next((r for r in rows if r.get("c0_over_tool") == 1.0), None)
        ten = next((r for r in rows if r.get("label") == "10 U"), None)
        if tool is None or ten is None:
            continue
        out.append({"kernel": sw["kernel"], "eps0": sw["eps0"], "tool_c0": tool["c0_over_U"],
                    "tool_ratio": tool["eps_max_over_eps0"], "ten_eps_max": ten["eps_max"],
                    "ten_ratio": ten["eps_max_over_eps0"], "kinematic": sw["tool"]["kinematic"]["eps_max"],
                    "N": sw["problem"]["N"], "Re": sw["problem"]["Re"]})
    return out


def engine_summary(verdicts: list[dict], eps0: float) -> dict | None:
    """The engine's verdict in numbers for the summary: how far the paper's c0 missed its own
    eps0, and which kernels stayed within the tolerance eps0 with c0 = 10 U."""
    if not verdicts:
        return None
    blocked = [v for v in verdicts if v["kinematic"] >= eps0]
    free = [v for v in verdicts if v["kinematic"] < eps0]
    return {
        "N": verdicts[0]["N"], "Re": verdicts[0]["Re"],
        "tool_ratio_min": min(v["tool_ratio"] for v in verdicts),
        "tool_ratio_max": max(v["tool_ratio"] for v in verdicts),
        "ten_within": [v["kernel"] for v in free if v["ten_eps_max"] <= eps0],
        "ten_outside": [v["kernel"] for v in free if v["ten_eps_max"] > eps0],
        "ten_eps_max_free": max((v["ten_eps_max"] for v in free), default=None),
        "blocked": [{"kernel": v["kernel"], "kinematic": v["kinematic"], "ten_eps_max": v["ten_eps_max"]}
                    for v in blocked],
    }


def _composite_section(st, layer: int, layers: int) -> dict:
    """The composite kernel's Table 1 row in exact form, and the printed mean judged."""
    from ..core.exact import exact_compaction

    e = exact_compaction(get_kernel("composite"), layer=layer, N=layers)
    printed = _f6(PAPER_TABLE_1["composite"][2])
    exact = _f6(float(e.eps_mean))
    swapped = [i for i, (a, b) in enumerate(zip(exact, printed)) if a != b]
    is_swap = (len(swapped) == 2 and exact[swapped[0]] == printed[swapped[1]]
               and exact[swapped[1]] == printed[swapped[0]])
    return {"exact": e.as_dict(), "mean_exact": exact, "mean_printed": printed, "two_swapped": is_swap,
            "positive_fraction": st.positive_fraction, "eps_half": st.eps_half}


def _f6(x: float) -> str:
    return f"{x:.6f}"


def _claims(layers: int, stats: dict) -> list[dict]:
    out = []
    for name in ("monaghan", "morris"):
        K = get_kernel(name)
        H = support_radius(K.R, 1.0)
        means = {n: Compaction(K, n, layers, 1.0).mean() for n in interior_layers(layers, H)}
        ref = means[max(2, min(means))]
        differ = sorted(n for n, m in means.items() if abs(m - ref) > 1e-12)
        out.append({
            "claim": f"{name}: the mean over T is the same for every interior layer",
            "verdict": "holds except at n = " + ", ".join(map(str, differ)) if differ else "holds",
            "detail": (f"At n = 1 the row l = -2 moves with the particle (u_-1 = u_1), so it is not averaged: "
                       f"mean {means[1]:.6f} there against {ref:.6f}." if 1 in differ else ""),
        })
    for name in ("monaghan", "morris"):
        K = get_kernel(name)
        t = [Compaction(K, n, layers, 1.0).stats().t_max for n in (0, 3, layers // 2)]
        ok = all(abs(x - 0.5) < 1e-9 for x in t)
        out.append({"claim": f"{name}, k = 1: the maximum of eps_rho is at T/2",
                    "verdict": "holds" if ok else "does not hold",
                    "detail": "t_max/T = " + ", ".join(f"{x:.9f}" for x in t) + " for n = 0, 3, N/2."})
    K = get_kernel("morris")
    t = [Compaction(K, n, 40, 1.2).stats().t_max for n in (0, 5, 8)]
    out.append({"claim": "morris, k = 1.2 (h != d): the maximum is at T/2",
                "verdict": "holds" if all(abs(x - 0.5) < 1e-9 for x in t) else "does not hold",
                "detail": "t_max/T = " + ", ".join(f"{x:.6f}" for x in t) + " for n = 0, 5, 8 (N = 40): "
                          "it moves and depends on the layer."})
    if "composite" in stats:
        K = get_kernel("composite")
        ns = [0, TABLE1_LAYER, layers - 1]
        fr = [Compaction(K, n, layers, 1.0).stats().positive_fraction for n in ns]
        out.append({"claim": "composite: pressure is present almost always",
                    "verdict": "holds" if min(fr) > 0.9 else "does not hold",
                    "detail": "fraction of T with P_i > 0: " + ", ".join(f"{f:.4f}" for f in fr)
                              + " for n = " + ", ".join(map(str, ns)) + "."})
        eh = stats["composite"].eps_half
        out.append({"claim": "composite: needs an allowed compaction of at least 6 %",
                    "verdict": "holds, rounded" if 0.055 <= eh < 0.06 else ("holds" if eh >= 0.06 else "does not hold"),
                    "detail": f"its largest compaction eps_rho(T/2) = {eh:.6f} = {100 * eh:.2f} %: with a "
                              "smaller eps0 the lattice alone exceeds the tolerance (the paper rounds it to 6 %)."})
    for name in ("monaghan", "morris"):
        K = get_kernel(name)
        ns = [0, TABLE1_LAYER, layers - int(math.ceil(K.R))]
        iv = [_pressure_intervals(Compaction(K, n, layers, 1.0)) for n in ns]
        shorter = all(a[1] > b[1] for a, b in zip(iv, iv[1:]))
        out.append({"claim": f"{name}: pressure only in separate intervals, shorter as n grows",
                    "verdict": "holds" if shorter and all(f < 0.5 for _, _, f in iv) else "does not hold",
                    "detail": "; ".join(f"n = {n}: {c} interval{'s' if c != 1 else ''} of mean length {m:.4f} T "
                                        f"({f:.4f} of T in all)" for n, (c, m, f) in zip(ns, iv)) + "."})
    return out


def _pressure_intervals(c: Compaction) -> tuple[int, float, float]:
    """(number of intervals of the period with eps_rho > 0, their mean length / T, total fraction),
    from a sampling at four times the rate the period search uses."""
    import numpy as np

    M = 4 * c.samples_needed()
    on = c.eps(np.arange(M) / M) > 0
    count = int(np.count_nonzero(on & ~np.roll(on, 1)))
    fraction = float(on.mean())
    return count, (fraction / count if count else 0.0), fraction


def _r1_equation(laplacian: str) -> tuple[str, str]:
    from ..core.assembly import equation_text, neighbours, symbolic_imbalance

    K = user_kernel("1 - q**2", 1)  # any R = 1 kernel: W' stays symbolic
    nA = neighbours(K, 5, 20, 1.0, Fraction(0))
    nB = neighbours(K, 5, 20, 1.0, Fraction(1, 2))
    expr, sym, _ = symbolic_imbalance(nA, nB, laplacian=laplacian)
    return equation_text(expr, sym["W'"])


#: the report's figures: file name -> caption (each is drawn by _figures from c0tool.report.plots)
FIGURES = {
    "eps_period.png": "eps_rho(t, n) over one period for n = 0 and n = N - R (the paper's Figure 4), every built-in kernel",
    "pressure.png": "pressure pulsation P_i / (rho0 c0^2) by the cut-off EOS (13), every built-in kernel",
    "kappa_eps0.png": "kappa = c0/U against the allowed compaction eps0, with the 10 U rule",
    "kappa_alpha.png": "kappa = c0/U against the artificial viscosity alpha, with the 10 U rule",
}


def figure_makers(layers: int, alpha: float) -> dict:
    """File name -> a function that draws that figure of the report (a matplotlib Figure)."""
    from . import plots

    drawn = [get_kernel(n) for n in builtin_names(available=True)]
    solvable = [get_kernel(n) for n in builtin_names(solvable=True)]
    return {
        "eps_period.png": lambda: plots.eps_grid_figure(drawn, layers),
        "pressure.png": lambda: plots.eps_grid_figure(drawn, layers, pressure=True),
        "kappa_eps0.png": lambda: plots.kappa_eps0_figure(solvable, layers, alpha),
        "kappa_alpha.png": lambda: plots.kappa_alpha_figure(solvable, layers),
    }


def _figures(folder: Path, layers: int, alpha: float, step=None) -> None:
    from . import plots

    for name, make in figure_makers(layers, alpha).items():
        if step:
            step(f"figure {name}")
        plots.save(make(), folder / name)


def _consistency_rows(layers: int) -> list[dict]:
    from dataclasses import asdict

    from ..core.consistency import consistency

    rows = []
    for name in builtin_names(solvable=True):
        for tau, label in ((Fraction(0), "A (t = 0)"), (Fraction(1, 2), "B (t = T/2)")):
            row = asdict(consistency(get_kernel(name), 1.0, tau, layers))
            row["arrangement"] = label
            rows.append(row)
    return rows


def _consistency_summary(rows: list[dict]) -> dict:
    """The extremes of the consistency table, so the report's prose follows its numbers."""
    grads = [(r[key], r["kernel"], r["arrangement"], key[-1]) for r in rows for key in ("grad_x", "grad_y")]
    worst = min(grads, key=lambda g: -abs(g[0] - 1))
    seed = [r["lap_y_seed"] for r in rows]
    return {"lap_seed_min": min(seed), "lap_seed_max": max(seed),
            "grad_min": min(g[0] for g in grads), "grad_max": max(g[0] for g in grads),
            "grad_worst": {"value": worst[0], "kernel": worst[1], "arrangement": worst[2], "direction": worst[3]}}


#: mathtext's font size (points) when the equation is drawn; 1 em of the image is then
#: MATH_FONTSIZE * MATH_DPI / 72 pixels, which sets its CSS height in em of the body text
MATH_FONTSIZE = 10
MATH_DPI = 200


def _math_image(latex: str) -> dict | None:
    """The equation as a PNG data URI drawn by matplotlib's mathtext (offline, no MathJax),
    with its height in em so that the browser scales it to the body text (drawn at twice
    a screen's resolution, it stays sharp); None when mathtext cannot parse it (the HTML
    then shows the plain text only)."""
    import base64
    import io
    import struct

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    buf = io.BytesIO()
    latex = latex.replace("\\frac{", "\\dfrac{")  # display-size fractions: numerators as large as the text
    try:
        mathtext.math_to_image(f"${latex}$", buf, prop=FontProperties(size=MATH_FONTSIZE), dpi=MATH_DPI, format="png")
    except ValueError:
        return None
    data = buf.getvalue()
    width, height = struct.unpack(">II", data[16:24])  # the PNG IHDR chunk
    em = MATH_FONTSIZE * MATH_DPI / 72
    return {"src": "data:image/png;base64," + base64.b64encode(data).decode("ascii"),
            "height_em": round(height / em, 3), "width_em": round(width / em, 3)}


def _data_uri(path: Path) -> str:
    import base64

    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _fmt(x, spec: str, none: str = "-") -> str:
    return none if x is None else format(x, spec)


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.3g} %"


def _factor(x) -> str:
    return "-" if x is None else f"{x:.2f} x"


def _left(plan: list[dict]) -> dict:
    """The scenes of the plan left to run: how many, the expected wall time of those at an N
    the study has timed (``hours``, summed from each scene's ``expected_s`` less its ``spent_s``;
    ``bases``, how each was estimated, and the fit's ``fit_error``), and the N of the others (no
    tune at that N is committed, so no time is expected for them)."""
    left = [p for p in plan if not p["done"]]
    # an unfinished scene's sessions are part of its expected time: what is left is the rest (or none)
    timed = [max(0.0, p["expected_s"] - (p.get("spent_s") or 0.0)) for p in left if p["expected_s"] is not None]
    untimed = [p for p in left if p["expected_s"] is None]
    return {"scenes": len(left), "timed": len(timed), "hours": sum(timed) / 3600,
            "estimated": len([t for t in timed if t > 0]),  # those with some expected time left
            "spent": len([p for p in left if p.get("spent_s")]),
            # an unfinished scene that already took longer than expected (its sessions may have shared
            # the machine): counted as nothing left, which is no estimate of its rest
            "overrun": len([p for p in left if p.get("spent_s") and p["expected_s"] is not None
                            and p["spent_s"] >= p["expected_s"]]),
            "bases": sorted({p["expected_basis"] for p in left if p["expected_s"] is not None}),
            "fit_error": next((p["fit_error"] for p in left if p.get("fit_error")), None),
            "untimed": len(untimed), "untimed_N": sorted({p["N"] for p in untimed})}


def engine_table_rows(rows: list[dict], eps0: float) -> dict:
    """The engine's c0 table at the report's tolerance: per scene its regime, the cheapest
    feasible c0 (its cost against 10 U, its velocity error, and the runs above it that failed),
    the cheapest that also meets each velocity tolerance, and the smallest feasible c0."""
    from ..study.table import runs_at

    def cell(r, u):
        return next((c for c in r["cells"] if abs(c["eps_tol"] - eps0) < 1e-12 and c["u_err_tol"] == u), None)

    def cheapest(c, with_cost=True):
        if c is None:
            return "-"
        if not c["feasible_seeds"]:
            return "none" + (f" ({c['alone_c0_over_U']:.3g} U met it alone between failures)"
                             if c.get("alone_c0_over_U") else "")
        txt = f"{c['cheapest_c0_over_U']:.3g} U"
        if c["cheapest_range"]:
            every = c.get("every_seed_c0_over_U")
            txt += (f" (seeds {c['cheapest_range'][0]:.3g}-{c['cheapest_range'][1]:.3g}; "
                    + (f"{every:.3g} U met it in every seed)" if every else "no c0 met it in every seed)"))
        if c["feasible_seeds"] < c["seeds"]:
            txt += f" ({c['feasible_seeds']} of {c['seeds']} seeds)"
        if with_cost:
            txt += f": {c['cost_vs_10U']:.3g} x 10 U's steps, u error {_pct(c['u_err_at'])}"
            if c.get("failed_above"):  # a larger c0 is not safe: two bands, or scatter at the top
                txt += f"; {runs_at(c['failed_above'], ' U')} above it failed"
        if c.get("alone_c0_over_U"):  # a cheaper run met it alone between failures: not the answer
            txt += f" (not {c['alone_c0_over_U']:.3g} U, which met it alone between failures)"
        return txt

    us = sorted({c["u_err_tol"] for r in rows for c in r["cells"] if c["u_err_tol"] is not None})
    header = (["scene", "regime (c0x)", "Re_h", f"cheapest at {eps0 * 100:g} %"]
              + [f"and u error <= {u * 100:g} %" for u in us] + ["smallest feasible", "seeds"])
    body = []
    for r in rows:
        base = cell(r, None)
        smallest = "-" if not base or base["smallest_c0_over_U"] is None else (
            f"{base['smallest_c0_over_U']:.3g} U" + ("" if r["searched_below"] else " (not searched below)")
            + ("" if not base.get("failed_between") else f" ({runs_at(base['failed_between'], ' U')} failed)"))
        body.append([r["label"], r["regime"] + (f" ({r['c0x']:.3g} U)" if r["c0x"] else ""), f"{r['Re_h']:.3g}",
                     cheapest(base)] + [cheapest(cell(r, u), with_cost=False) for u in us]
                    + [smallest, str(r["cells"][0]["seeds"])])
    return {"header": header, "rows": body}


def _answer(rows: list, verdicts: list, studies: list) -> list[dict]:
    """The summary's answer: every committed scene of the reference N and Re (ideal or varied), one
    entry per engine-table row, so that the seeds of a disordered start are one answer, never one
    seed's: ``label``, ``seeds``; for one seed its ``cheapest`` and ``ten`` (the 10 U rule's verdict);
    for several, ``every_seed`` (the cheapest c0 every seed ran and met, or None) with ``u_err`` (the
    largest over the seeds there), ``median`` and ``range`` of the seeds' own cheapest,
    ``feasible_seeds``, and ``ten_met`` (seeds where the 10 U rule met it)."""
    from ..study.table import every_seed

    out = []
    for r in rows:
        if (r.N, r.re, r.alpha) != tuple(SPEED_FIGURE_SCENE.values()):
            continue
        mine = [v for v in verdicts if v.source in r.sources]
        if not mine:  # no verdict at the report's tolerance
            continue
        cell = next(c for c in r.cells if c.eps_tol == SPEED_EPS0 and c.u_err_tol is None)
        if len(mine) == 1:
            v = mine[0]
            out.append({"label": r.label, "seeds": 1, "cheapest": v.cheapest, "ten": asdict(v.criteria["rule_10U"]),
                        "failed_above": list(cell.failed_above) if cell.failed_above else None})
            continue
        seeds = [st for st in studies if st.source in r.sources]
        both = every_seed(seeds, SPEED_EPS0)
        out.append({"label": r.label, "seeds": len(mine), "feasible_seeds": cell.feasible_seeds,
                    "every_seed": both[0] if both else None,
                    "u_err": max(x.u_err_l2 for x in both[1]) if both else None,
                    "median": cell.cheapest_c0_over_U if cell.feasible_seeds else None,
                    "range": list(cell.cheapest_range) if cell.cheapest_range else None,
                    "ten_met": sum(bool(v.criteria["rule_10U"].feasible) for v in mine)})
    # each kernel's lattice start at h = d first, then its variants (scheme, mass, disordered starts
    # by amplitude), then the same at a larger h/d
    order = {r.label: (r.kernel, r.k, r.jitter, r.scheme != "summation", r.mass != "rho0") for r in rows}
    return sorted(out, key=lambda x: order[x["label"]])


def _speed_tables(sp: dict | None) -> dict:
    """The speed section's tables: the engine's c0 table, the scenes at the report's
    tolerance, each tolerance, the rule checks and the plan."""
    out = {}
    if sp and sp.get("engine_table"):
        out["engine_table"] = engine_table_rows(sp["engine_table"], sp["eps0"])
    if sp and sp["verdicts"]:
        def crit(v, name):
            c = v["criteria"][name]
            if c["c0_over_U"] is None:
                return "none"
            if c.get("unstable"):  # its numbers are those of particles flying apart, not a compaction
                return f"{c['c0_over_U']:.3g} U: unstable (the run blew up), fails"
            # a density above 2 rho0 is no compaction to tune: the fluid collapsed at that c0
            collapsed = f" (rho = {1 + c['eps_max']:.2g} rho0: collapsed)" if (c.get("eps_max") or 0) > 1 else ""
            return (f"{c['c0_over_U']:.3g} U: {'>= ' if c.get('stopped_early') else ''}{_pct(c['eps_max'])}{collapsed}, "
                    f"u {_pct(c['u_err_l2'])}{' (part of the window)' if c.get('stopped_early') else ''}, "
                    f"{'meets' if c['feasible'] else 'fails'}" + (f", {c['steps_vs_cheapest']:.3g} x" if c["steps_vs_cheapest"] else ""))

        out["speed"] = {"header": ["scene", "runs", "cheapest feasible c0 (dt limit)",
                                   "max eps (vs rho0; vs rest lattice), u error there",
                                   "smallest feasible c0", "paper's c0 (34)", "10 U rule", "Morris 1997"],
                        "rows": [[v["label"], str(v["runs"]),
                                  "none" if not v["cheapest"] else f"{v['cheapest']['c0_over_U']:.3g} U ({v['cheapest_limit']})",
                                  "-" if not v["cheapest"] else (f"{_pct(v['cheapest']['eps_max'])} "
                                                                 f"({_pct(v['cheapest_eps_rest'])}), "
                                                                 f"{_pct(v['cheapest']['u_err_l2'])}"),
                                  _fmt(v["smallest_feasible"], ".3g") + (" U" if v["smallest_feasible"] else "")
                                  + (" (bottom of the scan)" if v["smallest_at_scan_bottom"] else ""),
                                  crit(v, "paper"), crit(v, "rule_10U"), crit(v, "morris1997")] for v in sp["verdicts"]]}
        labels = [v["label"] for v in sp["verdicts"]]
        at = {tol: {v["label"]: v for v in vs} for tol, vs in sp["by_tolerance"].items()}

        def tol_cell(v):
            if v is None:
                return "-"
            if not v["cheapest"]:
                return "none feasible"
            low = "" if v["smallest_at_scan_bottom"] else f"; smallest feasible {v['smallest_feasible']:.3g} U"
            return f"{v['cheapest']['c0_over_U']:.3g} U, u error {_pct(v['cheapest']['u_err_l2'])}{low}"

        out["speed_tols"] = {"header": ["scene"] + [f"cheapest c0 at {float(t) * 100:g} %" for t in at],
                             "rows": [[lab] + [tol_cell(c.get(lab)) for c in at.values()] for lab in labels]}
        out["rules"] = {"header": ["rule", "fitted on N = 16", "worst error, training", "worst error, the other scenes"],
                        "rows": [[r["formula"], _fmt(r["factor"], ".3g"), _factor(r["train_error"]),
                                  _factor(r["test_error"])] for r in sp["rules"]]}
    if sp:
        out["plan"] = {"header": ["done", "command"],
                       # an unfinished scene's runs are committed for the resume: "in part", not "not yet"
                       "rows": [["yes" if p["done"] else "in part (its runs so far committed)" if p.get("spent_s")
                                 else "not yet", f"`{p['command']}`"] for p in sp["plan"]]}
    return out


def tables(data: dict) -> dict:
    """The report's tables as header + rows of text, the one form both templates print."""
    t1 = {"header": ["kernel", "eps(0)", "paper", "diff", "eps(T/2)", "paper", "diff", "mean over T", "paper",
                     "diff"],
          "rows": [[r["kernel"], _f6(r["eps_0"]), r["paper_0"], r["diff_0"], _f6(r["eps_half"]), r["paper_half"],
                    r["diff_half"], _f6(r["eps_mean"]), r["paper_mean"], r["diff_mean"]] for r in data["table1"]]}
    period = {"header": ["kernel", "eps max", "at t/T", "eps min", "at t/T", "fraction of T with P_i > 0 (13)"],
              "rows": [[r["kernel"], _f6(r["eps_max"]), f"{r['t_max']:.9f}", _f6(r["eps_min"]), f"{r['t_min']:.6f}",
                        f"{r['positive_fraction']:.4f}"] for r in data["period"]]}
    s = data["summary"]
    summary = {"header": ["choice", "c0 / U", "dt / (h/U)", "binding limit", "steps vs 10 U", "note"],
               "rows": [[c["rule"], _fmt(c["c0"], ".4g"), _fmt(c["dt"], ".4g"), c["limit"] or "-",
                         _fmt(c["steps_vs_10U"], ".3g"), c["note"]] for c in s["choices"]]}
    engines = {"header": ["engine", "parameter", "where"],
               "rows": [[e["engine"], e["name"], e["where"]] for e in data["engines"]]}
    solves = {"header": ["kernel", "eps0", "a", "b", "c", "branch", "c0 / U", "steps vs 10 U rule"],
              "rows": [[r["kernel"], f"{r['eps0']:.6g}", f"{r['a']:.6e}", f"{r['b']:.6e}", f"{r['c']:.6e}",
                        r["branch"], f"{r['kappa']:.6g}", _fmt(r["dt_ratio_vs_10U"], ".3g") + " x"]
                       for r in data["solves"]]}
    t2 = {"header": ["kernel", "eps0", "paper eps0", "kappa", "value"],
          "rows": [[r["kernel"], _fmt(r["eps0"], ".5f"), _fmt(r["paper_eps0"], ".5f"),
                    r["closed_form"],
                    _fmt(r["kappa"], ".6g")] for r in data["table2"]]}
    cons = {"header": ["kernel", "arrangement", "neighbours", "V sum W", "grad f = x", "grad f = y", "lap y^2, seed",
                       "lap y^2, morris", "lap x^2, morris"],
            "rows": [[c["kernel"], c["arrangement"], str(c["neighbours"])] +
                     [_f6(c[k]) for k in ("zeroth", "grad_x", "grad_y", "lap_y_seed", "lap_y_morris", "lap_x_morris")]
                     for c in data["consistency"]]}
    out = {"table1": t1, "period": period, "summary": summary, "engines": engines, "solves": solves, "table2": t2,
           "consistency": cons}
    if data.get("composite"):
        ex = data["composite"]["exact"]
        out["exact"] = {"header": ["quantity", "exact", "value"],
                        "rows": [[k, ex[k]["exact"], f"{ex[k]['value']:.9f}"]
                                 for k in ("eps_0", "eps_half", "eps_mean")]}
    out.update(_speed_tables(data.get("speed")))
    verdicts = data.get("engine_verdicts") or []
    if verdicts:
        out["verdicts"] = {"header": ["kernel", "eps0", "paper's c0 / U", "max eps / eps0 there", "max eps at 10 U",
                                      "kinematic compaction"],
                           "rows": [[v["kernel"], f"{v['eps0']:.3g}", f"{v['tool_c0']:.4g}", f"{v['tool_ratio']:.3g}",
                                     f"{v['ten_eps_max']:.3g}", f"{v['kinematic']:.3g}"] for v in verdicts]}
    return out


_BOLD = re.compile(r"\*\*(.+?)\*\*")


def inline_html(text: str) -> str:
    """One line of prose as HTML: `code` and **bold** marked up, everything else escaped."""
    out = []
    for part in re.split(r"(`[^`]+`)", text):  # code spans verbatim: a ** inside `x**2` is not bold
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            out.append(f"<code>{html.escape(part[1:-1], quote=False)}</code>")
        else:
            out.append(_BOLD.sub(r"<b>\1</b>", html.escape(part, quote=False)))
    return "".join(out)


def prose_html(text: str) -> str:
    """The report's prose (paragraphs split by blank lines, `code`, **bold**, "- " lists) as
    HTML; everything else is escaped, so the text reads the same in both formats."""
    blocks = []
    for block in re.split(r"\n\s*\n", text.strip()):
        lines = [line.strip() for line in block.strip().splitlines()]
        if not lines:
            continue

        if all(line.startswith("- ") for line in lines[:1]) and lines[0].startswith("- "):
            items, current = [], []
            for line in lines:
                if line.startswith("- ") and current:
                    items.append(" ".join(current))
                    current = []
                current.append(line[2:] if line.startswith("- ") else line)
            items.append(" ".join(current))
            blocks.append("<ul>\n" + "\n".join(f"<li>{inline_html(i)}</li>" for i in items) + "\n</ul>")
        else:
            blocks.append(f"<p>{inline_html(' '.join(lines))}</p>")
    return "\n".join(blocks)


#: the tolerance the "Speed against error" section leads with (the 10 U rule's 1 %)
SPEED_EPS0 = 0.01
#: a rise of the running max eps in the last period of the window above this is reported as growth
GROWTH_SHOWN = 1e-4
#: the scenes whose tune figure the report shows: the ideal-lattice reference scene per kernel
SPEED_FIGURE_SCENE = {"layers": 16, "re": 10.0, "alpha": 0.1}


#: the velocity tolerances of the engine's c0 table (the committed plan's)
ENGINE_TABLE_U_ERR = (0.01, 0.02, 0.05)
#: the engine's c0 table as one figure
ENGINE_TABLE_FIGURE = ("engine_table.png", "the engine's c0 table: the cheapest feasible c0 against Re_h = U h/nu, "
                       "per kernel and tolerance (ideal scenes, alpha = 0.1), with the end of the viscous plateau c0x "
                       "and the regime boundary Re_h = 2; ringed, a cheapest c0 with failed runs above it (a band)")


def _speed_figure_name(v) -> str:
    return f"speed_{v.kernel}_N{v.layers}_re{v.re:g}.png"


def speed_section(tune_dir: Path) -> dict:
    """The committed ``c0tool tune`` study for the report's first section (pure reading).

    ``verdicts``: each finished scene at 1 % (and ``by_tolerance`` at every committed
    tolerance), the facts the prose states (computed here, not typed in), the rule checks
    and the plan with what is done. ``figures``: file name -> (caption, tune summary) for
    the ideal reference scenes (N = 16, Re = 10).
    """
    # longer than 60 lines and read better whole: every fact the speed prose states, computed in one place so that no template computes
    from ..study.calibration import load_studies, unfinished_scans
    from ..study.speed import STUDY_TOLERANCES, plan_status, rule_checks, scene_verdicts

    studies = load_studies(tune_dir)
    plan = plan_status(studies, unfinished=unfinished_scans(tune_dir))
    by_tol = {tol: scene_verdicts(studies, tol) for tol in STUDY_TOLERANCES}
    main = by_tol.get(SPEED_EPS0, [])
    ideal = [v for v in main if v.ideal]
    paper = [v for v in ideal if v.criteria["paper"].c0_over_U is not None]
    paper_ok = [v.label for v in paper if v.criteria["paper"].feasible]
    short = [v.smallest_feasible / v.criteria["paper"].c0_over_U for v in paper
             if v.smallest_feasible and not v.smallest_at_scan_bottom]
    ten = [v for v in ideal if v.criteria["rule_10U"].c0_over_U is not None]
    ten_ok = [v for v in ten if v.criteria["rule_10U"].feasible]
    cost_10 = [v.criteria["rule_10U"].steps_vs_cheapest for v in ten_ok if v.criteria["rule_10U"].steps_vs_cheapest]
    none_feasible = [v.label for v in main if v.cheapest is None]
    viscous = [v.label for v in main if v.cheapest_limit in ("viscous", TIED)]
    # the compaction of the cut-off EOS can keep rising with time (docs/engine-convergence.md):
    # which cheapest runs still rose by more than 0.01 % of rho0 in their last period
    growing = [{"label": v.label, "growth": v.cheapest_growth} for v in main
               if v.cheapest_growth is not None and v.cheapest_growth > GROWTH_SHOWN]
    # each variant beside the ideal-lattice scene it varies (same kernel, N, Re and h/d; alpha = 0.1):
    # h/d too, or a k = 1.3 scene, whose name sorts first, stood in for the k = 1 one
    variants = []
    for v in main:
        if v.ideal and v.alpha == 0.1:
            continue
        base = next((b for b in ideal if (b.kernel, b.layers, b.re, b.alpha) == (v.kernel, v.layers, v.re, 0.1)
                     and math.isclose(b.k, v.k)), None)
        if base is not None:
            variants.append({"label": v.label, "base": base.label, "smallest": v.smallest_feasible, "mass": v.mass,
                             "kernel": v.kernel, "layers": v.layers, "re": v.re,
                             "base_smallest": base.smallest_feasible, "cheapest": v.cheapest,
                             "base_cheapest": base.cheapest,
                             "ten": asdict(v.criteria["rule_10U"]), "base_ten": asdict(base.criteria["rule_10U"])})
    figures = {}
    for v in ideal:
        if (v.layers, v.re, v.alpha) == tuple(SPEED_FIGURE_SCENE.values()):
            summary = next(st.summary for st in studies if st.source == v.source)
            figures[_speed_figure_name(v)] = (f"speed against error in the engine: {v.label} (c0tool tune; the "
                                              f"verdict drawn at {SPEED_EPS0 * 100:g} %)", summary)
    from dataclasses import asdict as _asdict

    from ..study.lessons import regime_lessons
    from ..study.table import engine_table

    rows = engine_table(studies, STUDY_TOLERANCES, (None, *ENGINE_TABLE_U_ERR))
    answer = _answer(rows, main, studies)
    paper_at = {Path(v.source).stem: v.criteria["paper"].c0_over_U for v in main}
    return {
        "engine_table": [{"label": r.label, **_asdict(r)} for r in rows], "engine_rows": rows,
        "lessons": regime_lessons(rows, SPEED_EPS0, ENGINE_TABLE_U_ERR[0], paper_at, studies),
        "eps0": SPEED_EPS0, "tolerances": list(STUDY_TOLERANCES),
        "verdicts": [v.as_dict() for v in main],
        "by_tolerance": {f"{tol:g}": [v.as_dict() for v in vs] for tol, vs in by_tol.items()},
        "facts": {"scenes": len(main), "ideal": len(ideal), "paper_ok": paper_ok, "paper_scenes": len(paper),
                  "paper_short_min": min(short, default=None), "paper_short_max": max(short, default=None),
                  "ten_ok": len(ten_ok), "ten_scenes": len(ten),
                  "ten_cost_min": min(cost_10, default=None), "ten_cost_max": max(cost_10, default=None),
                  "none_feasible": none_feasible, "viscous": viscous, "growing": growing,
                  "variants": variants, "answer": answer, "answer_scene": dict(SPEED_FIGURE_SCENE)},
        "rules": [r.as_dict() for r in rule_checks(main)],
        "plan": plan, "done": sum(p["done"] for p in plan), "left": _left(plan),
        "figures": figures,
        "model": _model_section(tune_dir, studies),
        "holdout": _holdout_section(tune_dir),
    }


def _holdout_section(tune_dir: Path) -> dict | None:
    """solve's answers for committed scenes held out of the study one at a time
    (:func:`c0tool.study.holdout.committed`): per basis the answers and their verdicts, the
    scenes held out, whether the record was measured on the study as it is now, and ``beside``:
    where the rule answered beside a nearest case's c0, how each fared on the same questions."""
    from ..study.holdout import committed

    doc = committed(tune_dir)
    if doc is None:
        return None
    bb = (doc["by_basis"].get("rule") or {}).get("beside_borrowed")
    beside = None if not bb else {
        "answers": bb["answers"], "farthest": bb["farthest"], "cost_ratio": bb["cost_ratio"],
        # each as a basis's verdict counts, for the template's one way of saying them
        "borrowed": {**bb["borrowed"], "answers": bb["answers"]}, "rule": {**bb["rule"], "answers": bb["answers"]}}
    return {"by_basis": doc["by_basis"], "current": doc["current"], "file": Path(doc["file"]).name, "beside": beside,
            "scenes": len({r["file"] for r in doc["rows"]}), "answers": len(doc["rows"]),
            "u_err": sorted({r["u_err_tol"] for r in doc["rows"] if r.get("u_err_tol") is not None})}


def _model_section(tune_dir: Path, studies) -> dict | None:
    """The model between scenes as the report states it: its fit and leave-one-scene-out
    error (:func:`c0tool.study.model.model_summary`) and, where the study keeps one
    (``model_check.json`` beside its folder), the predictions frozen before their scenes
    ran against what those scenes measured (:func:`c0tool.study.model.out_of_sample`)."""
    import json

    from ..study.model import bands_below, model_summary, out_of_sample

    summary = model_summary(tune_dir)
    if summary is None:
        return None
    frozen = Path(tune_dir).parent / "model_check.json"
    checks = out_of_sample(json.loads(frozen.read_text(encoding="utf-8")), studies) if frozen.is_file() else []
    return {**summary, "check_file": frozen.name if checks else None, "checks": len(checks),
            "check_rounds": len({c["round"] for c in checks}),
            "check_within": sum(c["within_stated_error"] is True for c in checks),
            "check_outside": sum(c["within_stated_error"] is False for c in checks),
            "check_use_met": sum(c["c0_to_use_met"] is True for c in checks),
            "check_use_failed": sum(c["c0_to_use_met"] is False for c in checks),
            "check_prediction_met": sum(c["prediction_met"] is True for c in checks),
            "check_within_at_c0x": sum(c["within_stated_error"] is True and c["both_at_c0x"] is True for c in checks),
            "check_misses": _misses(checks), "bands_below": bands_below(studies),
            "check_refused": sum(not c["applies"] for c in checks),
            "check_pending": sum(c["applies"] and c["measured"] is None for c in checks),
            "check_c0_up": _spread([c["c0_up_factor"] for c in checks if c["applies"] and c["c0_up_factor"]])}


def _misses(checks: list[dict]) -> list[dict]:
    """The frozen predictions a measured scene contradicted, one entry per scene: its
    tolerances, the c0/U predicted and measured (as compared, through the time-step rule),
    the factor between them and the error the model stated."""
    out: dict[tuple, dict] = {}
    for c in checks:
        if c["within_stated_error"] is not False:
            continue
        key = (c["round"], c["kernel"], c["N"], c["re"])
        m = out.setdefault(key, {"round": c["round"], "kernel": c["kernel"], "N": c["N"], "re": c["re"],
                                 "stated": c["model_error"], "rows": []})
        m["rows"].append({"eps": c["eps"], "predicted": c["c0_over_U"], "measured": c["compared"],
                          "factor": c["factor"]})
    return list(out.values())


def _spread(values: list) -> dict | None:
    """How many, their median and worst (None when there are none)."""
    import statistics

    return {"n": len(values), "median": statistics.median(values), "worst": max(values)} if values else None


#: progress steps of write_report (for a progress bar): the numbers, each figure, rendering
REPORT_STEPS = 1 + len(FIGURES) + 1


def default_tune_dir(out_dir: Path) -> Path:
    """The tune results the report reads when no --tune-dir is given: ``$C0TOOL_TUNE_DIR``,
    else ``out_dir/tune`` if it is a folder, else the committed study that ships with the
    tool (:data:`c0tool.study.calibration.TUNE_DIR`), so that a wheel's report has it too."""
    from ..study.calibration import TUNE_DIR, TUNE_DIR_ENV

    if os.environ.get(TUNE_DIR_ENV):
        return Path(os.environ[TUNE_DIR_ENV])
    return out_dir / "tune" if (out_dir / "tune").is_dir() else TUNE_DIR


def verify_section(path: Path) -> dict | None:
    """The results of ``c0tool verify --sweep`` (format ``c0tool-verify/2``) for the report:
    each sweep with its table (``rows``) and verdict derived from its runs, without the
    per-run checks and diagnostics. None when the file is absent; InputError naming the
    file when it is not a results file. Reading them needs no PySPH."""
    from ..engine.results import load_results, paper_run_outcome, table_rows

    doc = load_results(path)
    if doc is None:
        return None
    sweeps = []
    for sw in doc["sweeps"]:
        verdict, within = paper_run_outcome(sw)
        sweeps.append({**{k: v for k, v in sw.items() if k != "runs"}, "rows": table_rows(sw),
                       "verdict": verdict, "within_eps0": within})
    return {"format": doc["format"], "command": doc["command"], "created_utc": doc["created_utc"],
            "pysph_version": (doc.get("versions") or {}).get("pysph"), "sweeps": sweeps,
            "source": str(path), "doc": doc}


def write_report(out_dir: str | Path, formats: tuple[str, ...] = ("md", "html"), layers: int = 20,
                 alpha: float = 0.1, step=None, verify_results: Path | None = None,
                 tune_dir: Path | None = None) -> list[Path]:
    """Compute, render and atomically write the report into out_dir; returns the files.

    ``verify_results`` is the results file of ``c0tool verify --sweep`` (default
    out_dir/verify/verify.json); when it exists the report shows the PySPH check.
    ``tune_dir`` holds the ``c0tool tune`` study (default :func:`default_tune_dir`): its
    finished scenes make the section "Speed against error".
    ``step(description)`` is called before each of the REPORT_STEPS stages. Everything is
    written into a staging folder inside out_dir first and moved into place with
    os.replace only when all of it has been made, so a failed run leaves the previous
    report as it was, and removes the folders it made (out_dir included).
    An empty ``out_dir`` is refused (:class:`c0tool.core.errors.InputError`): it would write
    into the current folder.
    """
    # a str is checked before Path(), which turns "" into "." (the current folder)
    if out_dir is None or not str(out_dir).strip():
        raise InputError("-o: the report folder is empty; give a folder, e.g. -o reports")
    out_dir = Path(out_dir)
    # read first: a corrupt results file fails before any folder is made or number computed
    verify_path = Path(verify_results) if verify_results is not None else out_dir / "verify" / "verify.json"
    try:
        verify = verify_section(verify_path)
    except ValueError as exc:
        raise InputError(f"--verify-results: {exc}") from None
    made = [d for d in (out_dir, *out_dir.parents) if not d.exists()]  # deepest first
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        if not os.access(out_dir, os.W_OK):
            raise PermissionError(f"cannot write to {out_dir}")
        speed = speed_section(Path(tune_dir) if tune_dir is not None else default_tune_dir(out_dir))
        return _write(out_dir, formats, layers, alpha, step, verify, speed)
    except BaseException:
        for d in made:  # leave no folder behind that this call made and that stayed empty
            try:
                d.rmdir()
            except OSError:
                break
        raise


def _write(out_dir: Path, formats, layers: int, alpha: float, step, verify, speed=None) -> list[Path]:
    # longer than 60 lines and read better whole: the staging folder's life: write everything, then move it in at once; split, the cleanup would spread
    import jinja2

    if step:
        step("tables, claims and equations")
    data = report_data(layers=layers, alpha=alpha)
    verify_doc = verify.pop("doc") if verify is not None else None  # the figure's input, not the report's
    data["verify"] = verify
    speed_figures = speed.pop("figures") if speed else {}  # name -> (caption, the tune summary drawn)
    engine_rows = speed.pop("engine_rows", None) if speed else None  # the table's objects, for its figure
    if speed:
        speed["figures"] = list(speed_figures)
    data["speed"] = speed
    data["engine_verdicts"] = verify_rows(verify)
    data["engine_summary"] = engine_summary(data["engine_verdicts"], SUMMARY_EPS0)
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(_templates_dir())), autoescape=False,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    env.filters["prose_html"] = prose_html
    env.filters["inline_html"] = inline_html
    staging = Path(tempfile.mkdtemp(prefix=".c0tool-report-", dir=out_dir))
    try:
        (staging / "figures").mkdir()
        _figures(staging / "figures", layers, alpha, step)
        figures = dict(FIGURES)
        if data["verify"] is not None:
            from .plots import save, verify_sweep_figure

            save(verify_sweep_figure(verify_doc), staging / "figures" / "verify_sweep.png")
            figures["verify_sweep.png"] = "PySPH: compaction and velocity error against cost"
        if engine_rows:
            from .plots import engine_table_figure, save

            save(engine_table_figure(engine_rows, speed["tolerances"]), staging / "figures" / ENGINE_TABLE_FIGURE[0])
            figures[ENGINE_TABLE_FIGURE[0]] = ENGINE_TABLE_FIGURE[1]
            speed["engine_figure"] = ENGINE_TABLE_FIGURE[0]
        if speed_figures:
            from .plots import save, tune_figure

            for name, (caption, summary) in speed_figures.items():
                save(tune_figure(summary, SPEED_EPS0), staging / "figures" / name)  # the text's tolerance
                figures[name] = caption
        data["figures"] = figures  # every caption, the engine's figures included
        if step:
            step("rendering")
        names = []
        tabs = tables(data)
        for fmt in formats:
            if fmt == "html":  # self-contained: figures and the equation inline, works offline
                src = {name: _data_uri(staging / "figures" / name) for name in figures}
                extra = {"src": src, "r1_image": _math_image(data["r1_latex"] + " = 0")}
            else:
                extra = {"src": {name: f"figures/{name}" for name in figures}}
            extra["verify_plot"] = extra["src"].get("verify_sweep.png", "")
            text = env.get_template(f"report.{fmt}.j2").render(**data, **extra, tables=tabs, fmt=fmt)
            (staging / f"report.{fmt}").write_text(text, encoding="utf-8")
            names.append(f"report.{fmt}")
        (staging / "report.json").write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
        names.append("report.json")
        names += [f"figures/{f.name}" for f in sorted((staging / "figures").iterdir())]
        (out_dir / "figures").mkdir(exist_ok=True)
        written = []
        for name in names:
            os.replace(staging / name, out_dir / name)
            written.append(out_dir / name)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)
