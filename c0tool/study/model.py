"""A prediction between committed scenes: the lower end of the upper feasible range of c0.

What it predicts. In every measured ideal scene the c0 that meet a compaction tolerance
eps include a range reaching the top of the scan; its lower end c0_up is where a larger
c0 stops mattering for the compaction. Fitted on the committed ideal scenes (summation
scheme, lattice start, mass from rho0, alpha = 0.1, k = 1) in the scene's dimensionless
variables, with eps_kin the layer's kinematic compaction (the lattice alone, the
c0 -> infinity limit) and Re_h = U h / nu:

    c0_up = max( f (2 U / N) (eps - eps_kin)^(-beta),  g_kernel U / sqrt(eps - eps_kin) if Re_h > 2 )

The first term is the row-sliding speed 2U/N over the compaction margin, the second the
acoustic (Mach) bound that appears where the viscous limit no longer binds. Its constant
is the kernel's own: one g for every kernel left morris's acoustic scenes 3 to 15 % below
their measured c0_up and monaghan's above (a leave-one-scene-out error of x1.44 on the 6
acoustic scenes, x1.29 with a g per kernel), so a kernel with no committed acoustic
scene gets no acoustic answer. The
cheapest feasible c0 follows from the time-step rule: max(c0_up, c0x) on the viscous
plateau (every c0 <= c0x costs the same), c0_up where the acoustic limit binds.

What it cannot see. Feasible bands below c0_up (at Re = 100, alpha = 0.02 a band near
0.05 U met 1 %, 200 times below c0_up), the effect of alpha (alpha c0 h) and of a
disordered start, another scheme, k != 1, and the velocity error. Outside what it was
fitted on it refuses (:func:`applies`), and its error is measured by leaving one scene
out (:func:`leave_one_out`), never assumed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import numpy as np

from ..core.channel import cell_reynolds, viscosity
from ..core.timestep import RE_H_PLATEAU, crossover_over_U
from .calibration import Study

__all__ = ["Point", "Fit", "points", "fit", "leave_one_out", "kinematic", "applies", "regime", "cheapest",
           "model_summary", "out_of_sample", "bands_below", "MODEL_FORMULA"]

MODEL_FORMULA = "c0_up = max(f (2U/N) (eps - eps_kin)^-beta, g_kernel U/sqrt(eps - eps_kin) where Re_h > 2)"
#: Re_h = U h / nu above which the acoustic term applies (the plateau ends near Re_h = 2)
RE_H_ACOUSTIC = RE_H_PLATEAU


@dataclass(frozen=True)
class Point:
    """One measured c0_up: a scene (its file) at one tolerance."""

    source: str
    kernel: str
    N: int
    Re_h: float
    eps: float
    eps_kin: float
    c0_up: float


@lru_cache(maxsize=None)
def kinematic(kernel: str, N: int, k: float = 1.0) -> float:
    """eps_kin: the largest eps_rho over a period on the reference layer (the lattice alone)."""
    from ..core.compaction import layer_stats
    from ..core.kernels import get_kernel
    from ..core.solve import default_layer

    K = get_kernel(kernel)
    n, _ = default_layer(K, N, k)
    return float(layer_stats(K, n, N, float(k)).eps_max)


def _ideal_default(study: Study) -> bool:
    c = study.case
    return (study.ideal and math.isclose(float(c.get("alpha", 0.1)), 0.1)
            and math.isclose(float(c.get("k", 1.0)), 1.0))


def points(studies: list[Study]) -> list[Point]:
    """The measured c0_up of every ideal default scene and tolerance (where it exists).

    Where the feasible range reaching the top starts at the lowest c0 the search ran, c0_up
    is not measured, only bounded above (every c0 of the scan met the tolerance): such a
    point is left out, not fitted as if it were a threshold."""
    out = []
    for s in studies:
        if not _ideal_default(s):
            continue
        summ = s.summary
        top = max(r["c0_over_U"] for r in summ["runs"])
        bottom = min(r["c0_over_U"] for r in summ["runs"])
        eps_kin = kinematic(summ["kernel"], int(summ["layers"]), float(summ["k"]))
        for tol in summ["by_tolerance"]:
            ranges = tol["feasible_ranges"]
            if not ranges or ranges[-1][1] < top * (1 - 1e-9) or tol["eps_tol"] <= eps_kin:
                continue
            if ranges[-1][0] <= bottom * (1 + 1e-9):  # the bottom of the scan: a bound, no threshold
                continue
            Re_h = cell_reynolds(float(summ["nu"]), float(summ["k"]))
            out.append(Point(s.source, summ["kernel"], int(summ["layers"]), Re_h,
                             float(tol["eps_tol"]), eps_kin, float(ranges[-1][0])))
    return out


@dataclass(frozen=True)
class Fit:
    """Fitted constants and the scenes they were fitted on."""

    f: float
    beta: float
    #: the acoustic term's constant per kernel: ((kernel, g), ...), the kernels with an acoustic scene
    g: tuple
    sources: tuple
    N_range: tuple
    Re_h_range: tuple
    kernels: tuple
    eps_range: tuple = (0.0, 1.0)
    #: per regime, the N and Re_h its scenes span: the model answers inside a regime's own
    #: span only (an acoustic scene at N = 16 is not inside acoustic scenes all at N = 10)
    regime_spans: tuple = ()  # ((regime, N_lo, N_hi, Re_h_lo, Re_h_hi), ...)

    def g_of(self, kernel: str) -> Optional[float]:
        """The kernel's acoustic constant, None where no acoustic scene of it was fitted."""
        return dict(self.g).get(kernel)

    def predict(self, N: int, Re_h: float, eps: float, eps_kin: float, kernel: str) -> Optional[float]:
        """c0_up / U, or None in the acoustic regime for a kernel without a fitted g."""
        margin = eps - eps_kin
        sliding = self.f * (2.0 / N) * margin ** (-self.beta)
        if Re_h <= RE_H_ACOUSTIC:
            return sliding
        g = self.g_of(kernel)
        return None if g is None else max(sliding, g / math.sqrt(margin))


