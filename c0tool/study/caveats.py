"""The warnings on a recommended c0: what a practitioner must know before typing it.

Each reads the committed study: Mach > 1; a velocity error above the tolerance, with alpha as
the lever and what the study measured at another alpha (or, for a prediction, what the
regime's scenes measured); a larger c0 that failed above the answer; an eps0 at or below the
lattice's own compaction (:mod:`c0tool.study.floor`); the density below rho0, which the
tolerance does not bound (:mod:`c0tool.study.rarefaction`); and, for a lattice start, what the
committed disordered starts needed (:func:`disordered_starts`). :func:`warnings_on` gives them
in that order. Pure, apart from reading the committed studies.
"""

from __future__ import annotations

import math

from ..engine.spec import below_lattice_floor, lattice_bounds, within_refinement
from .calibration import Study, committed_case, load_studies, plain_setup, scene_label
from .scan import MASS_WORDS, case_c0x, met_both, pct, span, steps_here, study_of, tune_command

__all__ = ["warnings_on", "disordered_starts", "failed_nearby", "growth_clause", "WHOSE"]


def _alpha_lever(case: dict, alpha: float, eps_tol: float, mass: str, folder,
                 scheme: str = "summation") -> dict | None:
    """What the committed study measured at another alpha: for this case's kernel, N, Re, k
    and mass if such a scene is committed, else for any committed pair of scenes that differ
    in alpha only (the pair named)."""
    studies = [s for s in load_studies(folder) if any(plain_setup(s, m, scheme) for m in MASS_WORDS)]

    from .table import cell_at

    def verdict_at(s):
        """The search's verdict at eps_tol where it refined it, else the cheapest of the scan's
        runs meeting it (an eps0 between or beyond the committed tolerances found no lever)."""
        v = next((v for v in s.summary["by_tolerance"] if math.isclose(v["eps_tol"], eps_tol)), None)
        if v is not None:
            return v
        c = cell_at(s, eps_tol)
        return {"cheapest": {"c0_over_U": c["c0"], "u_err_l2": c["u_err"]} if c["feasible"] else None, "runs": True}

    def key(s):
        return (s.summary["kernel"], s.summary["layers"], round(s.re, 9), s.summary["k"], s.case.get("mass", "rho0"))

    here = (case.get("kernel"), case["layers"], round(case["re"], 9), case["k"], mass)
    pairs = []
    for s in studies:
        if math.isclose(s.summary["alpha"], alpha):
            continue
        base = next((b for b in studies if key(b) == key(s) and math.isclose(b.summary["alpha"], alpha)), None)
        if base is None or verdict_at(s) is None or verdict_at(base) is None:
            continue
        # this scene's own pair first, then one of its kernel (a morris scene quoted a monaghan pair)
        pairs.append((key(s) != here, s.summary["kernel"] != case.get("kernel"), s.source, s, base))
    if not pairs:
        return None
    *_, s, base = min(pairs, key=lambda p: p[:3])
    v, vb = verdict_at(s), verdict_at(base)
    return {"source": s.source, "kernel": s.summary["kernel"], "layers": s.summary["layers"], "re": s.re,
            "alpha": s.summary["alpha"], "base_alpha": alpha, "eps_tol": eps_tol, "cheapest": v["cheapest"],
            "base_cheapest": vb["cheapest"], "this_case": key(s) == here, "k": s.summary["k"],
            "mass": s.case.get("mass", "rho0"), "from_runs": bool(v.get("runs"))}


def _error_falls_with_c0(study: Study, c0_over_U: float, eps_tol: float) -> dict | None:
    """Where the velocity error falls as c0 rises over the scan's runs meeting ``eps_tol`` from
    ``c0_over_U`` up (the least-squares slope of ln u_err on ln c0 is negative, over at least 3
    runs): ``runs``, and the ``c0`` and ``u_err`` of the one with the lowest error; else None."""
    runs = [r for r in study.results if r.c0 >= c0_over_U * (1 - 1e-9) and r.passes(eps_tol)
            and math.isfinite(r.u_err_l2) and r.u_err_l2 > 0]
    if len(runs) < 3:
        return None
    x = [math.log(r.c0) for r in runs]
    y = [math.log(r.u_err_l2) for r in runs]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxx = sum((a - mx) ** 2 for a in x)
    if sxx <= 0 or sum((a - mx) * (b - my) for a, b in zip(x, y)) >= 0:
        return None
    best = min(runs, key=lambda r: r.u_err_l2)
    return {"runs": len(runs), "c0": best.c0, "u_err": best.u_err_l2}


