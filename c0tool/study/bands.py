"""Where the committed scenes of a kernel and alpha met a tolerance, and what their bands share.

At alpha = 0.02, Re = 100 the feasible c0 lie in bands that move with N (morris: N 16 met 1 %
from 0.019 U, N 10 not below 0.0349 U), so a nearest case's cheapest c0 may lie outside what
its neighbours met. :func:`in_shared_band` gives the run of the case that lies inside every
band (the c0 ``solve`` quotes beside the rule). Only scenes of the asking scene's time-step
regime count. Pure, apart from reading the committed studies.
"""

from __future__ import annotations

import math

from .calibration import load_studies, plain_setup
from .scan import case_c0x, larger_failed, span, steps_here, study_of

__all__ = ["band_scenes", "in_bands", "in_shared_band"]


def band_scenes(sol: dict, eps_tol: float, folder, every: bool = False) -> tuple[list[tuple], list[tuple]]:
    """Every committed lattice scene of this kernel, alpha, k, mass and scheme, in this scene's time-step
    regime (a band is not carried across regimes, as no answer is), whose cheapest at eps_tol
    lies in a band (runs above it failed), in order of N and Re, each as (N, Re, bands, words, study),
    the words 'N 10, Re 100: 0.0532 to 0.0834 U (velocity error 2.4 to 3.1 %) and 10.9 to 17.7 U
    (...)'; and what their bands share (the c0 inside a band of each), as (lowest, highest) in U.
    ``every``: every scene with a feasible c0 counts, one feasible range being one band."""
    from .table import bands_of, cell_at, failures_above

    out = []
    for s in load_studies(folder):
        c = s.case
        if (not plain_setup(s, sol.get("mass", "rho0"), sol.get("scheme", "summation")) or c["kernel"] != sol["kernel"]
                or not math.isclose(c["alpha"], sol["alpha"]) or not math.isclose(c["k"], sol["k"])
                or (case_c0x({"k": c["k"], "re": s.re, "layers": int(c["N"])}) is None) != (sol.get("c0x") is None)):
            continue
        cell = cell_at(s, eps_tol)
        if not cell["feasible"] or (not every and failures_above(s, cell["c0"], eps_tol) is None):
            continue
        bands = bands_of(s, eps_tol)
        top = max(r.c0 for r in s.results)
        words = []
        for lo, hi in bands:
            u = [r.u_err_l2 for r in s.results if lo <= r.c0 <= hi and math.isfinite(r.u_err_l2)]
            notes = (["the top of its scan"] if hi >= top * (1 - 1e-9) else []) + (
                [f"velocity error {span(100 * min(u), 100 * max(u), ' %')}"] if u else [])
            words.append(span(lo, hi, " U") + (f" ({'; '.join(notes)})" if notes else ""))
        out.append((int(c["N"]), s.re, bands, f"N {int(c['N'])}, Re {s.re:.3g}: " + " and ".join(words), s))
    out.sort(key=lambda o: (o[0], o[1]))
    shared = out[0][2] if out else []
    for entry in out[1:]:  # the c0 inside a band of every scene: intersect the band sets
        shared = [(max(a, c), min(b, d)) for a, b in shared for c, d in entry[2] if max(a, c) <= min(b, d)]
    return out, shared


def in_bands(c0_over_U: float, bands) -> bool:
    """Whether c0 lies in one of the (lowest, highest) bands, ends included (to rounding)."""
    return any(a * (1 - 1e-9) <= c0_over_U <= b * (1 + 1e-9) for a, b in bands)


def in_shared_band(sol: dict, verdict: dict, best: dict, folder) -> dict | None:
    """Where the nearest case's answer lies in a band (runs above it failed) and two or more
    committed scenes of this kernel and alpha met the tolerance: the bands move from scene to scene,
    so the case's cheapest may lie where a neighbour failed (morris, alpha 0.02, Re 100: N 16 met
    1 % from 0.019 U, N 10 not below 0.0349 U). Then the answer is the run of the case's scan,
    cheapest in this scene's time step, that lies in a band of every one of them: measured in the
    case named, and inside what every neighbour met. None where the case's cheapest already lies
    there. Where the bands share nothing the case ran (morris at alpha 0.1, 1 %: N 24, Re 1 met it
    from 17.8 U, above the top of N 24, Re 10's scan), the case's cheapest run in its range reaching
    the top of its scan (``top_range``): a band below it is carried nowhere, and the scenes whose
    bands leave out the run quoted are named (``outside``, their band words). None where the
    case's cheapest already lies in that range, or where the case's last feasible range does not
    reach the top of its scan (its top run failed): then the case's cheapest is quoted as it is."""
    study = study_of(verdict["source"], folder)
    if study is None or larger_failed(study, best["c0_over_U"], verdict["eps_tol"]) is None:
        return None
    # this scene's regime only; every scene with a feasible c0 counts, so that a band one scene
    # alone met (morris N24 Re10 met 1 % at 0.0109 U, its runs from 0.0155 to 6.6 U failed) is
    # not carried to its neighbours, whose feasible c0 all lie higher
    scenes, shared = band_scenes(sol, verdict["eps_tol"], folder, every=True)
    if len(scenes) < 2:
        return None
    if in_bands(best["c0_over_U"], shared):
        return None
    reference, metric = study.case.get("reference", "rho0"), study.case.get("metric", "max")

    def passing_in(bands):
        return [r for r in study.results if in_bands(r.c0, bands)
                and r.passes(verdict["eps_tol"], reference=reference, metric=metric)]

    ok, top_range = passing_in(shared), None
    if not ok:
        from .table import bands_of

        own = bands_of(study, verdict["eps_tol"], metric=metric)
        top = max(r.c0 for r in study.results)
        if not own or own[-1][1] < top * (1 - 1e-9) or in_bands(best["c0_over_U"], own[-1:]):
            return None
        top_range = own[-1]
        ok = passing_in([top_range])
    r = min(ok, key=lambda r: (steps_here(sol, r.c0 * sol["U"])[0], r.c0))
    return {"c0_over_U": r.c0, "eps_max": r.compaction(reference, metric), "u_err_l2": r.u_err_l2,
            "shared": [[a, b] for a, b in shared], "top_range": None if top_range is None else list(top_range),
            "scenes": [f"N {o[0]}, Re {o[1]:.3g}" for o in scenes],
            "outside": [o[3] for o in scenes if not in_bands(r.c0, o[2])]}
