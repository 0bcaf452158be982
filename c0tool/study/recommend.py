"""The one c0 to type for a scene, with its evidence: what ``solve`` answers first.

A scene (kernel, N, Re, alpha, k, mass, tolerance eps0) gets one recommended c0 and where
it comes from, in this order:

1. ``none``: a disordered start (``--jitter``) with no committed seeds of this scene (the
   lattice start's c0 is not carried over), or a scene below whose rule (5.) the nearest committed
   case of its set-up ran a scan holding the rule's c0 and found no c0 meeting eps0 (wendland-c2
   below its lattice's compaction, for one);
2. ``measured``: a committed ``c0tool tune`` case is this scene, and its tolerance
   covers eps0 (:func:`c0tool.study.calibration.committed_case`): its cheapest feasible
   c0, with the max compaction and velocity error measured there;
3. ``model``: the scene lies inside what the model between scenes was fitted on, in a
   regime where its leave-one-scene-out error is measured (:func:`c0tool.study.model.answer`):
   not measured, the cheapest c0 that its predicted threshold times that error implies (in the
   acoustic regime capped by the two committed scenes either side in N, :func:`_model_c0`),
   beside the prediction itself;
4. ``rule``: otherwise the larger of the 10 U rule U/sqrt(eps0) and Morris, Fox & Zhu
   (1997), marked as not measured, with the ``c0tool tune`` command. Where the nearest
   committed case of the same kernel, alpha, k and mass lies in the same time-step regime
   (c0x = 2 nu/h - U > 0 in both, or in neither, :func:`c0tool.core.timestep.viscous_crossover`)
   and within :data:`NEAREST_WITHIN`, the c0 it measured is given beside the rule as evidence
   (``nearest``, :func:`_borrowed`), never as the answer: held out one scene at a time, such a
   borrowed c0 met the held-out scene's tolerance less often than the rule's did on the same
   questions (``reports/tune/holdout.json``).

A c0 measured in another regime is never carried over: across the boundary the cost of
c0 behaves differently (a plateau of equal cost below c0x, or none). Each recommendation
carries its Mach number U/c0, its steps per unit time against c0 = 10 U by the real rule,
and warnings on itself (:mod:`c0tool.study.caveats`): Mach > 1, and a measured velocity error above the tolerance
(``--u-err``, else :data:`DEFAULT_U_ERR`), naming alpha as the lever with what the
committed study measured at another alpha; an eps0 at or below the layer's kinematic
compaction (the paper's lattice cannot meet it; the engine's particles relax from the
lattice, :mod:`c0tool.study.floor`), with the other particle mass where it compresses less.

Pure, apart from reading the committed studies through :mod:`c0tool.study.calibration`.
The choice between committed scenes is :func:`recommend` alone, so that an answer
between scenes read from a table of every scene can take its place.
"""

from __future__ import annotations

import math

from ..core.criteria import LABELS
from .bands import in_shared_band
from .calibration import SAME_SCENE_RTOL, load_studies
from .caveats import disordered_starts, warnings_on
from .scan import (case_c0x, costs_least, larger_failed, nearest_case_words, pct, runs_at, span, steps_here, study_of, tune_command,
                   unjudged_cheaper, unjudged_words)
from .walltime import expected_tune_time, setup_key

__all__ = ["DEFAULT_U_ERR", "BASES", "recommend", "paper_c0_measured", "expected_tune_time"]

#: the velocity error above which the recommendation is warned when no --u-err is given
DEFAULT_U_ERR = 0.05
#: where a recommended c0 comes from (see the module docstring)
BASES = ("none", "measured", "model", "rule")
#: the farthest (c0tool.study.calibration.scene_distance) a nearest committed case's c0 is quoted
#: beside the rule: a factor 2 in N and Re together (the product of the two ratios). The hold-out
#: record measured such c0s at a factor 1.6 in N (tests/test_holdout.py checks that it stays inside
#: this); farther, nothing measured says they carry at all, and they jumped 80 x between
#: neighbouring N (morris at Re 30, 1 %: 7.81 U at N 17 from N 16, Re 100; 0.0945 U at N 18 from
#: N 16, Re 10)
NEAREST_WITHIN = math.log(2.0)


def _cheaper(sol: dict, run: dict | None, than: dict | None) -> bool:
    """``run`` costs fewer steps per unit time than ``than`` in this scene (None costs nothing less)."""
    U = sol["U"]
    return run is not None and (than is None or steps_here(sol, run["c0_over_U"] * U)[0]
                                < steps_here(sol, than["c0_over_U"] * U)[0] * (1 - 1e-9))


def _stopped(study, run: dict) -> bool:
    """Whether this run (a verdict's ``closest``) was stopped early: its max eps is a lower bound."""
    r = study.result_at(run["c0_over_U"]) if study is not None else None
    return r is not None and r.stopped_early is not None


def _unrefined(sol: dict, verdict: dict, folder) -> dict | None:
    """Where eps0 lies above the committed tolerance used: the run of this scene's scan that meets
    eps0 itself, where it is cheaper than the committed cheapest (or there is none)."""
    if sol["eps0"] <= verdict["eps_tol"] * (1 + 1e-9):
        return None
    study = study_of(verdict["source"], folder)
    own = runs_at(study, sol["eps0"], sol) if study is not None else None
    return own if _cheaper(sol, own, verdict["cheapest"]) else None