def _alpha_words(lever: dict | None, sol: dict, u_err_tol: float) -> str:
    """What the committed study says alpha does: "the lever" only where its other alpha met the
    velocity tolerance; otherwise the measurement, and that it did not."""
    if lever is None:
        what = "no disordered start at another alpha" if sol.get("jitter") else "no other alpha"
        return (f"A lower --alpha (now {sol['alpha']:g}) lowers alpha c0 h; {what} is committed, so "
                "measure it with c0tool tune")
    scene = f"{lever['kernel']}, N = {lever['layers']}, Re = {lever['re']:.3g}"
    # another scene's pair may differ from the asked one in k or mass too: named, lest its numbers read as this one's
    if "k" in lever and not math.isclose(lever["k"], sol["k"]):
        scene += f", k = {lever['k']:g}"
    if lever.get("mass", "rho0") != sol.get("mass", "rho0"):
        scene += f", {MASS_WORDS[lever['mass']]}"
    here = lever["cheapest"]
    there = lever["base_cheapest"]
    cheapest = ("the cheapest of its runs meeting" if lever.get("from_runs") else "its cheapest c0 meeting")
    got = (f"{cheapest} {lever['eps_tol']:g} was {here['c0_over_U']:.3g} U with a velocity error of "
           f"{pct(here['u_err_l2'])}" if here else f"no c0 of its scan met {lever['eps_tol']:g}")
    base = (f"{there['c0_over_U']:.3g} U and {pct(there['u_err_l2'])}" if there else "none feasible")
    where = "this case's scene" if lever["this_case"] else "another scene of the study"
    met = here is not None and here.get("u_err_l2") is not None and here["u_err_l2"] <= u_err_tol
    # the other alpha committed may be the larger one (asked at 0.02, the lever is the 0.1 scene)
    head = ("Alpha is the lever" if met else "A lower alpha lowers alpha c0 h" if lever["alpha"] < sol["alpha"]
            else "A higher alpha raises alpha c0 h")
    tail = "" if met or here is None else f", still above {pct(u_err_tol)}"
    return (f"{head}: the committed study at alpha = {lever['alpha']:g} ({where}: {scene}, "
            f"{lever['source']}): {got}{tail} (at alpha = {lever['base_alpha']:g}: {base})")


def _regime_cheapest(sol: dict, eps0: float, folder) -> list[tuple[Study, dict]]:
    """The cheapest feasible run (the summary's, with its tolerance ``eps_tol``) of every
    committed scene in this scene's time-step regime, with its alpha, k, mass and scheme, at
    their largest tolerance <= eps0: what a prediction there cannot measure, but they did."""
    from .calibration import _tolerance

    here = sol.get("c0x") is None
    out = []
    for s in load_studies(folder):
        if not (plain_setup(s, sol.get("mass", "rho0"), sol.get("scheme", "summation"))
                and math.isclose(s.summary["alpha"], sol["alpha"]) and math.isclose(s.summary["k"], sol["k"])):
            continue
        if (case_c0x({"k": s.summary["k"], "re": s.re, "layers": s.summary["layers"]}) is None) != here:
            continue
        v, covers = _tolerance(s, eps0)
        if covers and v["cheapest"]:
            out.append((s, dict(v["cheapest"], eps_tol=v["eps_tol"])))
    return out


def _regime_u_err(sol: dict, eps0: float, folder) -> list[tuple[str, float]]:
    """The velocity error at the cheapest feasible c0 of every committed scene in this
    scene's regime (:func:`_regime_cheapest`)."""
    return [(s.source, c["u_err_l2"]) for s, c in _regime_cheapest(sol, eps0, folder) if c.get("u_err_l2") is not None]


def _regime_eps_min(sol: dict, eps0: float, folder) -> list[tuple[float, float]]:
    """The lowest rho/rho0 - 1 of the run at the cheapest feasible c0 of every committed scene
    in this scene's regime (:func:`_regime_cheapest`), with the tolerance it met."""
    out = []
    for s, c in _regime_cheapest(sol, eps0, folder):
        run = s.result_at(c["c0_over_U"])
        if run is not None and math.isfinite(run.eps_min):
            out.append((run.eps_min, c["eps_tol"]))
    return out


def disordered_starts(eps0: float, folder=None) -> list[dict]:
    """What the committed study measured from disordered starts, beside the same scene
    started on the lattice: one entry per scene (kernel, N, Re, alpha, k, scheme, mass) with
    a disordered start, over all its amplitudes and seeds, at its largest committed
    tolerance not above eps0 (scenes with none are left out).

    Every scene ``solve`` answers for starts on the perfect lattice; a real simulation's
    particles rarely do. Each entry: ``scene`` (the lattice scene's label), ``base_source``,
    ``sources``, ``eps_tol``, ``jitters`` (the amplitudes, in d), ``seeds`` (runs of tune),
    ``feasible`` (how many found a c0 meeting eps_tol), ``cheapest`` ([min, max] over those,
    in U, or None), ``base_cheapest`` (the lattice start's, or None), ``factor`` ([min, max]
    of cheapest over base_cheapest, or None), ``rule_10U_c0`` (the 10 U rule's c0 at eps_tol, in
    U), ``rule_10U_met`` (in how many runs of tune it met eps_tol), ``none_up_to`` (the lowest
    scan top of the runs of tune that found no c0: none met eps_tol up to there; None if all did)
    and ``every_seed`` (per amplitude, the cheapest c0 that every seed ran and met, or None).
    """
    from .calibration import _tolerance

    studies = load_studies(folder)

    def scene(s: Study) -> tuple:
        m = s.summary
        return (m["kernel"], m["layers"], round(s.re, 9), m["alpha"], m["k"], s.case.get("scheme"),
                s.case.get("mass", "rho0"))

    groups: dict[tuple, list[Study]] = {}
    for s in studies:
        if s.case.get("jitter") and s.case.get("metric", "max") == "max" and s.case.get("reference", "rho0") == "rho0":
            groups.setdefault(scene(s), []).append(s)
    out = []
    for key, members in groups.items():
        base = next((b for b in studies if scene(b) == key and plain_setup(b, key[6], key[5])), None)
        # the largest committed tolerance not above eps0; below every one, the smallest (a looser
        # tolerance: what a disordered start needs at eps0 is no less, and the words say which)
        got = [(s, v) for s in members for v, _ in [_tolerance(s, eps0)]]
        if base is None or not got:
            continue
        eps_tol = min(v["eps_tol"] for _, v in got)  # one tolerance for all (the seeds share their plan)
        got = [(s, v) for s, v in got if math.isclose(v["eps_tol"], eps_tol)]
        vb = next((v for v in base.summary["by_tolerance"] if math.isclose(v["eps_tol"], eps_tol)
                   and v.get("u_err_tol") is None), None)
        if vb is None:
            continue
        cheap = [v["cheapest"]["c0_over_U"] for _, v in got if v["cheapest"]]
        b = vb["cheapest"]["c0_over_U"] if vb["cheapest"] else None
        kernel, N, re, alpha, k, scheme, mass = key
        out.append({
            "scene": scene_label(kernel, N, re, alpha=alpha, k=k, scheme=scheme, mass=mass),
            "base_source": base.source, "sources": sorted(s.source for s, _ in got), "eps_tol": eps_tol,
            "jitters": sorted({float(s.case["jitter"]) for s, _ in got}), "seeds": len(got), "feasible": len(cheap),
            "cheapest": [min(cheap), max(cheap)] if cheap else None, "base_cheapest": b,
            "factor": [min(cheap) / b, max(cheap) / b] if cheap and b else None,
            "none_up_to": min((max(r["params"]["c0"] for r in s.runs) for s, v in got if not v["cheapest"] and s.runs),
                              default=None),
            "rule_10U_c0": next((v["criteria"]["rule_10U"]["c0_over_U"] for _, v in got if "rule_10U" in v["criteria"]),
                                None),
            "rule_10U_met": sum(bool(v["criteria"].get("rule_10U", {}).get("feasible")) for _, v in got),
            "every_seed": _every_seed_by_amplitude([s for s, _ in got], eps_tol)})
    return sorted(out, key=lambda e: e["scene"])


