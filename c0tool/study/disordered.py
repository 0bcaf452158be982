"""The engine's answer for a scene whose particles start disordered (``solve --jitter A``).

A disordered start is measured seed by seed: the committed study runs ``c0tool tune
--jitter A --seed S`` for several seeds of one amplitude. One c0 for the scene has to hold
for every seed measured, so the answer is the cheapest c0 of the committed scans that met
the tolerance in each seed, beside each seed's own cheapest (with their median and range,
as the engine table gives them). No single seed is the answer.

A scene without committed seeds gets no c0 here: the lattice start's c0 is not carried over
(the committed disordered starts needed about ten times it) and neither is a rule (the 10 U
rule met 1 % from none of them). Pure, apart from reading the committed studies.
"""

from __future__ import annotations

import math
import statistics

from .calibration import Study, load_studies
from .table import cell_at, every_seed, failed_above_all, failures_above

__all__ = ["seeds_of", "disordered_answer"]

#: a run of another seed this close to a seed's own cheapest (relative, in log c0) is quoted beside it
NEAR = 0.01


def seeds_of(sol: dict, folder=None) -> list[Study]:
    """The committed runs of tune of this scene (kernel, N, Re, alpha, k, mass, scheme) from a
    disordered start of amplitude ``sol["jitter"]`` (units of d), compaction against rho0 and
    bounded by its max, in seed order."""
    def same(a, b) -> bool:
        return a is not None and b is not None and math.isclose(float(a), float(b), rel_tol=1e-9)

    out = []
    for s in load_studies(folder):
        c = s.case
        if (c.get("kernel"), c.get("scheme", "summation"), c.get("mass", "rho0"), c.get("metric", "max"),
                c.get("reference", "rho0")) != (sol["kernel"], sol.get("scheme", "summation"),
                                                sol.get("mass", "rho0"), "max", "rho0"):
            continue
        if (int(c["N"]) == sol["layers"] and sol.get("re") is not None and same(s.re, sol["re"])
                and same(c["alpha"], sol["alpha"]) and same(c["k"], sol["k"]) and same(c.get("jitter"), sol["jitter"])):
            out.append(s)
    return sorted(out, key=lambda s: (int(s.case.get("seed", 0)), s.source))


def _judged_at(seeds: list[Study], eps0: float) -> float:
    """The tolerance the runs are judged at: eps0, but not above the largest committed tolerance
    (a run past it was stopped early, so its compaction at the end is not known)."""
    top = min(max(v["eps_tol"] for v in s.summary["by_tolerance"]) for s in seeds)
    return min(eps0, top)


def _criteria(seeds: list[Study], eps: float) -> dict:
    """Per criterion (``paper``, ``rule_10U``, ``morris1997``) at the tolerance the runs are
    judged at, what the seeds' runs at its c0 did: ``c0_over_U`` (the c0 tune ran for it: the
    paper's with the engine's Laplacian ``morris``), ``met_in``, ``failed_in``, ``not_run_in``
    (seed numbers) and ``eps_max`` ([lowest, highest] over the seeds whose run went to the end,
    or None; a run past the largest tolerance was stopped early). Empty where eps is not one
    of the tolerances the searches refined (the criteria's c0 depend on it)."""
    views = [next((v for v in s.summary["by_tolerance"] if math.isclose(v["eps_tol"], eps, rel_tol=1e-9)), None)
             for s in seeds]
    if any(v is None for v in views):
        return {}
    out = {}
    for name, c in (views[0].get("criteria") or {}).items():
        x = c.get("c0_over_U") if isinstance(c, dict) else None
        if x is None:
            continue
        got = {"c0_over_U": x, "met_in": [], "failed_in": [], "not_run_in": []}
        done = []
        for s in seeds:
            k = int(s.case.get("seed", 0))
            run = next((r for r in s.results if math.isclose(r.c0, x, rel_tol=1e-6)), None)
            if run is None:
                got["not_run_in"].append(k)
                continue
            got["met_in" if run.passes(eps) else "failed_in"].append(k)
            if run.complete:
                done.append(run.eps_max)
        got["eps_max"] = [min(done), max(done)] if done else None
        out[name] = got
    return out