def _unfinished(rec: dict, sol: dict, folder) -> bool:
    """Whether this scene's unfinished tune (:func:`c0tool.study.calibration.unfinished_scan`)
    answers ``rec``.

    Its runs measured this very scene, so they are never set aside for a prediction. Where one
    met eps0, the cheapest such run is the answer, measured but not searched (a cheaper c0 may
    meet it: the tune resumes), and ``rec`` is complete. Where none did, ``rec`` only records them
    (``unfinished``: ``file``, ``runs``, ``failed``, the c0 range that failed eps0 for sure,
    ``failed_count``): the model may still answer above them, and where it does not, the
    recommendation is that no c0 is known yet (:func:`_as_unfinished`)."""
    from .calibration import unfinished_scan
    from .table import cell_at, failed_above_all

    part = unfinished_scan(sol["kernel"], sol["layers"], sol.get("re") or 0.0, sol["alpha"], sol["k"], folder,
                           sol.get("mass", "rho0"), sol.get("scheme", "summation"))
    if part is None:
        return False
    eps0, U = sol["eps0"], sol["U"]
    failed = sorted(r.c0 for r in part.results if r.fails(eps0))
    rec["unfinished"] = {"file": part.source, "runs": len(part.runs), "spent_s": part.summary.get("tune_wall_time_s"),
                         "failed": [failed[0], failed[-1]] if failed else None, "failed_count": len(failed),
                         "met_count": sum(r.passes(eps0) for r in part.results), "same_cost": None}
    cell = cell_at(part, eps0)  # the scan is this scene's: its own h and nu
    if not cell["feasible"]:
        return False
    _as_unfinished(rec, sol)
    if rec["u_err_tol_given"] and (cell["u_err"] is None or cell["u_err"] > rec["u_err_tol"]):
        both = cell_at(part, eps0, rec["u_err_tol"])
        if both["feasible"]:  # a given --u-err is a tolerance of the answer (see _meeting_both)
            rec["compaction_only"] = {"c0_over_U": cell["c0"], "eps_max": cell["eps"], "u_err_l2": cell["u_err"]}
            cell = both
    c0 = cell["c0"] * U
    steps, limit = steps_here(sol, c0)
    # on the viscous plateau no c0 costs fewer steps, whatever the rest of the search finds
    least = costs_least(sol, cell["c0"])
    tied = cell["same_cost"]
    rec["unfinished"]["same_cost"] = [list(t) for t in tied] if least and (len(tied) > 1 or tied[0][0] < tied[0][1]) else None
    rec.update(c0_over_U=cell["c0"], c0=c0, measured=True, mach=U / c0, eps_max=cell["eps"], u_err_l2=cell["u_err"],
               steps_vs_10U=steps, dt_limit=limit, failed_above=failed_above_all([part], cell["c0"], eps0), reason=None,
               source=(f"this scene, measured in part: {part.source}, the cheapest of the {len(part.runs)} runs of its "
                       "unfinished tune that met eps0 (its search has not finished: "
                       + ("no c0 costs fewer steps here, the viscous limit binding up to c0x" if least
                          else "a cheaper c0 may meet it") + "; the tune command resumes it)" + _both_words(rec)))
    rec["warnings"] = warnings_on(rec, sol, folder)
    return True


def _both_words(rec: dict) -> str:
    """The source's clause where a given --u-err moved the answer (``compaction_only`` set)."""
    return "" if rec["compaction_only"] is None else f", the cheapest of its runs meeting --u-err {rec['u_err_tol']:g} too"


def _unrefined_source(verdict: dict, eps0: float, free: bool, unjudged: dict | None = None) -> str:
    """The source of an answer read from the scene's runs at eps0, a tolerance its search did not refine."""
    return (f"this scene, measured: {verdict['source']}, the cheapest of its runs meeting eps0 = {eps0:g} itself "
            f"(its search refined the tolerance {verdict['eps_tol']:g}, not eps0: "
            + ("no c0 costs fewer steps, the viscous limit binding up to c0x" if free else "the tune command refines it")
            + ("" if unjudged is None else unjudged_words(unjudged, verdict["eps_tol"], eps0)) + ")")


def _as_unfinished(rec: dict, sol: dict) -> None:
    """``rec`` as this scene's unfinished tune answers it: measured here, no c0 yet (the caller
    sets one where a run met eps0)."""
    part = rec["unfinished"]
    rec.update(this_scene=True, file=part["file"], scene_distance=0.0, eps_tol=sol["eps0"], basis="measured",
               case={"layers": sol["layers"], "re": sol["re"], "alpha": sol["alpha"], "k": sol["k"],
                     "scheme": sol.get("scheme", "summation"), "mass": sol.get("mass", "rho0")},
               source=f"this scene, measured in part: {part['file']}, whose tune has not finished",
               reason=_unfinished_reason(part, sol["eps0"]))


def _unfinished_reason(part: dict, eps0: float) -> str:
    """Why this scene's unfinished tune gives no c0 yet, its runs counted by what they showed:
    failed eps0, met it only alone (between failures), or stopped early before showing either."""
    unknown = part["runs"] - part["failed_count"] - part["met_count"]
    counts = ([f"{part['failed_count']} failed it, from {span(*part['failed'], ' U')}"] if part["failed"] else []) + (
        [f"{part['met_count']} met it only alone, the runs next to it failing"] if part["met_count"] else []) + (
        [f"{unknown} stopped early before showing it"] if unknown else [])
    return (f"every run of the {part['runs']} of this scene's unfinished tune that met eps0 = {eps0:g} met it alone"
            if part["met_count"] else
            f"none of the {part['runs']} runs of this scene's unfinished tune met eps0 = {eps0:g}") + (
        f" ({'; '.join(counts)})" if counts else "") + ", and no prediction of the model between scenes lies above them"


def _contradicted(model: dict, rec: dict) -> bool:
    """This scene's unfinished tune failed eps0 for sure at the predicted c0 or above it."""
    part = rec.get("unfinished")
    return bool(part and part["failed"] and part["failed"][1] >= model["c0_safe_over_U"] * (1 - 1e-9))


def _unfinished_warning(rec: dict) -> list[str]:
    """A prediction's word on this scene's unfinished tune, whose runs all failed below it."""
    part = rec.get("unfinished")
    if not part:
        return []
    return [f"this scene's own tune has not finished ({part['file']}, {part['runs']} runs): none of its runs met "
            "eps0 yet" + (" but alone, the runs next to it failing" if part.get("met_count") else "") + (f"; {part['failed_count']} failed it, from {span(*part['failed'], ' U')}, below the "
                           "c0 given" if part["failed"] else "") + ". Resume it: " + (rec["tune_command"] or "")]


