"""A committed scan as a scene sees it: the pieces every part of the recommendation reads.

The results file of a committed ``c0tool tune`` (:func:`study_of`), the steps per unit time a
c0 costs in the scene asking (:func:`steps_here`, the real rule), its runs that met a tolerance
(:func:`runs_at`, :func:`met_both`) or failed above a c0 (:func:`larger_failed`), the tune
command that measures the scene, and the words and numbers they are said in. Pure, apart from
reading the committed studies through :mod:`c0tool.study.calibration`.
"""

from __future__ import annotations

from ..core.channel import viscosity
from ..core.timestep import binding, time_step, viscous_crossover
from .calibration import Study, load_studies, scene_c0x

__all__ = ["MASS_WORDS", "pct", "span", "tune_command", "steps_here", "case_c0x", "study_of", "runs_at",
           "larger_failed", "met_both", "unjudged_cheaper", "unjudged_words", "costs_least", "nearest_case_words"]


#: each particle mass in words
MASS_WORDS = {"rho0": "the mass of (11)", "lattice": "the lattice mass (--mass lattice)"}


def pct(x: float) -> str:
    """A fraction as a percentage to 3 significant digits: ``pct(0.0965) == "9.65 %"``."""
    return f"{100 * x:.3g} %"


def tune_command(sol: dict, eps0: float) -> str | None:
    """The ``c0tool tune`` command that measures this scene, or None when the engine cannot run it.

    The engine runs the built-in kernels it maps (monaghan, morris, wendland-c2) with the
    linear EOS, in units U = d = 1, so the scene is given by its Reynolds number.
    """
    from ..engine.kernelmap import KERNELS, runs_eos

    if (sol["kernel"] not in KERNELS or not runs_eos(sol.get("scheme", "summation"), sol.get("gamma", 1.0))
            or sol.get("re") is None):
        return None
    args = ["c0tool tune", f"--kernel {sol['kernel']}", f"--layers {sol['layers']}", f"--re {sol['re']:.6g}",
            f"--eps {eps0:g}"]
    if sol["alpha"] != 0.1:
        args.append(f"--alpha {sol['alpha']:g}")
    if sol["k"] != 1.0:
        args.append(f"--k {sol['k']:g}")
    if sol.get("mass", "rho0") != "rho0":
        args.append(f"--mass {sol['mass']}")
    if sol.get("scheme", "summation") != "summation":
        args.append(f"--scheme {sol['scheme']}")
    if sol.get("jitter"):  # one seed per command: the committed study runs seeds 1, 2 and 3
        args.append(f"--jitter {sol['jitter']:g} --seed 1")
    return " ".join(args)


def steps_here(sol: dict, c0: float) -> tuple[float, str]:
    """Steps per unit time at c0 over those at c0 = 10 U (the real rule), and the limit at c0."""
    from ..core.criteria import RULE_OF_THUMB_EPS, rule_10U

    U, h, nu = sol["U"], sol["k"] * sol["d"], sol["nu"]
    at = time_step(c0, U, h, nu)
    limit = binding(at.dt_cfl, at.dt_visc, at.limit)  # the tie at c0x named as such
    return time_step(rule_10U(U, RULE_OF_THUMB_EPS), U, h, nu).dt / at.dt, limit


def case_c0x(case: dict) -> float | None:
    """c0x of a committed case (units U = d = 1, h = k d): :func:`c0tool.study.calibration.scene_c0x`."""
    return scene_c0x(case["layers"], case["re"], case["k"])


def costs_least(sol: dict, c0_over_U: float) -> bool:
    """No c0 costs fewer steps in this scene than this one: it lies on the viscous plateau (at or
    below c0x), where every c0 costs c0x's step."""
    return sol.get("c0x") is not None and c0_over_U * sol["U"] <= sol["c0x"] * (1 + 1e-9)


def study_of(source: str, folder) -> Study | None:
    return next((s for s in load_studies(folder) if s.source == source), None)


def runs_at(study: Study, eps_tol: float, sol: dict) -> dict | None:
    """The run of a committed scan that meets eps_tol and costs least in this scene's time step
    (:func:`c0tool.study.table.cell_at` with the scene's h and nu), as ``cheapest`` is written."""
    from .table import cell_at

    cell = cell_at(study, eps_tol, physics=(sol["k"], sol["nu"] / (sol["U"] * sol["d"])))
    if not cell["feasible"]:
        return None
    return {"c0_over_U": cell["c0"], "eps_max": cell["eps"], "u_err_l2": cell["u_err"]}