def fit(pts: list[Point], beta_min: Optional[float] = 0.0) -> Fit:
    """Least squares in log c0 over the points (scipy), from a few starts (the max() is kinked),
    with beta >= ``beta_min`` (0; None: unbounded, what the report quotes beside a fit at its bound)."""
    from scipy.optimize import least_squares

    if len({p.source for p in pts}) < 2:
        from ..core.errors import InputError

        raise InputError("the model needs measured scenes from at least two files")
    N = np.array([p.N for p in pts], float)
    Re_h = np.array([p.Re_h for p in pts], float)
    margin = np.array([p.eps - p.eps_kin for p in pts], float)
    y = np.log([p.c0_up for p in pts])
    acoustic = Re_h > RE_H_ACOUSTIC
    # one acoustic constant per kernel measured there; a point's column picks its kernel's
    loud = sorted({p.kernel for p, a in zip(pts, acoustic) if a})
    which = np.array([loud.index(p.kernel) if a else 0 for p, a in zip(pts, acoustic)], int)

    def residual(x):
        log_f, beta, log_g = x[0], x[1], np.asarray(x[2:])
        sliding = log_f + np.log(2.0 / N) - beta * np.log(margin)
        if not loud:
            return sliding - y
        mach = np.where(acoustic, log_g[which] - 0.5 * np.log(margin), -np.inf)
        return np.maximum(sliding, mach) - y

    # beta >= 0: the c0 meeting a tolerance meet every looser one, so c0_up never rises with
    # eps. Unbounded, one scene whose threshold the sliding term cannot see (morris N 24,
    # Re 1: c0_up 17.8 U at 1 %) turned beta to -0.37 and raised every plateau prediction
    best = None
    lower = [-np.inf, -np.inf if beta_min is None else beta_min] + [-np.inf] * len(loud)
    for start in ((0.0, 1.0, 0.0), (-3.0, 1.5, -1.0), (2.0, 0.5, 1.0)):
        res = least_squares(residual, [start[0], start[1]] + [start[2]] * len(loud), bounds=(lower, np.inf))
        if best is None or res.cost < best.cost:
            best = res
    log_f, beta = best.x[0], best.x[1]
    return Fit(f=math.exp(log_f), beta=float(beta), g=tuple((k, math.exp(v)) for k, v in zip(loud, best.x[2:])),
               sources=tuple(sorted({p.source for p in pts})), N_range=(int(N.min()), int(N.max())),
               Re_h_range=(float(Re_h.min()), float(Re_h.max())), kernels=tuple(sorted({p.kernel for p in pts})),
               eps_range=(min(p.eps for p in pts), max(p.eps for p in pts)),
               regime_spans=tuple((name, min(p.N for p in rp), max(p.N for p in rp), min(p.Re_h for p in rp),
                                   max(p.Re_h for p in rp))
                                  for name in ("plateau", "acoustic")
                                  for rp in [[p for p in pts if regime(p.Re_h) == name]] if rp))