def _meeting_both(rec: dict, sol: dict, best: dict, u_err_tol: float, folder) -> dict:
    """A given --u-err is a tolerance of the answer, as eps0 is: where the cheapest run meeting
    the compaction tolerance missed it, the cheapest run of this scene's scan meeting both
    (``rec["compaction_only"]`` keeps the other); where none met both, ``best`` stays, and a
    warning says so."""
    if _meets(best["u_err_l2"], u_err_tol):
        return best
    from .table import cell_at

    study = study_of(rec["file"], folder)
    # judged at eps0 itself (every run is, up to the largest tolerance the search stopped runs at;
    # above it a run stopped early is judged neither way, so only runs that went to the end pass)
    eps0 = sol["eps0"]
    cell = cell_at(study, eps0, u_err_tol) if study is not None else {"feasible": False}
    if not cell["feasible"]:
        return best
    rec["compaction_only"] = {"c0_over_U": best["c0_over_U"], "eps_max": best["eps_max"], "u_err_l2": best["u_err_l2"]}
    if rec.get("eps_tol") is not None and not math.isclose(rec["eps_tol"], eps0):
        rec.update(refined_at=rec.get("refined_at") or rec["eps_tol"], eps_tol=eps0)
        if rec.get("tune_command") is None and not costs_least(sol, cell["c0"]):
            rec["tune_command"] = tune_command(sol, eps0)
    return {"c0_over_U": cell["c0"], "eps_max": cell["eps"], "u_err_l2": cell["u_err"]}


def _borrowed(sol: dict, verdict: dict, folder) -> dict:
    """The c0 the nearest committed case (same set-up and time-step regime, within
    :data:`NEAREST_WITHIN`) measured for this scene's tolerance: evidence beside the rule, never the
    answer. Of the case's runs that met its tolerance, the one cheapest in this scene's time step (a
    case's cheapest that was free below its own c0x can lie above this scene's: then
    ``case_cheapest_c0_over_U``), and where that lies in a band another committed scene of the
    kernel and alpha does not share, the run inside what they all share (``shared_band``); how it
    was chosen in words (``chosen``, a list), how such c0s fared held out (``record``,
    :func:`_borrowed_record`), where the committed scenes next to this one failed it
    (``failed_nearby``, the warning's words), and where its compaction had not settled in the
    case's window (``growth``: ``peaks`` per period, ``next``, ``jumped``, against ``eps0``; :mod:`c0tool.study.growth`),
    and the lowest rho/rho0 - 1 of that run (``eps_min``, said where it lies below -``eps0``, the
    tolerance asked)."""
    from .caveats import WHOSE, failed_nearby
    from .growth import growth

    U = sol["U"]
    best = verdict["cheapest"]
    out = {"file": verdict["source"], "case": verdict["case"], "scene_distance": verdict["scene_distance"],
           "nearer_other_regime": verdict.get("nearer_other_regime"),
           "eps_tol": verdict["eps_tol"], "case_cheapest_c0_over_U": None, "shared_band": None, "chosen": []}
    study = study_of(verdict["source"], folder)
    here = runs_at(study, verdict["eps_tol"], sol) if study is not None else None
    if _cheaper(sol, here, best):
        out["chosen"].append(f"the run of its scan meeting {verdict['eps_tol']:g} that costs least in this scene's time "
                             f"step (its own cheapest, {best['c0_over_U']:.4g} U, lies above this scene's c0x, where "
                             f"it would cost {steps_here(sol, best['c0_over_U'] * U)[0]:.3g} x the steps of 10 U)")
        out["case_cheapest_c0_over_U"] = best["c0_over_U"]
        best = here
    if (band := in_shared_band(sol, verdict, best, folder)) is not None:
        whose = (f"committed scene of {sol['kernel']} at alpha {sol['alpha']:g} in this time-step regime that met it "
                 "(" + "; ".join(band["scenes"]))
        if band["top_range"] is None:
            out["chosen"].append(f"the run of its scan cheapest in this scene's time step that lies in a band of every "
                                 + whose + ": " + " and ".join(span(a, b, " U") for a, b in band["shared"])
                                 + f"; the run before, {best['c0_over_U']:.4g} U, lies outside a band of another of them)")
        else:  # the bands share nothing it ran: no band below its top range is carried
            out["chosen"].append(f"the run of its range reaching the top of its scan ({span(*band['top_range'], ' U')}) "
                                 f"cheapest in this scene's time step, as the bands of every " + whose
                                 + ") share no c0" + (" it ran" if band["shared"] else "")
                                 + f"; the run before, {best['c0_over_U']:.4g} U, lies in a band below that range"
                                 + ("" if not band["outside"] else
                                    "; this run too lies outside a band of " + "; ".join(band["outside"])))
        if out["case_cheapest_c0_over_U"] is None:  # (the c0x rule above may have set it already)
            out["case_cheapest_c0_over_U"] = best["c0_over_U"]
        out["shared_band"] = {"c0_over_U": band["shared"], "top_range": band["top_range"], "scenes": band["scenes"],
                              "outside": band["outside"]}
        best = band
    steps, limit = steps_here(sol, best["c0_over_U"] * U)
    out.update(c0_over_U=best["c0_over_U"], mach=1.0 / best["c0_over_U"], eps_max=best["eps_max"],
               u_err_l2=best["u_err_l2"], steps_vs_10U=steps, dt_limit=limit, record=_borrowed_record(folder))
    out["failed_nearby"] = failed_nearby(best["c0_over_U"], WHOSE["nearest"], sol, folder)
    # whether that c0's compaction had settled in the case's window, as said of a measured answer
    got = growth(best["c0_over_U"], sol["eps0"], [study]) if study is not None else None
    out["growth"] = None if got is None else {"peaks": got["peaks"], "next": got["next"], "jumped": got["jumped"]}
    # and how far its density fell below rho0, which eps0 does not bound (c0tool.study.rarefaction)
    run = study.result_at(best["c0_over_U"]) if study is not None else None
    out["eps_min"] = None if run is None or not math.isfinite(run.eps_min) else run.eps_min
    out["eps0"] = sol["eps0"]  # what growth and eps_min are judged against, as a measured answer's are
    return out


def _rule(sol: dict) -> tuple[str, dict]:
    crit = sol["criteria"]
    r10, m97 = crit["rule_10U"], crit["morris1997"]
    return ("morris1997", m97) if m97["c0"] > r10["c0"] else ("rule_10U", r10)