def _every_seed_by_amplitude(seeds: list[Study], eps_tol: float) -> list[dict]:
    """Per amplitude, the cheapest c0 that every seed ran and met (:func:`c0tool.study.table.every_seed`),
    or None where no c0 met it in every seed: ``jitter``, ``seeds``, ``c0_over_U``, and ``u_err``, the
    [lowest, highest] velocity error of the seeds' runs there."""
    from .table import every_seed, u_err_span

    by: dict[float, list[Study]] = {}
    for s in seeds:
        by.setdefault(float(s.case["jitter"]), []).append(s)
    out = []
    for j, ss in sorted(by.items()):
        found = every_seed(ss, eps_tol)
        out.append({"jitter": j, "seeds": len(ss), "c0_over_U": found[0] if found else None,
                    "u_err": u_err_span(found[1]) if found else None})
    return out


def _disorder_words(entries: list[dict], here: str | None = None, eps0: float = 1.0) -> str | None:
    """The warning that the recommended c0 is a lattice start's, with what disorder measured."""
    if not entries:
        return None
    parts = []
    for e in entries:
        amps = span(100 * min(e["jitters"]), 100 * max(e["jitters"]), " % of d")
        runs = f"{e['seeds']} seed{'s' if e['seeds'] != 1 else ''}"
        if e["cheapest"] is None:
            got = f"no c0 of the scans met {e['eps_tol']:g}"
        else:
            got = (f"{'each seed' if e['seeds'] > 1 else 'its'}'s own cheapest c0 meeting {e['eps_tol']:g} was "
                   f"{span(*e['cheapest'], ' U')}")
            if e["factor"]:
                got += f", {span(*e['factor'])} times the lattice start's {e['base_cheapest']:.3g} U"
            if e["feasible"] < e["seeds"]:
                got += (f" ({e['seeds'] - e['feasible']} found none" + ("" if e["none_up_to"] is None else
                        f" up to {e['none_up_to']:.3g} U, the top of {'its' if e['seeds'] - e['feasible'] == 1 else 'their'} scan")
                        + ")")
        if any(a["seeds"] > 1 for a in e.get("every_seed", [])):
            each = [f"{a['c0_over_U']:.3g} U at {100 * a['jitter']:g} % of d"
                    + ("" if not a.get("u_err") else f" (velocity error {span(100 * a['u_err'][0], 100 * a['u_err'][1], ' %')})")
                    if a["c0_over_U"] is not None
                    else f"none at {100 * a['jitter']:g} % of d" for a in e["every_seed"] if a["seeds"] > 1]
            got += "; the cheapest that every seed of an amplitude ran and met: " + ", ".join(each)
        if e["rule_10U_c0"] is not None:
            got += (f"; the 10 U rule at {e['eps_tol']:g} (U/sqrt({e['eps_tol']:g}) = {e['rule_10U_c0']:.3g} U) met it "
                    f"in {e['rule_10U_met']} of {e['seeds']}")
        if e["eps_tol"] > eps0 * (1 + 1e-9):
            got += f" (at {e['eps_tol']:g}, the tightest tolerance committed: eps0 = {eps0:g} asks for no less)"
        parts.append(f"{e['scene']}, disordered by {amps} ({runs}): {got}")
    other = ("" if here is None or any(e["scene"] == here for e in entries) else
             f" None of these is this scene ({here}): how much more a disordered start needs here is not measured, "
             "and their factors need not carry over.")
    return ("this c0 is for particles started on the perfect lattice (solve's start without --jitter); from a "
            "disordered start the committed study measured: " + "; ".join(parts) + "." + other
            + " c0tool solve --jitter A answers from the committed seeds; c0tool tune --jitter A --seed S "
            "measures your scene from a disordered start.")