def regime(Re_h: float) -> str:
    """``plateau`` where the viscous limit binds up to c0x = 2 nu/h - U > 0 (Re_h < 2), else ``acoustic``."""
    return "plateau" if Re_h < RE_H_ACOUSTIC else "acoustic"


def cheapest(c0_up: float, Re_h: float) -> float:
    """The cheapest feasible c0 that c0_up implies by the time-step rule: on the plateau no
    c0 below c0x = 2 nu/h - U = 2/Re_h - 1 (units U) costs less, so max(c0_up, c0x)."""
    c0x = crossover_over_U(Re_h)
    return c0_up if c0x is None else max(c0_up, c0x)


def _factor(pred: float, measured: float) -> float:
    return math.exp(abs(math.log(pred / measured)))


def leave_one_out(pts: list[Point]) -> dict:
    """Each scene predicted by the fit on the others, per point the factor
    exp|log(pred/measured)| of c0_up and of the cheapest c0 it implies, and per regime
    the median and worst factor of the cheapest over the scenes left out (the model's
    stated error). A regime with fewer than two scenes has no stated error: the model
    does not answer there."""
    rows = []
    for source in sorted({p.source for p in pts}):
        train = [p for p in pts if p.source != source]
        if len({p.source for p in train}) < 2:
            continue
        m = fit(train)
        for p in (p for p in pts if p.source == source):
            pred = m.predict(p.N, p.Re_h, p.eps, p.eps_kin, p.kernel)
            if pred is None:
                continue  # no other acoustic scene of its kernel: the model would refuse it
            rows.append({"source": source, "regime": regime(p.Re_h), "eps": p.eps, "measured": p.c0_up,
                         "predicted": pred, "factor": _factor(pred, p.c0_up),
                         "cheapest_factor": _factor(cheapest(pred, p.Re_h), cheapest(p.c0_up, p.Re_h))})
    by_regime = {}
    for name in ("plateau", "acoustic"):
        scenes = {p.source for p in pts if regime(p.Re_h) == name}
        vals = [r["cheapest_factor"] for r in rows if r["regime"] == name]
        ok = len(scenes) >= 2 and vals
        by_regime[name] = {"scenes": len(scenes),
                           "median_factor": float(np.median(vals)) if ok else None,
                           "worst_factor": max(vals) if ok else None}
    values = [r["factor"] for r in rows]
    return {"points": rows, "c0_up_median_factor": float(np.median(values)) if values else None,
            "c0_up_worst_factor": max(values) if values else None, "by_regime": by_regime}


def applies(model: Fit, *, kernel: str, N: int, Re_h: float, alpha: float, k: float, scheme: str,
            jitter: float, mass: str, eps: float, eps_kin: float) -> Optional[str]:
    """None if the model may answer for this scene, else the reason it may not (one line)."""
    if scheme != "summation" or jitter or mass != "rho0":
        return "the model is fitted on the ideal set-up only (summation scheme, lattice start, mass from rho0)"
    if not math.isclose(alpha, 0.1) or not math.isclose(k, 1.0):
        return "the model is fitted at alpha = 0.1 and k = 1 only (it cannot see alpha c0 h)"
    if kernel not in model.kernels:
        return f"no committed scene of {kernel} in the model"
    if regime(Re_h) == "acoustic" and model.g_of(kernel) is None:
        return f"no committed scene of {kernel} in the acoustic regime in the model"
    if not model.N_range[0] <= N <= model.N_range[1]:
        return f"N = {N} is outside the fitted N = {model.N_range[0]}..{model.N_range[1]}"
    lo, hi = model.Re_h_range
    if not lo * (1 - 1e-9) <= Re_h <= hi * (1 + 1e-9):
        return f"Re_h = {Re_h:.3g} is outside the fitted {lo:.3g}..{hi:.3g}"
    span = next((sp for sp in model.regime_spans if sp[0] == regime(Re_h)), None)
    if model.regime_spans and span is None:
        return f"no committed scene in the {regime(Re_h)} regime"
    if span is not None:
        name, n_lo, n_hi, r_lo, r_hi = span
        if not (n_lo <= N <= n_hi and r_lo * (1 - 1e-9) <= Re_h <= r_hi * (1 + 1e-9)):
            return (f"N = {N}, Re_h = {Re_h:.3g} is outside the {name} regime's fitted N = {n_lo}..{n_hi}, "
                    f"Re_h = {r_lo:.3g}..{r_hi:.3g}")
    if eps <= eps_kin:
        return f"eps = {eps:g} is not above the lattice's own compaction {eps_kin:.4g}"
    if not model.eps_range[0] * (1 - 1e-9) <= eps <= model.eps_range[1] * (1 + 1e-9):
        return f"eps = {eps:g} is outside the fitted tolerances {model.eps_range[0]:g}..{model.eps_range[1]:g}"
    return None


