"""What the study teaches, per regime, in numbers read from the engine's c0 table.

Every figure the report's prose states about the regimes comes from here, so that a
sentence changes when the committed results do (no number is typed into a template).
"""

from __future__ import annotations

import math
from typing import Optional

from .table import SceneRow, at_bottom, u_err_span

__all__ = ["regime_lessons"]


def _range_of(values) -> Optional[list]:
    """[min, max] of the finite values, None for none."""
    values = [v for v in values if v is not None and math.isfinite(v)]
    return [min(values), max(values)] if values else None


def _cell(row: SceneRow, eps: float, u_err: Optional[float]):
    return next((c for c in row.cells if math.isclose(c.eps_tol, eps) and c.u_err_tol == u_err), None)


#: the top part of a scan whose runs say how sharp a threshold near the top is: from the scan's
#: largest criterion to its top, 1.25 x that (c0tool.engine.tune.scan_points)
TOP_OF_SCAN = 1.25


def _top_scatter(studies: list) -> Optional[dict]:
    """Over the seeds' scans, the compaction of the runs from the top / 1.25 to the top of each
    scan: its range, and whether it fell steadily with c0 in every seed (``steady``). Where a
    disordered start's answer lies near the top, this says how sharp its threshold is."""
    eps, steady, lo_c0, top = [], True, math.inf, math.inf
    for s in studies:
        runs = [r for r in s.runs if r.get("stable", True) and not r.get("stopped_early")]
        if not runs:
            continue
        t = max(r["params"]["c0"] for r in runs)
        near = sorted((r for r in runs if r["params"]["c0"] >= t / TOP_OF_SCAN * (1 - 1e-9)), key=lambda r: r["params"]["c0"])
        e = [r["eps_max"] for r in near]
        eps += e
        steady &= all(b <= a for a, b in zip(e, e[1:]))
        lo_c0, top = min(lo_c0, t / TOP_OF_SCAN), min(top, t)
    if not eps:
        return None
    return {"from": lo_c0, "top": top, "eps": [min(eps), max(eps)], "steady": steady}


def _unstable(r: SceneRow, studies: Optional[list]) -> list[float]:
    """The c0 (units U) of the scene's committed runs that blew up, ascending."""
    runs = [x for s in (studies or []) if s.source in r.sources for x in s.results]
    return sorted({x.c0 for x in runs if not x.stable})


def _answered(rows: list[SceneRow], eps: float, studies: list):
    """Each scene with a c0 meeting ``eps`` (a disordered start's: the c0 every seed met), as
    (row, that c0, its scans)."""
    for r in rows:
        c = _cell(r, eps, None)
        c0 = None if not c or not c.feasible_seeds else (c.cheapest_c0_over_U if c.seeds == 1 else c.every_seed_c0_over_U)
        if c0 is not None:
            yield r, c0, [s for s in studies if s.source in r.sources]


def _rarefaction(rows: list[SceneRow], eps: float, studies: Optional[list]) -> Optional[dict]:
    """Over every scene with a c0 meeting ``eps`` (a disordered start's: the c0 every seed met),
    how many fell below rho0 by more than eps there (:func:`c0tool.study.rarefaction.rarefaction`):
    ``scenes``, and per such scene ``scene``, ``c0``, ``eps_min``, ``abs`` (the cheapest c0 of its
    scans bounding |rho/rho0 - 1| by eps too, or None) and ``scan_top``."""
    from .rarefaction import rarefaction

    if not studies:
        return None
    out, scenes = [], 0
    for r, c0, scans in _answered(rows, eps, studies):
        scenes += 1
        got = rarefaction(c0, eps, scans)
        if got is not None:
            out.append({"scene": r.label, "c0": c0, "eps_min": got["eps_min"], "scan_top": got["scan_top"],
                        "abs": got["abs"]["c0_over_U"] if got["abs"] else None,
                        "abs_u_err": got["abs"]["u_err_l2"] if got["abs"] else None})
    return {"scenes": scenes, "rarefied": out}


def _growth(rows: list[SceneRow], eps: float, studies: Optional[list]) -> Optional[dict]:
    """Over every scene with a c0 meeting ``eps`` (a disordered start's: the c0 every seed met),
    where the compaction there had not settled in the window (:func:`c0tool.study.growth.growth`):
    ``scenes``, and per such scene ``scene``, ``c0``, ``peaks``, ``next`` and ``jumps``."""
    from .growth import growth

    if not studies:
        return None
    out, scenes = [], 0
    for r, c0, scans in _answered(rows, eps, studies):
        scenes += 1
        got = growth(c0, eps, scans)
        if got is not None:
            out.append({"scene": r.label, "c0": c0, "peaks": got["peaks"], "next": got["next"], "jumps": got["jumps"]})
    return {"scenes": scenes, "rising": out}