def disordered_answer(sol: dict, folder=None) -> dict | None:
    """What the committed seeds of this disordered scene say for eps0 (None: no seed committed).

    Returns ``jitter``, ``sources``, ``eps_tol`` (what the runs were judged at: eps0, or the
    largest committed tolerance below it), ``refined`` (eps_tol is one of the tolerances the
    searches refined, not only a grid of their runs), ``seeds`` (per seed: ``source``, ``seed``,
    ``cheapest_c0_over_U`` by the engine table's rule, or None, with its ``eps_max`` and
    ``u_err_l2``, ``scan_top``, ``elsewhere``: the other seeds where that c0 ``failed_in`` or was
    ``not_run_in``, with the ``nearest`` run within 1 % of those not run (``seed, c0_over_U, met``),
    and its own ``failed_above`` span), ``feasible_seeds``, ``median_c0_over_U`` and ``range`` of
    the seeds' own cheapest, and the answer: ``c0_over_U``, the cheapest c0 run in every seed
    that met eps_tol in each (fewest steps per unit time; ties, the smaller largest compaction),
    or None, with ``eps_max`` and ``u_err_l2`` (the largest over the seeds there) and
    ``failed_above`` (:func:`c0tool.study.table.failed_above_all` over the seeds, or None) and
    ``at_scan_top`` (the answer is the top of every seed's scan: no larger c0 was run), and
    ``criteria`` (:func:`_criteria`: what the paper's c0 and the rules did in each seed).
    """
    seeds = seeds_of(sol, folder)
    if not seeds:
        return None
    eps = _judged_at(seeds, sol["eps0"])
    per = []
    for s in seeds:
        cell = cell_at(s, eps)
        per.append({"source": s.source, "seed": int(s.case.get("seed", 0)),
                    "cheapest_c0_over_U": cell["c0"] if cell["feasible"] else None,
                    "eps_max": cell.get("eps"), "u_err_l2": cell.get("u_err"),
                    "scan_top": max((r.c0 for r in s.results), default=None)})
    own = [p["cheapest_c0_over_U"] for p in per if p["cheapest_c0_over_U"] is not None]
    for p, s in zip(per, seeds):  # what each seed's own cheapest did in the other seeds
        c = p["cheapest_c0_over_U"]
        if c is None:
            continue
        at = {q["seed"]: t.result_at(c)
              for q, t in zip(per, seeds) if t is not s}
        p["elsewhere"] = {"failed_in": [k for k, x in at.items() if x is not None and not x.passes(eps)],
                          "not_run_in": [k for k, x in at.items() if x is None]}
        # the seeds' scans refine their own brackets, so a c0 one seed ran another may have run
        # a hair apart (16.68 and 16.6755 U): where it was not run, the nearest run within 1 %
        p["elsewhere"]["nearest"] = [
            {"seed": q["seed"], "c0_over_U": x.c0, "met": bool(x.passes(eps))}
            for q, t in zip(per, seeds) if t is not s and at[q["seed"]] is None
            for x in [min(t.results, key=lambda r: abs(math.log(r.c0 / c)))] if abs(math.log(x.c0 / c)) <= NEAR]
        f = failures_above(s, c, eps)
        p["failed_above"] = list(f["failed"]) if f else None
    every = every_seed(seeds, eps)
    criteria = _criteria(seeds, eps)
    out = {"jitter": float(sol["jitter"]), "sources": [s.source for s in seeds], "eps_tol": eps,
           "refined": any(math.isclose(v["eps_tol"], eps, rel_tol=1e-9) for v in seeds[0].summary["by_tolerance"]),
           "seeds": per, "feasible_seeds": len(own), "median_c0_over_U": statistics.median(own) if own else None,
           "range": [min(own), max(own)] if own else None, "c0_over_U": None, "eps_max": None, "u_err_l2": None,
           "failed_above": None, "at_scan_top": None, "criteria": criteria}
    if every is None:
        return out
    c0, runs = every
    out.update(c0_over_U=c0, eps_max=max(x.eps_max for x in runs), u_err_l2=max(x.u_err_l2 for x in runs),
               at_scan_top=all(p["scan_top"] is not None and c0 >= p["scan_top"] * (1 - 1e-9) for p in per))
    out["failed_above"] = failed_above_all(seeds, c0, eps)
    return out