def warnings_on(rec: dict, sol: dict, folder) -> list[str]:
    """Warnings on the recommended c0 itself (not on the paper's)."""
    out = []
    c0, U = rec["c0"], sol["U"]
    if c0 is not None and c0 < U and rec["basis"] in ("measured", "model"):
        where = ("In the engine this channel met the tolerance there (measured), so it is fine for this flow; "
                 if rec["basis"] != "model" else
                 "The model predicts this channel meets the tolerance there (not measured: c0tool tune measures it); ")
        out.append(
            f"the recommended c0 = {c0 / U:.4g} U is below the flow speed U (Mach {U / c0:.3g}): the model flow is "
            "supersonic. " + where + 
            "it may not carry over to flows with pressure-driven dynamics (free surfaces, impacts, pressure "
            "waves), where Mach <= 0.1 (c0 >= 10 U) is the usual margin.")
    u = rec.get("u_err_l2")
    tol = rec["u_err_tol"]
    if u is None and rec["basis"] == "model":  # a prediction has no velocity error: say what the regime measured
        seen = [e for _, e in _regime_u_err(sol, sol["eps0"], folder)]
        if seen and max(seen) > tol:
            regime = "acoustic regime" if sol.get("c0x") is None else "viscous plateau"
            scene = {"kernel": sol["kernel"], "layers": sol["layers"], "re": sol["re"], "k": sol["k"]}
            lever = _alpha_lever(scene, sol["alpha"], sol["eps0"], sol.get("mass", "rho0"), folder,
                                 sol.get("scheme", "summation"))
            above = f"--u-err {tol:g}" if rec["u_err_tol_given"] else f"{pct(tol)} (the default without --u-err)"
            out.append(
                f"the velocity error at the predicted c0 is not measured; in the {len(seen)} committed scene(s) of the "
                f"{regime} at alpha = {sol['alpha']:g} it was {pct(min(seen))} to {pct(max(seen))} at their "
                f"cheapest c0, above {above} in {sum(e > tol for e in seen)} of them. {_alpha_words(lever, sol, tol)}; "
                "c0tool tune --u-err measures this scene.")
    if rec["basis"] == "model" and (words := _neighbour_words(rec, sol, folder)) is not None:
        out.append(words)
    if rec["basis"] in ("model", "rule") and (words := failed_nearby(rec["c0_over_U"], WHOSE[rec["basis"]], sol,
                                                                     folder)) is not None:
        out.append(words)
    if rec["basis"] == "model" and (low := _regime_eps_min(sol, sol["eps0"], folder)):
        under = [e for e, t in low if -e > t]
        if under:  # as the velocity error: what the prediction cannot measure, the regime's scenes did
            regime = "acoustic regime" if sol.get("c0x") is None else "viscous plateau"
            out.append(
                f"how far the density falls below rho0 at the predicted c0 is not measured; in the {len(low)} committed "
                f"scene(s) of the {regime} at alpha = {sol['alpha']:g} the lowest rho/rho0 - 1 at their cheapest c0 was "
                f"{pct(min(e for e, _ in low))} to {pct(max(e for e, _ in low))}, further below rho0 than their "
                f"tolerance in {len(under)} of them (the tolerance bounds max(rho/rho0 - 1) only); c0tool tune "
                "--metric abs measures this scene with |rho/rho0 - 1| bounded.")
    if u is not None and u > tol:
        h, nu = sol["k"] * sol["d"], sol["nu"]
        av = sol["alpha"] * c0 * h
        lever = None if sol.get("jitter") else _alpha_lever(  # only lattice starts are committed at another alpha
            dict(rec["case"], kernel=sol["kernel"]), sol["alpha"], rec["eps_tol"], sol.get("mass", "rho0"), folder,
            sol.get("scheme", "summation"))
        # this scene's scan, finished or not (an unfinished tune's runs measured this scene too)
        study = (study_of(rec["file"], folder) or _unfinished_of(rec["file"], folder)) if rec.get("file") else None
        both = met_both(study, rec["eps_tol"], tol) if study else None
        above = f"--u-err {tol:g}" if rec["u_err_tol_given"] else f"{pct(tol)} (the default without --u-err)"
        if both and both["c0_over_U"] * U > c0 * (1 + 1e-9):
            # a larger c0 met both: the error falls with c0 here, so it is not alpha c0 h that sets it
            steps, _ = steps_here(sol, both["c0_over_U"] * U)
            out.append(
                f"the velocity error at the recommended c0 is {pct(u)}, above {above}; a larger c0 met both "
                f"here: in the committed scan the cheapest c0 meeting both eps {rec['eps_tol']:g} and u-err {tol:g} was "
                f"{both['c0_over_U']:.4g} U (max eps {pct(both['eps_max'])}, velocity error "
                f"{pct(both['u_err_l2'])}), at {steps:.3g} x the steps per unit time of c0 = 10 U; the artificial "
                f"viscosity alpha c0 h is {av / nu:.3g} x nu at the recommended c0.")
        else:
            scan = (f"in the committed scan the cheapest c0 meeting both eps {rec['eps_tol']:g} and u-err {tol:g} was "
                    f"{both['c0_over_U']:.4g} U (max eps {pct(both['eps_max'])}, velocity error "
                    f"{pct(both['u_err_l2'])})" if both else
                    f"no c0 of the committed scan met both eps {rec['eps_tol']:g} and u-err {tol:g}") if study else ""
            # the error falling as c0, so alpha c0 h, rises over the scan's runs from this c0 up says the
            # artificial viscosity is not what sets it, and alpha is no lever to offer (monaghan N 24, Re 1:
            # 0.952 % at 10 U, alpha c0 h = 0.048 nu, 0.631 % at 25 U); a trend, not one lower run, as
            # neighbouring runs scatter (monaghan N 10, Re 100: 37.4 % at 6.61 U, 36.5 % at 7.07 U, 56 % at 17.7 U)
            lower = _error_falls_with_c0(study, c0 / U, rec["eps_tol"]) if study is not None else None
            why = ("" if lower is None else
                   f"; in this scan the velocity error fell as c0, so alpha c0 h, rose ({lower['runs']} runs meeting eps "
                   f"{rec['eps_tol']:g} from this c0 up, to {pct(lower['u_err'])} at {lower['c0']:.4g} U): the "
                   "artificial viscosity is not what sets the error here, and a lower alpha is not the lever")
            out.append(
                f"the velocity error at the recommended c0 is {pct(u)}, above {above}: the artificial viscosity "
                f"alpha c0 h = {av:.3g} is {av / nu:.3g} x nu = {nu:.3g} here"
                + (f"; {scan}" if scan else "") + (f"{why}." if lower is not None else f". {_alpha_words(lever, sol, tol)}."))
    if (f := rec.get("failed_above")) is not None:
        lo, hi = f["c0_over_U"]
        seeds = len((rec.get("disordered") or {}).get("seeds", []))
        where = f"this scene's committed scans ({seeds} seeds)" if seeds else "this scene's committed scan"
        runs = (f"the run at {lo:.3g} U" if f["runs"] == 1 else
                f"all {f['runs']} runs from {lo:.3g} to {hi:.3g} U" if f["count"] == f["runs"] else
                f"{f['count']} of the {f['runs']} runs from {lo:.3g} to {hi:.3g} U")
        if seeds:  # several scans, one band each
            runs = f"{f['count']} of their {f['runs']} runs from {lo:.3g} to {hi:.3g} U"
        if f["count"] != f["runs"]:  # the others: met it, or were stopped early below it
            unknown = f["runs"] - f["count"] - f.get("met", 0)
            runs += " (" + ", ".join(w for w in (
                f"{f['met']} met it" if f.get("met") else "",
                f"{unknown} {'was' if unknown == 1 else 'were'} stopped early before showing it" if unknown else "")
                if w) + ")"

        again = (f"; it met it again from {f['again_from']:.3g} U" + (
                 f", at a velocity error of {pct(f['again_u_err'])}" if f.get("again_u_err") is not None else "")
                 if f["again_from"] is not None else ", and no run above them met it")
        alone = ""
        study = study_of(rec["file"], folder) if rec.get("file") and not seeds else None
        if study is not None and math.isclose(f["band_top"], rec["c0_over_U"], rel_tol=1e-9):
            below = max((r for r in study.results if r.c0 < rec["c0_over_U"] * (1 - 1e-9)), key=lambda r: r.c0,
                        default=None)
            if below is not None and below.fails(rec["eps_tol"]):  # a band of one run: an island
                alone = (f" This c0 met it alone: the nearest runs below and above it, at {below.c0:.3g} U"
                         f"{' (it blew up)' if not below.stable else ''} and {lo:.3g} U, failed.")
        out.append(f"a larger c0 is not safe here: in {where}, {runs} failed eps {rec['eps_tol']:g} "
                   f"(the band holding this c0 ends between {f['band_top']:.3g} U, its last run that met it, and "
                   f"{lo:.3g} U{again}).{alone} Do not round this c0 "
                   "up; c0tool tune measures the c0 you mean to use.")
    if (words := _floor_words(rec, sol, folder)) is not None:
        out.append(words)
    if (words := _rarefaction_words(rec, sol, folder)) is not None:
        out.append(words)
    if (words := _growth_words(rec, sol, folder)) is not None:
        out.append(words)
    here = scene_label(sol["kernel"], sol["layers"], sol["re"], alpha=sol["alpha"], k=sol["k"],
                       scheme=sol.get("scheme", "summation"), mass=sol.get("mass", "rho0")) if sol.get("re") else None
    if c0 is not None and (words := _disorder_words(rec["disordered_start"], here, sol["eps0"])):
        out.append(words)
    return out