def regime_lessons(rows: list[SceneRow], eps: float = 0.01, u_err: float = 0.01,
                   paper: Optional[dict] = None, studies: Optional[list] = None) -> dict:
    """Per regime (``plateau``, ``acoustic``) over the ideal scenes (summation, lattice start,
    mass rho0) at the tolerance ``eps``: how many scenes, how many met it, the cheapest c0
    against c0x, its cost against 10 U and the velocity error there, which met ``u_err`` too;
    and the variants (alpha, disordered start, PySPH's ``wcsph`` scheme) beside their ideal scene. ``paper`` maps a
    scene to its paper's c0 (units U), for how far below the smallest feasible c0 it lay; with
    ``studies`` (the committed ones), each disordered start also gets ``top`` (:func:`_top_scatter`),
    and ``rarefaction`` says where the density fell below rho0 by more than eps (:func:`_rarefaction`),
    ``growth`` where the compaction there had not settled in the window (:func:`_growth`),
    ``floor`` what the runs compressed against their lattice's own compaction
    (:func:`c0tool.study.floor.below_floor`, with wendland-c2 at k = 1 and the mass of (11) as
    ``same``: the kernel whose lattice compresses more than every tolerance)."""
    out = {"eps": eps, "u_err": u_err, "regimes": {}, "alpha": [], "jitter": [], "scheme": []}
    ideal = [r for r in rows if r.scheme == "summation" and not r.jitter and r.mass == "rho0"
             and math.isclose(r.alpha, 0.1) and math.isclose(r.k, 1.0)]
    for name in ("plateau", "acoustic"):
        rs = [r for r in ideal if r.regime == name]
        cells = [(r, _cell(r, eps, None)) for r in rs]
        met = [(r, c) for r, c in cells if c and c.feasible]
        both = [(r, _cell(r, eps, u_err)) for r in rs]
        at_c0x = [r.scene for r, c in met if r.c0x and math.isclose(c.cheapest_c0_over_U, r.c0x, rel_tol=1e-6)]
        ratio, paper_met, paper_rising, paper_gap = [], [], [], []
        for r, c in met:
            p = (paper or {}).get(r.scene)
            if p and c.smallest_c0_over_U and r.searched_below:
                if at_bottom(r, c):  # feasible at the lowest run: did the paper's c0 above it meet it too?
                    if p >= c.smallest_c0_over_U:
                        scan = next((x for x in (studies or []) if x.source in r.sources), None)
                        res = scan.result_at(p) if scan is not None else None
                        if res is not None and res.fails(eps):  # a band at the bottom, the paper's c0 outside it
                            paper_gap.append({"scene": r.label, "bottom": c.smallest_c0_over_U, "paper": p,
                                              "eps_paper": res.eps_max})
                            continue
                        paper_met.append(r.label)
                        run = scan.run_at(p) if scan is not None else None
                        peaks = (run or {}).get("eps_max_by_period") or []
                        if len(peaks) > 1 and peaks[-1] > peaks[0]:  # met over the window, but still rising
                            paper_rising.append({"scene": r.label, "peaks": [peaks[0], peaks[-1]], "periods": len(peaks)})
                else:
                    ratio.append(c.smallest_c0_over_U / p)
        out["regimes"][name] = {
            "scenes": len(rs), "met": len(met), "none": [r.scene for r, c in cells if not (c and c.feasible)],
            "cheapest": _range_of(c.cheapest_c0_over_U for _, c in met),
            "cheapest_over_c0x": _range_of(c.cheapest_c0_over_U / r.c0x for r, c in met if r.c0x),
            "at_c0x": len(at_c0x),
            "cost_vs_10U": _range_of(c.cost_vs_10U for _, c in met),
            "u_err": _range_of(c.u_err_at for _, c in met),
            "met_both": len([1 for _, c in both if c and c.feasible]),
            "smallest_over_paper": _range_of(ratio),
            "paper_met": paper_met,
            "paper_rising": paper_rising,
            "paper_gap": paper_gap,
        }
    for r in rows:
        if r.mass != "rho0" or not math.isclose(r.k, 1.0) or (r.scheme != "summation" and (
                r.jitter or not math.isclose(r.alpha, 0.1))):
            continue
        base = next((b for b in ideal if (b.kernel, b.N, b.re) == (r.kernel, r.N, r.re)), None)
        # a WCSPH scene is a lesson with or without its summation scene (which may not be committed yet)
        if (base is None and r.scheme == "summation") or r is base:
            continue
        mine, theirs = _cell(r, eps, None), (_cell(base, eps, None) if base is not None else None)
        entry = {"scene": r.label, "base": base.label if base is not None else None,
                 "cheapest": mine.cheapest_c0_over_U if mine and mine.feasible_seeds else None,
                 "range": list(mine.cheapest_range) if mine and mine.cheapest_range else None,
                 "seeds": mine.seeds if mine else 0, "feasible_seeds": mine.feasible_seeds if mine else 0,
                 "u_err": mine.u_err_at if mine else None,
                 "failed_above": list(mine.failed_above) if mine and mine.failed_above else None,
                 "every_seed": mine.every_seed_c0_over_U if mine else None,
                 "base_cheapest": theirs.cheapest_c0_over_U if theirs and theirs.feasible else None,
                 "base_u_err": theirs.u_err_at if theirs and theirs.feasible else None,
                 "unstable": _unstable(r, studies)}
        if r.scheme != "summation":  # PySPH's WCSPHScheme beside the paper's summation density
            out["scheme"].append({**entry, "scheme": r.scheme, "regime": r.regime})
        elif not math.isclose(r.alpha, 0.1) and not r.jitter:
            out["alpha"].append({**entry, "alpha": r.alpha})
        elif r.jitter and math.isclose(r.alpha, 0.1):
            seeds = [x for x in (studies or []) if x.source in r.sources]
            at = [x.result_at(entry["every_seed"]) for x in seeds] if entry["every_seed"] else []
            out["jitter"].append({**entry, "jitter": r.jitter, "top": _top_scatter(seeds) if seeds else None,
                                  "every_seed_u_err": u_err_span(at)})
    out["rarefaction"] = _rarefaction(rows, eps, studies)
    out["growth"] = _growth(rows, eps, studies)
    if studies:  # the lattice's own compaction against the runs: over the study, and wendland-c2's
        from .floor import below_floor

        out["floor"] = below_floor("wendland-c2", 1.0, "rho0", studies=studies)
    return out