def recommend(sol: dict, verdict: dict | None, *, u_err_tol: float | None = None, folder=None) -> dict:
    """The recommended c0 for the scene ``solve`` solved, with its evidence.

    Parameters
    ----------
    sol : dict
        :meth:`c0tool.core.solve.Solution.as_dict` (the scene: kernel, layers, re, alpha,
        k, mass, U, d, nu, eps0, the criteria, c0x and the kinematic compaction), with
        ``scheme``, the engine's scheme the answer is for (default ``summation``).
    verdict : dict or None
        :func:`c0tool.study.calibration.committed_case` for the scene (None: no committed
        case of this kernel, alpha, k and mass, or a scene the engine does not run).
    u_err_tol : float, optional
        The velocity tolerance (``--u-err``); default :data:`DEFAULT_U_ERR` for the warning.
    folder : Path, optional
        The folder of tune results (default ``$C0TOOL_TUNE_DIR``, else the committed study).

    Returns
    -------
    dict
        ``c0_over_U``, ``c0`` (None: no c0 to recommend), ``source`` (where it comes from,
        in words), ``basis`` (one of :data:`BASES`), ``this_scene``, ``measured`` (its
        compaction and velocity error were measured at this c0, in this scene or in the
        case named), ``file`` and ``case`` (the committed case, or None),
        ``scene_distance``, ``eps_tol`` (the committed tolerance used), ``mach`` (U/c0),
        ``eps_max``, ``u_err_l2`` (measured, or None), ``steps_vs_10U`` (steps per unit
        time over those of c0 = 10 U, this scene's rule) and ``dt_limit``, ``u_err_tol``
        and ``u_err_tol_given``, ``tune_command`` (measures this scene; None when it is
        measured or the engine cannot run it), ``reason`` (why there is no c0, or why a
        rule: None otherwise), ``refined_at`` (set where eps0 lies above the committed
        tolerance and a run of this scene's scan meets eps0 itself more cheaply: the tolerance
        the search refined, the answer being that run), ``nearest`` (a rule's answer beside
        a nearest committed case in the same regime within :data:`NEAREST_WITHIN`: the c0 that case
        measured, :func:`_borrowed`, with ``file``, ``case``, ``scene_distance``, ``eps_tol``,
        ``c0_over_U``, ``mach``, ``eps_max``, ``u_err_l2``, ``steps_vs_10U`` and ``dt_limit`` in this
        scene, ``case_cheapest_c0_over_U``, ``shared_band``, ``chosen`` (how the run was chosen, in
        words), ``record`` (:func:`_borrowed_record`) and ``failed_nearby``; else None), ``failed_above``
        (measured: the committed runs above the recommended c0 that failed its tolerance,
        ``c0_over_U`` [lowest, highest], ``count`` of ``runs``, ``band_top``, ``again_from``; None if
        every run above it passed), ``rarefaction`` (measured, where the density at the
        recommended c0 fell below rho0 by more than its tolerance:
        :func:`c0tool.study.rarefaction.rarefaction`, with ``steps_vs_10U`` of its ``abs`` run;
        else None), ``warnings``, and ``disordered_start``
        (:func:`c0tool.study.caveats.disordered_starts`: what the committed disordered starts needed, beside the
        lattice start every answer is for; a warning says it wherever a c0 is recommended),
        ``holdout`` (:func:`c0tool.study.holdout.record`: how often an answer of this basis met
        the tolerance of a committed scene held out of the study it was given from; None where
        the folder holds no record of it).
    """
    rec = _decide(sol, verdict, u_err_tol=u_err_tol, folder=folder)
    from .holdout import record

    # measured beside every answer, so that one of a kind that often failed a scene it had not seen says so
    # (the record is of lattice starts: a disordered start's answer is its seeds', never held out)
    rec["holdout"] = None if rec["basis"] == "measured" or sol.get("jitter") else record(rec["basis"], folder)
    return rec