def larger_failed(study: Study | None, c0_over_U: float, eps_tol: float) -> dict | None:
    """The committed runs above the recommended c0 that failed eps_tol, as ``failed_above`` is written
    (:func:`c0tool.study.table.failed_above_all`); None if every run above it passed."""
    from .table import failed_above_all

    return failed_above_all([study], c0_over_U, eps_tol) if study is not None else None


def unjudged_cheaper(study: Study | None, sol: dict, c0_over_U: float, eps0: float) -> dict | None:
    """The runs of a committed scan cheaper in this scene's time step than ``c0_over_U`` that
    neither met nor failed eps0: stopped early once their running max passed a smaller
    tolerance than eps0 (the search's), before their window could show eps0. ``count``,
    ``c0_over_U`` [lowest, highest] and ``eps_max`` [lowest, highest] (the running max at the
    stop); None where there is none (every cheaper run is judged at eps0)."""
    if study is None:
        return None
    U = sol["U"]
    cost = steps_here(sol, c0_over_U * U)[0]
    runs = [r for r in study.results if steps_here(sol, r.c0 * U)[0] < cost * (1 - 1e-9)
            and not r.passes(eps0) and not r.fails(eps0)]
    if not runs:
        return None
    c0s, eps = [r.c0 for r in runs], [r.eps_max for r in runs]
    return {"count": len(runs), "c0_over_U": [min(c0s), max(c0s)], "eps_max": [min(eps), max(eps)]}


def unjudged_words(u: dict, searched: float, eps0: float) -> str:
    """A recommendation's clause on the cheaper runs stopped early below eps0 (the runs of :func:`unjudged_cheaper`)."""
    runs = (f"the run at {u['c0_over_U'][0]:.3g} U" if u["count"] == 1 else
            f"{u['count']} runs from {u['c0_over_U'][0]:.3g} to {u['c0_over_U'][1]:.3g} U")
    return (f"; {runs}, cheaper, {'was' if u['count'] == 1 else 'were'} stopped early once past {pct(searched)} "
            f"(max eps at least {span(*(100 * e for e in u['eps_max']), ' %')}), before showing whether "
            f"{'it meets' if u['count'] == 1 else 'they meet'} {eps0:g}")


def met_both(study: Study, eps_tol: float, u_err_tol: float) -> dict | None:
    """The cheapest run of the committed scan that met both the compaction and the velocity tolerance."""
    ok = [r for r in study.results if r.passes(eps_tol, u_err_tol)]  # the engine's one pass rule
    if not ok:
        return None
    best = min(ok, key=lambda r: (1.0 / r.dt, r.eps_max))
    return {"c0_over_U": best.c0, "eps_max": best.eps_max, "u_err_l2": best.u_err_l2}


def nearest_case_words(verdict: dict, what: str = "", source: str | None = None) -> str:
    """"the nearest committed case (N = 10, Re = 100)", or, where a nearer case lies in the other
    time-step regime (``nearer_other_regime``: :func:`c0tool.study.calibration.engine_verdict`),
    "the nearest committed case in this scene's time-step regime (N = 10, Re = 100; a nearer one, N = 13,
    Re = 10, 1.18 away, lies in the other regime)": "the nearest" is never read as the nearest of all."""
    c, other = verdict["case"], verdict.get("nearer_other_regime")
    where = f"N = {c['layers']}, Re = {c['re']:.3g}" + (f", {source}" if source else "")
    case = "the nearest committed case" + (f" {what}" if what else "")
    if other is None:
        return f"{case} ({where})"
    return (f"{case} in this scene's time-step regime ({where}; a nearer one, N = {other['layers']}, "
            f"Re = {other['re']:.3g}, {other['scene_distance']:.3g} away, lies in the other regime)")


def span(lo: float, hi: float, unit: str = "") -> str:
    """"0.0349 to 0.0566 U" (3 significant digits; one value where both ends print alike)."""
    a, b = f"{lo:.3g}", f"{hi:.3g}"
    return f"{a}{unit}" if a == b else f"{a} to {b}{unit}"