def _fitted(pts: list[Point]) -> tuple[Fit, dict]:
    """The fit on every point and its leave-one-out errors, cached on disk by the points
    themselves (so that a warm ``solve`` needs no scipy; new results give a new key), and
    in this process (a caller that solves many scenes fits once)."""
    return _fitted_memo(tuple(pts))


@lru_cache(maxsize=4)
def _fitted_memo(pts: tuple) -> tuple[Fit, dict]:
    from ..core import cache

    key = {"formula": MODEL_FORMULA, "layout": 5, "points": [[p.source, p.kernel, p.N, p.Re_h, p.eps, p.eps_kin, p.c0_up]
                                                 for p in pts]}
    hit = cache.load("model", key)
    if hit is not None:
        f = hit["fit"]
        return Fit(f["f"], f["beta"], tuple(tuple(x) for x in f["g"]), tuple(f["sources"]), tuple(f["N_range"]), tuple(f["Re_h_range"]),
                   tuple(f["kernels"]), tuple(f["eps_range"]), tuple(tuple(x) for x in f["regime_spans"])), hit["loo"]
    m, loo = fit(list(pts)), leave_one_out(list(pts))
    cache.store("model", key, {"fit": {"f": m.f, "beta": m.beta, "g": [list(x) for x in m.g], "sources": list(m.sources),
                                       "N_range": list(m.N_range), "Re_h_range": list(m.Re_h_range),
                                       "kernels": list(m.kernels), "eps_range": list(m.eps_range),
                                       "regime_spans": [list(x) for x in m.regime_spans]},
                                "loo": loo})
    # as a cache hit returns it (JSON, keys sorted), so that the report's JSON is the same
    # byte for byte whether or not the fit came from the cache
    return m, json.loads(json.dumps(loo, sort_keys=True))


def _points_of(folder) -> tuple:
    """The points of the tune results in ``folder`` (default: as load_studies finds it),
    read again only when the folder's files change."""
    from .calibration import folder_stamps

    return _points_memo(*folder_stamps(folder))


@lru_cache(maxsize=8)
def _points_memo(where: str, stamp: tuple) -> tuple:
    return tuple(points(load_studies_for_model(where)))