def _decide(sol: dict, verdict: dict | None, *, u_err_tol: float | None, folder) -> dict:
    """:func:`recommend` without the hold-out record."""
    # longer than 60 lines and read better whole: one decision in order (none, measured, model, rule): each branch returns, and split apart the order would hide
    eps0, U = sol["eps0"], sol["U"]
    rec = {"c0_over_U": None, "c0": None, "source": "", "basis": "rule", "this_scene": False, "measured": False,
           "file": None, "case": None, "scene_distance": None, "eps_tol": None, "mach": None, "eps_max": None,
           "u_err_l2": None, "steps_vs_10U": None, "dt_limit": None,
           "u_err_tol": DEFAULT_U_ERR if u_err_tol is None else u_err_tol, "u_err_tol_given": u_err_tol is not None,
           "tune_command": tune_command(sol, eps0), "reason": None, "warnings": [], "model_error": None,
           "tune_wall_time_s": expected_tune_time(sol["layers"], folder, sol.get("re"), kernel=sol.get("kernel"),
                                                  setup=setup_key(sol.get("scheme", "summation"), sol["alpha"], sol["k"],
                                                                  sol.get("jitter"), sol.get("mass", "rho0"))),
           "disordered_start": disordered_starts(sol["eps0"], folder), "refined_at": None,
           "nearest": None, "failed_above": None, "disordered": None,
           "rarefaction": None, "unjudged_cheaper": None, "unfinished": None, "growth": None,
           "compaction_only": None, "model_c0_over_U": None, "alone": None, "holdout": None}
    if sol.get("jitter"):
        return _disordered(rec, sol, folder)
    case_ok = verdict is not None and verdict.get("covers", True)
    # the nearest case may answer only in this scene's time-step regime and within NEAREST_WITHIN;
    # the rule's reason below names whichever of the two it missed
    same_regime = verdict is not None and (sol.get("c0x") is None) == (case_c0x(verdict["case"]) is None)
    near_enough = verdict is not None and verdict["scene_distance"] <= NEAREST_WITHIN * (1 + 1e-9)
    if not (verdict is not None and verdict["this_scene"]) and _unfinished(rec, sol, folder):
        return rec  # measured in part: the cheapest run of this scene's unfinished tune meeting eps0
    if verdict is not None and verdict["this_scene"] and not case_ok:
        # eps0 below every committed tolerance: each run of the scan is judged at eps0 all the
        # same (a run stopped early passed a larger tolerance first), but no search refined it
        study = study_of(verdict["source"], folder)
        best = runs_at(study, eps0, sol) if study is not None else None
        rec.update(this_scene=True, file=verdict["source"], case=verdict["case"], scene_distance=0.0, eps_tol=eps0,
                   basis="measured", measured=best is not None, refined_at=verdict["eps_tol"])
        if best is not None and u_err_tol is not None:
            best = _meeting_both(rec, sol, best, u_err_tol, folder)
        free = best is not None and costs_least(sol, best["c0_over_U"])
        rec.update(tune_command=None if free else tune_command(sol, eps0),
                   source=_unrefined_source(verdict, eps0, free) + _both_words(rec))
        if best is None:
            c0s = sorted(r.c0 for r in study.results) if study is not None else []
            scan = f" ({span(c0s[0], c0s[-1], ' U')})" if c0s else ""
            rec.update(reason=(f"no run of the committed scan{scan} met eps0 = {eps0:g}, below the tolerances its "
                               f"search refined (the least {verdict['eps_tol']:g})"))
            rec["warnings"] = warnings_on(rec, sol, folder)
            return rec
    elif case_ok and verdict["this_scene"]:
        rec.update(this_scene=True, file=verdict["source"], case=verdict["case"], scene_distance=0.0,
                   eps_tol=verdict["eps_tol"], tune_command=None)
        best = verdict["cheapest"]
        own = _unrefined(sol, verdict, folder)
        if own is not None:
            unjudged = unjudged_cheaper(study_of(verdict["source"], folder), sol, own["c0_over_U"], eps0)
            free = costs_least(sol, own["c0_over_U"])
            rec.update(basis="measured", measured=True, eps_tol=eps0,
                       tune_command=None if free else tune_command(sol, eps0),
                       refined_at=verdict["eps_tol"], unjudged_cheaper=unjudged,
                       source=_unrefined_source(verdict, eps0, free, unjudged))
            best = own
        elif best is None:
            closest = verdict.get("closest")
            study = study_of(verdict["source"], folder)
            results = study.results if study is not None else []
            c0s = sorted(r.c0 for r in results)
            blew = sorted(r.c0 for r in results if not r.stable)
            scan = f" ({span(c0s[0], c0s[-1], ' U')})" if c0s else ""
            rec.update(basis="measured", source=f"this scene, measured: {verdict['source']}",
                       reason=f"no c0 of the committed scan{scan} met {verdict['eps_tol']:g}"
                       + (f" (closest: c0 = {closest['c0_over_U']:.4g} U, max eps "
                          f"{'at least ' if _stopped(study, closest) else ''}{pct(closest['eps_max'])})"
                          if closest else "")
                       + (f"; its run{'s' if len(blew) > 1 else ''} at {', '.join(f'{c:.3g}' for c in blew)} U blew up"
                          if blew else "") + ": loosen the tolerance")
            if eps0 > verdict["eps_tol"] * (1 + 1e-9):  # runs past the committed top were stopped early: eps0 unjudged
                rec.update(tune_command=tune_command(sol, eps0), reason=rec["reason"].removesuffix(
                    ": loosen the tolerance") + (f"; eps0 = {eps0:g} lies above every committed tolerance, and the runs "
                                                 f"were stopped early once past {verdict['eps_tol']:g}, so a run that "
                                                 "would meet eps0 may have been stopped before it could: c0tool tune "
                                                 "measures it"))
            rec["warnings"] = warnings_on(rec, sol, folder)  # (on a c0 of None: the lattice's own compaction only)
            return rec
        else:
            rec.update(basis="measured", measured=True, source=f"this scene, measured: {verdict['source']}")
            if eps0 > verdict["eps_tol"] * (1 + 1e-9):  # the committed answer covers eps0; cheaper runs may too
                unjudged = unjudged_cheaper(study_of(verdict["source"], folder), sol, best["c0_over_U"], eps0)
                if unjudged is not None:
                    rec.update(unjudged_cheaper=unjudged, tune_command=tune_command(sol, eps0),
                               source=rec["source"] + unjudged_words(unjudged, verdict["eps_tol"], eps0))
    elif (model := _model(sol, verdict, folder)) is not None and not _contradicted(model, rec):
        given, why = _model_c0(model, sol, folder)
        c0 = given * U
        steps, limit = steps_here(sol, c0)
        rec.update(basis="model", c0_over_U=given, c0=c0, mach=U / c0, steps_vs_10U=steps,
                   dt_limit=limit, model_error=model["model_error"], model_c0_over_U=model["c0_over_U"],
                   source=(f"predicted, not measured: the model between scenes fitted on {model['scenes']} committed "
                           f"scenes, {model['formula']}, predicts a cheapest c0 of {model['c0_over_U']:.4g} U, "
                           f"within x{model['model_error']:.3g} (median x{model['median_error']:.3g}) of the measured "
                           f"one in the {model['regime']} regime when each scene was left out; given: {why}"))
        rec["warnings"] = warnings_on(rec, sol, folder) + _unfinished_warning(rec)
        return rec
    elif rec["unfinished"] is not None:  # this scene's own runs, all failing eps0, and no model above them
        _as_unfinished(rec, sol)
        rec["warnings"] = warnings_on(rec, sol, folder)
        return rec
    else:
        if case_ok and verdict["cheapest"] is not None and same_regime and near_enough:
            # another scene's c0 is evidence, not the answer: held out one scene at a time, a c0 so
            # borrowed met the held-out scene's tolerance less often than the rule did on the same
            # questions (reports/tune/holdout.json, _borrowed_record)
            rec["nearest"] = _borrowed(sol, verdict, folder)
        return _rule_answer(rec, sol, verdict, case_ok, same_regime, near_enough, folder)
    if rec["basis"] == "measured" and u_err_tol is not None and rec["compaction_only"] is None:
        best = _meeting_both(rec, sol, best, u_err_tol, folder)
        rec["source"] += _both_words(rec)
    # after the velocity tolerance: where a run met both, the run given instead of an island meets
    # both too; where none did, the answer is the compaction's (issue 17), and so is its replacement
    both = u_err_tol if u_err_tol is not None and _meets(best["u_err_l2"], u_err_tol) else None
    if rec["basis"] == "measured" and (other := _not_alone(rec, sol, best, folder, both)):
        island, best = other
        rec["alone"] = island
        where = (f"its nearest runs below and above, at {island['below']:.4g} and {island['above']:.4g} U, failing"
                 if island["below"] is not None else
                 f"the lowest run of its scan, the next above, at {island['above']:.4g} U, failing")
        if best is None:  # every run that met it did so alone
            rec.update(reason=(f"the only run of the committed scan that met {rec['eps_tol']:g}, at "
                               f"{island['c0_over_U']:.4g} U, met it alone ({where}): a c0 that met a tolerance in one "
                               "run between failures is no c0 to rely on; c0tool tune with more --points measures "
                               "where it holds"), tune_command=tune_command(sol, eps0), measured=False)
            rec["warnings"] = warnings_on(rec, sol, folder)
            return rec
        rec["source"] += (f": the cheapest of its runs meeting {rec['eps_tol']:g}"
                          + (f" and --u-err {both:g}" if both is not None else "") + " that did not meet it alone; "
                          f"the run at {island['c0_over_U']:.4g} U, cheaper, met it alone ({where}): a c0 that met a "
                          "tolerance in one run between failures is no c0 to rely on")
    c0 = best["c0_over_U"] * U
    steps, limit = steps_here(sol, c0)
    rec.update(c0_over_U=best["c0_over_U"], c0=c0, mach=U / c0, eps_max=best["eps_max"],
               u_err_l2=best["u_err_l2"], steps_vs_10U=steps, dt_limit=limit,
               # judged at eps0, the user's tolerance: a run that failed the committed one (stopped
               # once past 2 %) may meet a larger eps0, and is no failure there
               failed_above=larger_failed(study_of(rec["file"], folder), best["c0_over_U"], eps0))
    rec["warnings"] = warnings_on(rec, sol, folder)
    return rec