def _floor_words(rec: dict, sol: dict, folder) -> str | None:
    """Where eps0 is at or below the lattice's own compaction (a summation density from the
    lattice): what the paper's lattice says, what the committed runs reached
    (:func:`c0tool.study.floor.floor_words`), and the other particle mass where it compresses less."""
    from .floor import floor_words

    floor, eps0, mass = sol.get("eps_kinematic"), sol["eps0"], sol.get("mass", "rho0")
    if not (lattice_bounds(sol.get("scheme", "summation"), sol.get("jitter", 0.0)) and below_lattice_floor(eps0, floor)):
        return None
    text = floor_words(eps0, floor, sol["kernel"], sol["k"], MASS_WORDS[mass], mass, folder)
    other = next(m for m in MASS_WORDS if m != mass)
    other_floor = (sol.get("eps_kinematic_by_mass") or {}).get(other)
    if other_floor is not None and other_floor < eps0:
        text += f". With {MASS_WORDS[other]} the lattice compresses {pct(other_floor)}"
        ov = committed_case(sol["kernel"], sol["layers"], sol["re"], sol["alpha"], sol["k"], eps0, folder=folder,
                            mass=other, scheme=sol.get("scheme", "summation")) if sol.get("re") else None
        if ov and ov["this_scene"] and ov["covers"] and ov["cheapest"]:
            rng = min(lo for lo, _ in ov["feasible_ranges"])
            text += (f", and the engine measured this scene feasible from {rng:.3g} U, cheapest "
                     f"{ov['cheapest']['c0_over_U']:.4g} U ({ov['source']})")
        elif not (ov and ov["this_scene"]):
            text += " (this scene with it is not committed)"
    # a kernel the engine does not run (a --kernel-expr) has no tune command to measure it
    return text + ("; c0tool tune measures this scene." if not rec["this_scene"] and tune_command(sol, eps0) else ".")