def answer(sol: dict, folder=None) -> dict:
    """The model's cheapest c0 for the scene ``solve`` solved, or why it does not answer.

    Returns ``applies`` (bool), ``reason`` (None when it applies), and where it applies
    ``c0_over_U`` (the cheapest feasible c0 it implies, the prediction), ``c0_safe_over_U``
    (the cheapest c0 implied by c0_up times the stated error: the c0 to use, since a c0 below
    the true c0_up fails eps), ``c0_up``, ``regime``,
    ``model_error`` (the worst leave-one-scene-out factor of the cheapest in that regime),
    ``median_error``, ``scenes`` (the committed scenes it was fitted on) and ``formula``.
    """
    pts = list(_points_of(folder))
    out = {"applies": False, "reason": None, "formula": MODEL_FORMULA}
    if len({p.source for p in pts}) < 2:
        out["reason"] = "fewer than two committed ideal scenes to fit the model on"
        return out
    m, loo = _fitted(pts)
    Re_h = cell_reynolds(sol["nu"], sol["k"], sol["d"], sol["U"])
    eps_kin = kinematic(sol["kernel"], int(sol["layers"]), float(sol["k"])) if sol["kernel"] in m.kernels else 0.0
    why = applies(m, kernel=sol["kernel"], N=int(sol["layers"]), Re_h=Re_h, alpha=sol["alpha"], k=sol["k"],
                  scheme=sol.get("scheme", "summation"), jitter=0.0, mass=sol.get("mass", "rho0"), eps=sol["eps0"], eps_kin=eps_kin)
    name = regime(Re_h)
    err = loo["by_regime"][name]
    if why is None and err["worst_factor"] is None:
        why = (f"the {name} regime has {err['scenes']} committed scene(s): too few to measure the model's error "
               "there, so it does not answer")
    if why is not None:
        out["reason"] = why
        return out
    c0_up = m.predict(int(sol["layers"]), Re_h, sol["eps0"], eps_kin, sol["kernel"])
    # the c0 to use: the prediction is a central one, below the measured c0_up in about half the
    # scenes left out, and a c0 below a scene's c0_up fails eps there. So the threshold is raised
    # by the stated error, then the time-step rule applies: in the acoustic regime that is the
    # prediction times the error; on the plateau, where every c0 up to c0x costs the same step,
    # mostly c0x still (scaling c0x itself would only add cost: c0x met eps in 12 of the 15
    # plateau predictions frozen before their scenes ran)
    out.update(applies=True, c0_up=c0_up, c0_over_U=cheapest(c0_up, Re_h),
               c0_safe_over_U=cheapest(c0_up * err["worst_factor"], Re_h), regime=name,
               model_error=err["worst_factor"], median_error=err["median_factor"], scenes=len(m.sources))
    return out


def load_studies_for_model(folder=None) -> list[Study]:
    from .calibration import load_studies

    return load_studies(folder)


def bands_below(studies: list[Study]) -> list[dict]:
    """Where an ideal scene of the fit (alpha = 0.1, k = 1) met a tolerance in a band below its
    c0_up, the lower end of the range reaching the top: what the model cannot see. Per scene
    and tolerance ``source``, ``kernel``, ``N``, ``re``, ``eps``, ``band`` [lo, hi] (the lowest
    band) and ``c0_up``, all c0 in U."""
    out = []
    for s in studies:
        if not _ideal_default(s):
            continue
        for tol in s.summary["by_tolerance"]:
            ranges = tol["feasible_ranges"]
            if len(ranges) > 1:
                out.append({"source": s.source, "kernel": s.summary["kernel"], "N": int(s.summary["layers"]),
                            "re": s.re, "eps": float(tol["eps_tol"]), "band": list(ranges[0]),
                            "c0_up": float(ranges[-1][0])})
    return out


def model_summary(folder=None) -> Optional[dict]:
    """The model as the report states it: its formula and fitted constants, the scenes and
    domain it was fitted on, and its leave-one-scene-out error per regime (the factor of the
    cheapest c0: median and worst) and of c0_up overall. None with fewer than two scenes."""
    pts = list(_points_of(folder))
    if len({p.source for p in pts}) < 2:
        return None
    m, loo = _fitted(pts)
    # where beta sits at its bound, what the same points give unbounded (the report says both)
    free = fit(pts, beta_min=None).beta if m.beta < 1e-9 else None
    return {"formula": MODEL_FORMULA, "f": m.f, "beta": m.beta, "beta_free": free, "g": dict(m.g), "scenes": len(m.sources),
            "kernels": list(m.kernels), "N_range": list(m.N_range), "Re_h_range": list(m.Re_h_range),
            "eps_range": list(m.eps_range), "by_regime": loo["by_regime"],
            "c0_up_median_factor": loo["c0_up_median_factor"], "c0_up_worst_factor": loo["c0_up_worst_factor"]}