def _meets(u_err: float | None, u_err_tol: float) -> bool:
    """A run's velocity error is within --u-err (a run without one is not)."""
    return u_err is not None and u_err <= u_err_tol


def _not_alone(rec: dict, sol: dict, best: dict | None, folder, u_err_tol: float | None = None
               ) -> tuple[dict, dict] | None:
    """Where the run given met eps alone (:func:`c0tool.study.table.lone_runs`, the one rule the
    engine table follows too): the island (``c0_over_U``,
    ``below``, ``above``) and the cheapest run in this scene's time step that met eps (and
    ``u_err_tol``, where given) and not alone (ties: the least compaction), as ``cheapest`` is
    written; None where the run is no island or no such other run exists (the warning then says
    so). monaghan N 24, Re 100 met 1 % at 6.57 U between failures at 6.32 and 6.81 U. A run at
    the bottom of a scan has none below (morris N 24, Re 10 met 1 % at 0.0109 U, its lowest, the
    8 runs above to 6.6 U failing: it is kept, with its warnings), and one between failures far
    apart lies in a stretch the scan did not sample."""
    from .table import lone_runs

    study = study_of(rec["file"], folder) if best is not None and rec.get("file") else None
    if study is None:
        return None
    eps = rec["eps_tol"]
    runs = sorted(study.results, key=lambda r: r.c0)
    lone = lone_runs(study, eps)  # (judged on the compaction: its neighbours failed eps)
    at = next((i for i, r in enumerate(runs) if math.isclose(r.c0, best["c0_over_U"], rel_tol=1e-9)), None)
    if at is None or id(runs[at]) not in lone:
        return None
    island = {"c0_over_U": runs[at].c0, "below": runs[at - 1].c0 if at else None, "above": runs[at + 1].c0}
    ok = [r for r in runs if r.passes(eps, u_err_tol) and id(r) not in lone]
    if not ok:
        return island, None
    r = min(ok, key=lambda r: (steps_here(sol, r.c0 * sol["U"])[0], r.eps_max))
    return island, {"c0_over_U": r.c0, "eps_max": r.eps_max, "u_err_l2": r.u_err_l2}


def _rule_answer(rec: dict, sol: dict, verdict: dict | None, case_ok: bool, same_regime: bool, near_enough: bool,
                 folder) -> dict:
    """The rule's c0, not measured, with the reason no committed case answers (or no c0, where the
    nearest committed scan held the rule's c0 and failed everywhere: :func:`_none_next_door`)."""
    eps0, U = sol["eps0"], sol["U"]
    name, rule = _rule(sol)
    from ..engine.kernelmap import SCHEME_GAMMA, runs_eos

    scheme = sol.get("scheme", "summation")
    why = ("no committed engine case of this kernel, alpha, k and mass"
           + ("" if scheme == "summation" else f" with --scheme {scheme}"))
    if scheme in SCHEME_GAMMA and not runs_eos(scheme, sol.get("gamma", 1.0)):
        why = (f"the engine runs --scheme {scheme} at gamma = {SCHEME_GAMMA[scheme]:g} only, not at --gamma "
               f"{sol.get('gamma', 1.0):g}")
    if verdict is not None:
        nearest = nearest_case_words(verdict)
        if not case_ok:
            why = f"the committed tolerances are all above eps0 = {eps0:.4g}"
        elif verdict["cheapest"] is None:
            why = f"{nearest} has no feasible c0 at {verdict['eps_tol']:g}"
        elif rec.get("nearest") is not None:
            why = "no committed case of this scene"
        elif same_regime and not near_enough:
            why = (f"{nearest} lies {verdict['scene_distance']:.3g} away in |ln N ratio| + "
                   f"|ln Re ratio|, beyond ln 2 = {NEAREST_WITHIN:.3g} (a factor 2 in N and Re together), the "
                   "farthest a nearest case's c0 is quoted")
        else:
            plateau = "a plateau of equal cost below c0x = 2 nu/h - U"
            why = (f"{nearest} is in another time-step regime ("
                   + (f"that case has {plateau}; this scene has none" if sol.get("c0x") is None
                      else f"this scene has {plateau}; that case has none") + ")")
    c0 = rule["c0"]
    none = _none_next_door(sol, verdict, LABELS[name], c0 / U, folder) or _below_every_run(sol, folder)
    if none is not None:
        # the rule is a guess, and the scene next door ran it and every c0 around it without
        # meeting eps0: printing it as the c0 to use would contradict the only measurement there
        rec.update(basis="none", source=f"none: the {LABELS[name]} and every c0 of the nearest committed scan failed",
                   reason=none)
        rec["warnings"] = warnings_on(rec, sol, folder)
        return rec
    steps, limit = steps_here(sol, c0)
    rec.update(c0_over_U=c0 / U, c0=c0, basis="rule", source=f"{LABELS[name]}, not measured", reason=why,
               mach=U / c0, steps_vs_10U=steps, dt_limit=limit)
    rec["warnings"] = warnings_on(rec, sol, folder)
    if rec.get("nearest") and rec["nearest"]["failed_nearby"]:  # said of the quoted c0, which a reader may take
        rec["warnings"].append(rec["nearest"]["failed_nearby"])
    return rec