def same_setup(s: Study, sol: dict) -> bool:
    """Whether a committed scene has this one's kernel, alpha, k, mass and scheme, lattice start
    (it may differ in N and Re)."""
    return (plain_setup(s, sol.get("mass", "rho0"), sol.get("scheme", "summation"))
            and s.summary["kernel"] == sol["kernel"] and math.isclose(s.summary["alpha"], sol["alpha"])
            and math.isclose(s.summary["k"], sol["k"]))


def _beside_in_n(s: Study, sol: dict) -> bool:
    """Whether a committed scene is this one but for N (:func:`same_setup`, the same Re)."""
    return (same_setup(s, sol) and math.isclose(s.re, sol["re"], rel_tol=1e-9)
            and int(s.summary["layers"]) != sol["layers"])


#: how near, as a factor, a committed scene's N (and the runs either side of a c0) must be to count
NEARBY = 2.0
#: a run this near a c0 (a factor 1.25, closer than any step of a scan's first grid) that failed,
#: with the run on the other side failing too however far: the c0 lies at the edge of a failing
#: stretch (morris N 24, Re 10 failed 1 % at 3.16 U, 2.01 %, and at 0.0221 U; the model's c0x at
#: N 22, 2.81 U, said nothing, the far side lying beyond NEARBY)
EDGE_OF_FAILING = 1.25


def _sides_in_n(sol: dict, folder, keep=lambda s: True) -> dict[bool, Study]:
    """The committed scene nearest in N below (``True``) and above (``False``) this one, among
    those :func:`_beside_in_n` and ``keep`` accept."""
    side: dict[bool, Study] = {}
    for s in load_studies(folder):
        if not (_beside_in_n(s, sol) and keep(s)):
            continue
        n, below = int(s.summary["layers"]), int(s.summary["layers"]) < sol["layers"]
        if below not in side or abs(n - sol["layers"]) < abs(int(side[below].summary["layers"]) - sol["layers"]):
            side[below] = s
    return side


def _failed_at(s: Study, c0: float, eps0: float) -> str | None:
    """How a committed scan says c0 fails eps0: its run at c0 failed for sure (and no other run
    within :func:`c0tool.engine.spec.within_refinement` of c0 met it), or its runs on
    either side of c0, each within a factor :data:`NEARBY` of it, both did (c0 lies in a stretch
    of its scan that failed), or both did and the nearer lies within :data:`EDGE_OF_FAILING` of
    it; else None."""
    runs = sorted(s.results, key=lambda r: r.c0)
    # at c0: within the bracket to which tune refines a crossing (a run at 3.157 U says how 3.136 U does);
    # where runs within it disagree, c0 lies at a crossing and no run says it failed (morris N 13, Re 100,
    # wcsph, 1 %: 11.46 U failed, 11.75 U met it, and 11.55 U was quoted as failed)
    close = [r for r in runs if within_refinement(r.c0, c0)]
    at = min(close, key=lambda r: abs(r.c0 - c0), default=None)
    if at is not None and not all(r.fails(eps0) for r in close):
        return None

    def got(r):
        return "unstable" if not r.stable or r.truncated else f"{pct(r.eps_max)}" + (
            " when stopped early" if r.stopped_early is not None else "")

    if at is not None:
        return f"its run at {at.c0:.4g} U measured {got(at)}" if at.fails(eps0) else None
    lo = next((r for r in reversed(runs) if r.c0 < c0), None)
    hi = next((r for r in runs if r.c0 > c0), None)
    # only close either side: a scan's compaction need not be monotone in c0 (morris N24 Re10 met
    # 1 % at 0.0109 U, failed from 0.022 to 6.6 U and met it from 6.83 U), so a wide gap says nothing
    if lo is None or hi is None or not (lo.fails(eps0) and hi.fails(eps0)):
        return None
    if lo.c0 >= c0 / NEARBY and hi.c0 <= c0 * NEARBY:
        return f"its runs either side, at {lo.c0:.4g} U ({got(lo)}) and {hi.c0:.4g} U ({got(hi)}), failed"
    near = min((lo, hi), key=lambda r: abs(math.log(r.c0 / c0)))
    if max(near.c0 / c0, c0 / near.c0) > EDGE_OF_FAILING:
        return None
    return (f"its run nearest it, at {near.c0:.4g} U ({100 * abs(near.c0 / c0 - 1):.0f} % {'above' if near is hi else 'below'}), "
            f"measured {got(near)}, and the next on the other side, at {(lo if near is hi else hi).c0:.4g} U, failed "
            "too (the scan did not sample between them)")


#: whose c0 a not-measured answer is, in the failed-nearby warning's words
WHOSE = {"model": "the predicted", "rule": "the rule's", "nearest": "the quoted nearest case's"}