def out_of_sample(frozen: dict, studies: list[Study]) -> list[dict]:
    """Predictions frozen before their scenes ran (``reports/model_check.json``: ``rounds``,
    each with ``predictions``; an older file is one round) against what those scenes
    measured: per prediction ``round``, ``measured`` (the cheapest feasible c0/U, None
    until the scene is committed or where none was feasible), ``compared`` (that c0 through
    the time-step rule, :func:`cheapest`, as the leave-one-out compares: c0x where it lies
    on the plateau below c0x), ``factor`` (exp|log| of the predicted cheapest against
    ``compared``), ``within_stated_error`` (that factor against the stated ``model_error``;
    both None where the model refused or nothing was measured), ``c0_to_use`` (the prediction
    times its stated error, what ``solve`` gives) with ``c0_to_use_met`` (it is at least
    ``compared``: inside the measured range reaching the top of the scan), ``prediction_met``
    (the same of the prediction itself), and ``c0_up_measured`` with ``c0_up_factor`` (the prediction's
    c0_up against the scene's, where both exist)."""
    from .table import engine_table

    rounds = frozen["rounds"] if "rounds" in frozen else {"1": frozen}
    tols = sorted({p["eps"] for r in rounds.values() for p in r["predictions"]})
    # the scenes the model is fitted on and predicts: ideal, alpha = 0.1, k = 1 (the fit's own rule)
    table = {(r.kernel, r.N, round(r.re, 9)): r
             for r in engine_table([s for s in studies if _ideal_default(s)], tuple(tols), (None,))}
    measured_up = points(studies)
    out = []
    for name in sorted(rounds, key=int):
        for p in rounds[name]["predictions"]:
            row = table.get((p["kernel"], p["N"], round(p["re"], 9)))
            cell = next((c for c in row.cells if c.eps_tol == p["eps"]), None) if row else None
            measured = cell.cheapest_c0_over_U if cell and cell.feasible else None
            # compared as the leave-one-out compares: both through the time-step rule, so that
            # on the plateau a measured cheapest below c0x counts as c0x (every c0 up to c0x
            # costs the same step; the search's tie rule picks one of them, at Re = 1 and
            # N = 16 one below the 25 U top of the scan, where c0x = 26.7 U)
            Re_h = cell_reynolds(viscosity(p["re"], p["N"]), p.get("k", 1.0))  # U = d = 1
            # c0_up itself, the threshold below the answer, against the scene's measured one
            up = next((q.c0_up for q in measured_up if q.kernel == p["kernel"] and q.N == p["N"]
                       and math.isclose(q.Re_h, Re_h, rel_tol=1e-9) and math.isclose(q.eps, p["eps"])), None)
            # compared as the leave-one-out compares: the cheapest c0 the measured c0_up implies
            # (a band below it, which the model cannot see, is not the answer it is judged on:
            # morris N = 24, Re = 10 met 1 % at 0.0109 U and failed from c0x = 3.16 to 6.37 U,
            # so the prediction c0x would have passed on cost alone); where every run of the
            # scan met it (no c0_up), the table's cheapest
            base = up if up is not None else measured
            compared = cheapest(base, Re_h) if measured else None
            within = factor = safe = use_met = pred_met = at_c0x = None
            if p["applies"] and measured:
                factor = _factor(cheapest(p["c0_over_U"], Re_h), compared)
                within = factor <= p["model_error"] * (1 + 1e-9)
                # the c0 solve gives beside such a prediction (its c0_safe_over_U, computed here from
                # the frozen prediction and error): it meets eps where it is at least the cheapest
                # the measured c0_up implies, being then inside the range reaching the scan's top
                # (a frozen prediction without its c0_up: its cheapest is the threshold it had)
                safe = cheapest((p.get("c0_up") or p["c0_over_U"]) * p["model_error"], Re_h)
                use_met = safe >= compared * (1 - 1e-9)
                pred_met = cheapest(p["c0_over_U"], Re_h) >= compared * (1 - 1e-9)
                # both at c0x: on the plateau the time-step rule gives it exactly, so such a check
                # tests only that the threshold lies below c0x (morris N 16, Re 1 was never run at its
                # c0x of 26.7 U: its scan stopped at 25 U, which met, and c0x costs the same step)
                c0x = crossover_over_U(Re_h)
                at_c0x = (c0x is not None and math.isclose(cheapest(p["c0_over_U"], Re_h), c0x, rel_tol=1e-9)
                          and math.isclose(compared, c0x, rel_tol=1e-9))
            out.append({**p, "round": int(name), "measured": measured, "compared": compared,
                        "factor": factor, "within_stated_error": within, "c0_to_use": safe, "c0_to_use_met": use_met,
                        "prediction_met": pred_met, "both_at_c0x": at_c0x,
                        "c0_up_measured": up,
                        "c0_up_factor": _factor(p["c0_up"], up) if up and p.get("c0_up") else None})
    return out