def _borrowed_record(folder) -> dict | None:
    """How a nearest case's c0 fared beside the rule's in the committed hold-out record (the rule's
    answers for which a nearest case lay within :data:`NEAREST_WITHIN` in the same regime):
    ``answers``, ``borrowed_met``, ``rule_met``, ``farthest`` (the farthest such case) and
    ``file``; None without a record of it."""
    from .holdout import committed

    doc = committed(folder)
    got = None if doc is None else (doc["by_basis"].get("rule") or {}).get("beside_borrowed")
    if not got or not got.get("answers"):
        return None
    return {**{k: got[k] for k in ("answers", "borrowed_met", "rule_met", "farthest")}, "file": doc["file"],
            "current": doc["current"]}


def _model_c0(model: dict, sol: dict, folder) -> tuple[float, str]:
    """The c0/U to give for a model answer, and why, in words.

    The prediction is a central one (5 of the 6 acoustic predictions frozen before their scenes
    ran lay below the measured cheapest, where a c0 fails), so the threshold carries the stated
    error: the cheapest c0 that c0_up times it implies (``c0_safe_over_U``). In the acoustic regime,
    where the committed scenes either side in N (same kernel, Re and set-up) both met eps0, the
    larger of their cheapest caps it: c0_up barely moves with N there (morris 8.02, 7.81 and 8.03 U
    at N 10, 16 and 24, 1 %), and the margin alone cost more steps than the 10 U rule."""
    from .calibration import scene_c0x
    from .caveats import NEARBY, _upper_cheapest, same_setup

    safe, err, up = model["c0_safe_over_U"], model["model_error"], model["c0_up"]
    if model["regime"] == "acoustic":
        # the committed acoustic scenes of this kernel and set-up within a factor NEARBY in Re (the
        # threshold barely moves with Re there either: Re 99 and 101 jumped 30 % above Re 100's),
        # the nearest in N at or below this N and at or above it
        near = [(int(s.summary["layers"]), c) for s in load_studies(folder)
                if same_setup(s, sol) and scene_c0x(int(s.summary["layers"]), s.re, float(s.summary["k"])) is None
                and 1 / NEARBY <= s.re / sol["re"] <= NEARBY and (c := _upper_cheapest(s, sol["eps0"])) is not None]
        lows = [x for x in near if x[0] <= sol["layers"]]
        highs = [x for x in near if x[0] >= sol["layers"]]
        if lows and highs:
            n_lo = max(n for n, _ in lows)
            n_hi = min(n for n, _ in highs)
            lo = max(c for n, c in lows if n == n_lo)
            hi = max(c for n, c in highs if n == n_hi)
            if max(lo, hi) < safe:
                return max(lo, hi), (f"the larger of the cheapest c0 that the committed scenes nearest in N at or below "
                                     f"and at or above it (Re within a factor {NEARBY:g}) measured meeting eps0 (N "
                                     f"{n_lo}: {lo:.4g} U, N {n_hi}: {hi:.4g} U), below the "
                                     f"predicted threshold times that error ({up:.4g} U x {err:.3g} = {safe:.4g} U): in "
                                     "the acoustic regime the threshold barely moves with N")
    if safe > model["c0_over_U"] * (1 + 1e-9):
        return safe, (f"the cheapest c0 that the predicted threshold c0_up = {up:.4g} U times x{err:.3g} implies, so that "
                      "it meets eps0 even where the model errs as much as it did (a c0 below the true threshold fails)")
    return safe, ("c0x, where the predicted threshold c0_up times that error lies below it: no c0 up to c0x costs "
                  "less")


#: committed scenes of a kernel and set-up whose runs all compressed more than eps0 that make a
#: guess at eps0 unsupported (one scene could be an outlier)
FLOOR_SCENES = 3


def _below_every_run(sol: dict, folder) -> str | None:
    """Why no c0 is recommended where eps0 lies below what every run of every committed scene of
    this kernel and set-up compressed (at least :data:`FLOOR_SCENES` of them), or None:
    wendland-c2 at k = 1 with the mass of rho0 compressed no less than 2.94 % in any run of its
    10 scenes (N 10 to 24, Re 1 to 100), and the 10 U rule at 1 % was given between them."""
    from .caveats import same_setup

    mine = [s for s in load_studies(folder) if same_setup(s, sol)]
    done = [r for s in mine for r in s.results if r.complete and r.stable]
    # every run failed eps0 for sure (one stopped early had passed a tolerance above eps0)
    if len(mine) < FLOOR_SCENES or not done or not all(r.fails(sol["eps0"]) for s in mine for r in s.results):
        return None
    return (f"every run of the {len(mine)} committed scenes of {sol['kernel']} with this set-up (N "
            f"{min(s.summary['layers'] for s in mine)} to {max(s.summary['layers'] for s in mine)}, Re "
            f"{min(s.re for s in mine):g} to {max(s.re for s in mine):g}) failed eps0 = {sol['eps0']:g} (the least "
            f"compression of a run that went to the end: {pct(min(r.eps_max for r in done))}), so no rule's c0 is given")