def failed_nearby(c0: float, what: str, sol: dict, folder) -> str | None:
    """A c0 not measured in this scene (a prediction, a rule, or the nearest case's c0 quoted
    beside the rule; ``what``: whose it is, in words, :data:`WHOSE`) that the
    committed scenes next to it in N (:func:`_beside_in_n`, the nearest N on each side, within a
    factor :data:`NEARBY`) measured failing eps0 (:func:`_failed_at`): the reviewer's case was the 10 U rule's 14.1 U at morris,
    N 13, Re 100 (wcsph), 0.5 %, which failed at N = 10 and at N = 16 and was called 'not measured'."""
    eps0 = sol["eps0"]
    if c0 is None or sol.get("re") is None:
        return None
    side = _sides_in_n(sol, folder, lambda s: sol["layers"] / NEARBY <= s.summary["layers"] <= sol["layers"] * NEARBY)
    failed = [(s, how) for s in side.values() if (how := _failed_at(s, c0, eps0)) is not None]
    if not failed:
        return _failed_close(c0, what, sol, folder)
    where = "; ".join(f"N {s.summary['layers']} ({s.source}): {how}" for s, how in
                      sorted(failed, key=lambda x: x[0].summary["layers"]))
    of = ("both committed scenes" if len(failed) == 2 else "the committed scene" if len(side) == 1
          else f"1 of the {len(side)} committed scenes")
    return (f"{what} c0 = {c0:.4g} U failed eps {eps0:g} in {of} next to this N ({sol['kernel']}, "
            f"Re = {sol['re']:g}, the same set-up): {where}. It is not measured in this scene; c0tool tune "
            "measures it.")


def _failed_close(c0: float, what: str, sol: dict, folder) -> str | None:
    """The same, of the committed scenes of this set-up within a factor :data:`NEARBY` in N and
    Re together (|ln N ratio| + |ln Re ratio| <= ln NEARBY) but at another Re: the model's c0x at
    morris N 24, Re 10.05 was 3.14 U, and N 24 at Re 10 had failed 1 % at 3.16 U and every run to
    6.6 U, with no word, since the scenes next to it in N are those at its own Re."""
    from .calibration import scene_distance

    eps0 = sol["eps0"]
    close = [s for s in load_studies(folder)
             if same_setup(s, sol) and not math.isclose(s.re, sol["re"], rel_tol=1e-9)
             and scene_distance(sol["layers"], sol["re"], int(s.summary["layers"]), s.re) <= math.log(NEARBY)]
    # at the same c0 over U the two scenes differ in their time step only: the compaction it buys is close
    failed = [(s, how) for s in close if (how := _failed_at(s, c0, eps0)) is not None]
    if not failed:
        return None
    where = "; ".join(f"N {s.summary['layers']}, Re {s.re:g} ({s.source}): {how}" for s, how in failed)
    return (f"{what} c0 = {c0:.4g} U failed eps {eps0:g} in {len(failed)} of the {len(close)} committed scenes "
            f"close to this one ({sol['kernel']}, N and Re within a factor {NEARBY:g} together, the same set-up): "
            f"{where}. It is not measured in this scene; c0tool tune measures it.")


def _neighbour_words(rec: dict, sol: dict, folder) -> str | None:
    """A prediction beside the committed scenes either side of it in N (same kernel, Re, alpha,
    k, mass, scheme; lattice start), where it lies below both or above both of the cheapest c0
    of their upper feasible range at eps0 (:func:`_upper_cheapest`): within its stated error,
    but not where they are."""
    c0, eps0 = rec["c0_over_U"], sol["eps0"]
    # its runs judged at eps0 itself (a tighter committed tolerance would overstate the gap), and,
    # as the model is judged, the cheapest of the feasible range reaching the top of its scan: a
    # band below it (morris N24 Re10 met 1 % at 0.0109 U, then failed up to 6.6 U) is no neighbour's c0
    side = _sides_in_n(sol, folder, lambda s: _upper_cheapest(s, eps0) is not None)
    if len(side) < 2:
        return None
    (n_lo, lo), (n_hi, hi) = ((int(side[b].summary["layers"]), _upper_cheapest(side[b], eps0)) for b in (True, False))
    if not ((lo > c0 * (1 + 1e-9) and hi > c0 * (1 + 1e-9)) or (lo < c0 * (1 - 1e-9) and hi < c0 * (1 - 1e-9))):
        return None
    where = "below" if lo > c0 else "above"
    pred = rec.get("model_c0_over_U")
    given = (f"the predicted c0 = {c0:.4g} U" if pred is None or math.isclose(pred, c0) else
             f"the c0 given, {c0:.4g} U (the model predicted {pred:.4g} U; the first line says how the c0 given follows),")
    return (f"{given} lies {where} the cheapest c0 of the upper feasible range of both committed "
            f"scenes either side of "
            f"this N at Re = {sol['re']:g}: N {n_lo}, {lo:.4g} U (at {eps0:g}), and N {n_hi}, {hi:.4g} U (at "
            f"{eps0:g}). The model states an error up to x{rec['model_error']:.3g}, but the engine measured both "
            f"neighbours {'above' if where == 'below' else 'below'} it"
            + ("" if where == "below" else ", so a smaller c0 may meet eps0 here") + "; c0tool tune measures this scene.")


def _upper_cheapest(s: Study, eps0: float) -> float | None:
    """The cheapest c0 of a scan's feasible range that reaches its top, at eps0, as the model's
    predictions are judged (:func:`c0tool.study.model.cheapest` of that range's lowest run:
    c0x where the range starts on the plateau below it); None where no such range was met."""
    from ..core.channel import cell_reynolds
    from .model import cheapest
    from .table import bands_of

    bands = bands_of(s, eps0)
    if not bands or bands[-1][1] < max(r.c0 for r in s.results) * (1 - 1e-9):
        return None
    return cheapest(bands[-1][0], cell_reynolds(float(s.summary["nu"]), float(s.summary["k"])))