def _none_next_door(sol: dict, verdict: dict | None, rule_words: str, rule_c0_over_U: float, folder) -> str | None:
    """Why no c0 is recommended where the nearest committed case of this set-up (another scene)
    found no run meeting eps0 anywhere in a scan reaching past the rule's c0, or None."""
    if verdict is None or not verdict.get("covers", True) or verdict["this_scene"] or verdict["cheapest"] is not None:
        return None
    from .caveats import NEARBY

    study = study_of(verdict["source"], folder)
    # every run failed eps0 for sure (a run stopped early past a smaller tolerance is not judged
    # at eps0), in a scene within a factor NEARBY in N and in Re (further away it says nothing)
    if (study is None or not study.results or not all(r.fails(sol["eps0"]) for r in study.results)
            or verdict.get("scene_distance") is None or verdict["scene_distance"] > math.log(NEARBY)):
        return None
    c0s = sorted(r.c0 for r in study.results)
    if rule_c0_over_U > c0s[-1] * (1 + 1e-9):
        return None  # the rule lies above that scan: not measured next door either
    closest = verdict.get("closest")
    return (f"{nearest_case_words(verdict, 'of this set-up', verdict['source'])} found no c0 meeting eps0 = {sol['eps0']:g} in its scan, "
            f"{span(c0s[0], c0s[-1], ' U')}"
            + (f" (closest: c0 = {closest['c0_over_U']:.4g} U, max eps "
               f"{'at least ' if _stopped(study, closest) else ''}{pct(closest['eps_max'])})" if closest else "")
            + f", which holds the {rule_words}'s {rule_c0_over_U:.3g} U")


def _disordered(rec: dict, sol: dict, folder) -> dict:
    """The recommendation for a disordered start (``--jitter``): the committed seeds' answer
    (:func:`c0tool.study.disordered.disordered_answer`), or no c0 where none is committed."""
    from .disordered import disordered_answer

    eps0, U = sol["eps0"], sol["U"]
    known = rec["disordered_start"]
    rec["disordered_start"] = []  # the answer is a disordered start's: no lattice-start warning
    ans = disordered_answer(sol, folder)
    if ans is None:
        seen = [e for e in known if e["factor"]]
        what = ("" if not seen else
                f"; the committed disordered starts ({'; '.join(e['scene'] for e in seen)}) needed "
                f"{span(min(e['factor'][0] for e in seen), max(e['factor'][1] for e in seen))} times their lattice "
                f"start's c0" + (f" ({none} more seed{'s' if none != 1 else ''} found none)"
                                 if (none := sum(e['seeds'] - e['feasible'] for e in known)) else "")
                + f", and the 10 U rule met their tolerance in {sum(e['rule_10U_met'] for e in known)} of "
                f"{sum(e['seeds'] for e in known)} seeds, so neither the lattice start's c0 nor a rule is "
                "given here")
        rec.update(basis="none", source="none: no committed disordered start of this scene",
                   reason=f"no committed run of this scene from a start disordered by {sol['jitter']:g} d{what}")
        return rec
    rec.update(this_scene=True, eps_tol=ans["eps_tol"], disordered=ans, tune_command=None,
               source=(f"this scene from a start disordered by {ans['jitter']:g} d, measured in {len(ans['seeds'])} "
                       f"seed{'s' if len(ans['seeds']) != 1 else ''}: " + ", ".join(ans["sources"])),
               case={"layers": sol["layers"], "re": sol["re"], "alpha": sol["alpha"], "k": sol["k"],
                     "jitter": ans["jitter"]})
    if ans["c0_over_U"] is None:
        found = ("none found one" if not ans["feasible_seeds"] else
                 f"{ans['feasible_seeds']} of {len(ans['seeds'])} found one, at {span(*ans['range'], ' U')}")
        tops = [p["scan_top"] for p in ans["seeds"] if p["scan_top"]]
        # a scan above the committed ones' top is what can find it (the committed answers sit near their top)
        rec.update(basis="measured", reason=(f"no c0 of the committed scans met {ans['eps_tol']:g} in every seed "
                                             f"({found}; the scans reach {span(min(tops), max(tops), ' U')})"),
                   tune_command=f"{tune_command(sol, eps0)} --c0-max {2 * max(tops):.3g}")
        return rec
    c0 = ans["c0_over_U"] * U
    steps, limit = steps_here(sol, c0)
    rec.update(basis="measured", measured=True, c0_over_U=ans["c0_over_U"], c0=c0, mach=U / c0,
               eps_max=ans["eps_max"], u_err_l2=ans["u_err_l2"], steps_vs_10U=steps, dt_limit=limit,
               failed_above=ans["failed_above"])
    if ans["eps_tol"] < eps0 * (1 - 1e-9):  # the runs past the committed top were stopped early: refine at eps0
        rec["tune_command"] = tune_command(sol, eps0)
    rec["warnings"] = warnings_on(rec, sol, folder)
    return rec


def _model(sol: dict, verdict: dict | None, folder) -> dict | None:
    """The model's answer where it applies (a built-in kernel the engine runs, committed
    scenes of it, inside what the model was fitted on), else None."""
    from .model import answer

    if verdict is None or not sol.get("nu"):
        return None
    got = answer(sol, folder)
    return got if got["applies"] else None


def paper_c0_measured(c0_over_U: float | None, verdict: dict | None, eps0: float) -> dict | None:
    """The engine's measurement of the paper's c0, only when the engine ran that very c0.

    ``c0_over_U`` is the paper's c0 (34) computed as the engine's (Laplacian ``morris``, the
    engine's viscous term, as ``tune`` and ``verify`` compute it) for this scene. The
    committed case's verdict on its paper's c0 belongs to this number only when the case
    is this scene, its tolerance is eps0 and its c0 is this one (within SAME_SCENE_RTOL): then
    ``feasible``, ``eps_max``, ``u_err_l2``, ``eps_tol`` and ``source``; else None.
    """
    if c0_over_U is None or verdict is None or not verdict.get("this_scene"):
        return None
    c = (verdict.get("criteria") or {}).get("paper") or {}
    if (c.get("c0_over_U") is None or c.get("feasible") is None  # None: that tune did not run it
            # (the committed scene's own paper c0: a --nu rounded within SAME_SCENE_RTOL is that scene)
            or not math.isclose(c["c0_over_U"], c0_over_U, rel_tol=SAME_SCENE_RTOL)
            or not math.isclose(verdict["eps_tol"], eps0, rel_tol=SAME_SCENE_RTOL)):
        return None
    return {"feasible": bool(c["feasible"]), "eps_max": c.get("eps_max"), "u_err_l2": c.get("u_err_l2"),
            "eps_tol": verdict["eps_tol"], "source": verdict["source"]}