def _growth_words(rec: dict, sol: dict, folder) -> str | None:
    """Sets ``rec["growth"]`` and says it, where the measured c0's compaction, carried one more
    period at its last rise, passes eps0 (:mod:`c0tool.study.growth`)."""
    from .growth import growth

    scans = _measured_scans(rec, folder)
    if scans is None:
        return None
    got = growth(rec["c0_over_U"], sol["eps0"], scans)
    if got is None:
        return None
    rec["growth"] = got
    seeds = len(scans)
    where = f" (in {got['seeds']} of {seeds} seeds; the one closest to it shown)" if seeds > 1 else ""
    j = got["jumps"]
    jumps = ("" if j is None else
             f" In {'these scans' if seeds > 1 else 'this scan'}, {j['count']} run{'s' if j['count'] != 1 else ''} "
             f"that went to the end ({_span_u(j['c0_over_U'])}) compressed {_span_pct(j['before'])} in the earlier "
             f"periods and {_span_pct(j['after'])} in the last: the window had not settled there either.")
    return (f"the compaction at the recommended c0{where} had not settled in the window it met eps0 over: "
            f"{growth_clause(got, sol['eps0'])}. The verdict holds for the simulated time measured; a longer "
            f"simulation may need a larger c0 (c0tool tune --window P measures P periods).{jumps}")


def growth_clause(got: dict, eps0: float) -> str:
    """"its max per period was 0.0234 %, 0.0229 %, 0.344 %, and one more period at the last rise
    would reach 0.664 % (under eps0 = 0.01, but ...)": a run's growth (:func:`c0tool.study.growth.growth`'s
    ``peaks`` and ``next``) against eps0, as a measured answer's warning and a quoted c0 say it."""
    return (f"its max per period was {', '.join(pct(p) for p in got['peaks'])}, and one more period at the last "
            f"rise would reach {pct(got['next'])}"
            + (f", past eps0 = {eps0:g}" if got["next"] > eps0 else
               f" (under eps0 = {eps0:g}, but its last period compressed more than three times the earlier ones)"))


def _measured_scans(rec: dict, folder) -> list[Study] | None:
    """The committed scans a measured c0 was measured in (a disordered start's seeds, or the one
    file), or None (no measured c0, or a file not among the finished studies)."""
    if not rec["measured"] or rec["c0_over_U"] is None:
        return None
    sources = (rec["disordered"] or {}).get("sources") or [rec["file"]]
    scans = [s for s in (study_of(x, folder) or _unfinished_of(x, folder) for x in sources) if s is not None]
    return scans if len(scans) == len(sources) else None


def _unfinished_of(source: str, folder) -> Study | None:
    """The unfinished tune of this results file (its runs, no verdict), or None."""
    from .calibration import unfinished_scans

    return next((s for s in unfinished_scans(folder) if s.source == source), None)


def _span_u(v) -> str:
    return span(v[0], v[1], " U")


def _span_pct(v) -> str:
    return span(100 * v[0], 100 * v[1], " %")


def _rarefaction_words(rec: dict, sol: dict, folder) -> str | None:
    """Sets ``rec["rarefaction"]`` and says it, where the measured c0's runs fell below rho0 by
    more than eps0, the tolerance asked (:mod:`c0tool.study.rarefaction`; the committed tolerance
    the c0 met may be tighter than eps0, and the user's bound is eps0)."""
    from .rarefaction import rarefaction

    scans = _measured_scans(rec, folder)
    if scans is None:
        return None
    got = rarefaction(rec["c0_over_U"], sol["eps0"], scans,
                      u_err_tol=rec["u_err_tol"] if rec.get("u_err_tol_given") else None)
    if got is None:
        return None
    U, tol, seeds = sol["U"], sol["eps0"], len(scans)
    if got["abs"] is not None:
        got["abs"]["steps_vs_10U"] = steps_here(sol, got["abs"]["c0_over_U"] * U)[0]
    rec["rarefaction"] = got
    scan = "this scene's committed scans" if seeds > 1 else "this scene's committed scan"
    seen = f"{seeds} seeds, " if seeds > 1 else ""
    cutoff = (" The cut-off EOS (13) puts p = 0 below rho0, so no pressure resists an expansion."
              if sol.get("scheme", "summation") == "summation" else "")
    a = got["abs"]
    both = f" with the velocity error within --u-err {rec['u_err_tol']:g}" if rec.get("u_err_tol_given") else ""
    bounded = (f"bounding |rho/rho0 - 1| by {tol:g} as well (--metric abs){both}, the cheapest c0 of {scan} is "
               f"{a['c0_over_U']:.4g} U ({seen}max |eps| {pct(a['eps'])}, velocity error {pct(a['u_err_l2'])}"
               f"{' in the worst seed' if seeds > 1 else ''}, {a['steps_vs_10U']:.3g} x the steps per unit time "
               f"of c0 = 10 U)" if a is not None else
               f"no c0 of {scan} ({seen}up to {got['scan_top']:.3g} U) kept |rho/rho0 - 1| within {tol:g}{both}: "
               f"{tune_command(sol, tol) or 'c0tool tune'} --metric abs --c0-max {2 * got['scan_top']:.3g} measures "
               "whether a larger c0 does")
    return (f"the density falls below rho0 further than the tolerance at the recommended c0: min (rho/rho0 - 1) = "
            f"{pct(got['eps_min'])} over the interior particles and the window"
            f"{' (the lowest over the seeds)' if seeds > 1 else ''}, while eps {tol:g} bounds the compression only, "
            f"max(rho/rho0 - 1), as the paper measures it.{cutoff} If the expansion matters to you, {bounded}.")
