"""The one c0 to type for a scene, with its evidence: what ``solve`` answers first.

A scene (kernel, N, Re, alpha, k, mass, tolerance eps0) gets one recommended c0 and where
it comes from, in this order:

1. ``none``: a disordered start (``--jitter``) with no committed seeds of this scene (the
   lattice start's c0 is not carried over);
2. ``measured``: a committed ``c0tool tune`` case is this scene, and its tolerance
   covers eps0 (:func:`c0tool.study.calibration.committed_case`): its cheapest feasible
   c0, with the max compaction and velocity error measured there;
3. ``model``: the scene lies inside what the model between scenes was fitted on, in a
   regime where its leave-one-scene-out error is measured (:func:`c0tool.study.model.answer`):
   its predicted cheapest c0, not measured, with that error;
4. ``nearest``: the nearest committed case of the same kernel, alpha, k and mass, in the
   same time-step regime (c0x = 2 nu/h - U > 0 in both, or in neither,
   :func:`c0tool.core.timestep.viscous_crossover`): its cheapest feasible c0, marked as
   another scene's, with the distance, and the ``c0tool tune`` command for this one;
5. ``rule``: otherwise the larger of the 10 U rule U/sqrt(eps0) and Morris, Fox & Zhu
   (1997), marked as not measured, with the ``c0tool tune`` command.

A c0 measured in another regime is never carried over: across the boundary the cost of
c0 behaves differently (a plateau of equal cost below c0x, or none). Each recommendation
carries its Mach number U/c0, its steps per unit time against c0 = 10 U by the real rule,
and warnings on itself: Mach > 1, and a measured velocity error above the tolerance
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

from ..core.channel import viscosity
from ..core.criteria import LABELS
from ..core.timestep import binding, time_step, viscous_crossover
from ..engine.spec import lattice_bounds
from .calibration import Study, committed_case, load_studies, plain_setup, scene_label

__all__ = ["DEFAULT_U_ERR", "BASES", "recommend", "tune_command", "paper_c0_measured", "expected_tune_time",
           "disordered_starts"]

#: the velocity error above which the recommendation is warned when no --u-err is given
DEFAULT_U_ERR = 0.05
#: where a recommended c0 comes from (see the module docstring)
BASES = ("none", "measured", "model", "nearest", "rule")
#: each particle mass in words
MASS_WORDS = {"rho0": "the mass of (11)", "lattice": "the lattice mass (--mass lattice)"}


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


def tune_command(sol: dict, eps0: float) -> str | None:
    """The ``c0tool tune`` command that measures this scene, or None when the engine cannot run it.

    The engine runs the built-in kernels it maps (monaghan, morris, wendland-c2) with the
    linear EOS, in units U = d = 1, so the scene is given by its Reynolds number.
    """
    from ..engine.kernelmap import KERNELS

    if sol["kernel"] not in KERNELS or sol.get("gamma", 1.0) != 1.0 or sol.get("re") is None:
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


def _steps(sol: dict, c0: float) -> tuple[float, str]:
    """Steps per unit time at c0 over those at c0 = 10 U (the real rule), and the limit at c0."""
    from ..core.criteria import RULE_OF_THUMB_EPS, rule_10U

    U, h, nu = sol["U"], sol["k"] * sol["d"], sol["nu"]
    at = time_step(c0, U, h, nu)
    limit = binding(at.dt_cfl, at.dt_visc, at.limit)  # the tie at c0x named as such
    return time_step(rule_10U(U, RULE_OF_THUMB_EPS), U, h, nu).dt / at.dt, limit


def _case_c0x(case: dict) -> float | None:
    """c0x of a committed case (units U = d = 1, h = k d)."""
    return viscous_crossover(1.0, case["k"], viscosity(case["re"], case["layers"]))


def _study(source: str, folder) -> Study | None:
    return next((s for s in load_studies(folder) if s.source == source), None)


def _runs_at(study: Study, eps_tol: float, sol: dict) -> dict | None:
    """The run of a committed scan that meets eps_tol and costs least in this scene's time step
    (:func:`c0tool.study.table.cell_at` with the scene's h and nu), as ``cheapest`` is written."""
    from .table import cell_at

    cell = cell_at(study, eps_tol, physics=(sol["k"], sol["nu"] / (sol["U"] * sol["d"])))
    if not cell["feasible"]:
        return None
    return {"c0_over_U": cell["c0"], "eps_max": cell["eps"], "u_err_l2": cell["u_err"]}


def _larger_failed(study: Study | None, c0_over_U: float, eps_tol: float) -> dict | None:
    """The committed runs above the recommended c0 that failed eps_tol, as ``failed_above`` is written
    (:func:`c0tool.study.table.failed_above_all`); None if every run above it passed."""
    from .table import failed_above_all

    return failed_above_all([study], c0_over_U, eps_tol) if study is not None else None


def _band_scenes(sol: dict, eps_tol: float, folder) -> tuple[list[tuple], list[tuple]]:
    """Every committed lattice scene of this kernel, alpha, k, mass and scheme, in this scene's time-step
    regime (a band is not carried across regimes, as no answer is), whose cheapest at eps_tol
    lies in a band (runs above it failed), in order of N and Re, each as (N, Re, bands, words, study),
    the words 'N 10, Re 100: 0.0532 to 0.0834 U (velocity error 2.4 to 3.1 %) and 10.9 to 17.7 U
    (...)'; and what their bands share (the c0 inside a band of each), as (lowest, highest) in U."""
    from .table import bands_of, cell_at, failures_above

    out = []
    for s in load_studies(folder):
        c = s.case
        if (not plain_setup(s, sol.get("mass", "rho0"), sol.get("scheme", "summation")) or c["kernel"] != sol["kernel"]
                or not math.isclose(c["alpha"], sol["alpha"]) or not math.isclose(c["k"], sol["k"])
                or (_case_c0x({"k": c["k"], "re": s.re, "layers": int(c["N"])}) is None) != (sol.get("c0x") is None)):
            continue
        cell = cell_at(s, eps_tol)
        if not cell["feasible"] or failures_above(s, cell["c0"], eps_tol) is None:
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


def _bands(sol: dict, eps_tol: float, folder) -> tuple[list[str], str]:
    """:func:`_band_scenes` in words: each scene's bands, and what they share ('' for one scene)."""
    out, shared = _band_scenes(sol, eps_tol, folder)
    if len(out) < 2:
        common = ""
    elif not shared:
        common = "no c0 lies in a band of every one of them"
    else:
        common = ("only " + " and ".join(span(a, b, " U") for a, b in shared)
                  + f" {'lie' if len(shared) > 1 else 'lies'} in a band of every one of them")
    return [o[3] for o in out], common


def _in_bands(c0_over_U: float, bands) -> bool:
    """Whether c0 lies in one of the (lowest, highest) bands, ends included (to rounding)."""
    return any(a * (1 - 1e-9) <= c0_over_U <= b * (1 + 1e-9) for a, b in bands)


def _in_shared_band(sol: dict, verdict: dict, best: dict, folder) -> dict | None:
    """Where the nearest case's answer lies in a band (runs above it failed) and two or more
    committed scenes of this kernel and alpha have such bands: the bands move from scene to scene,
    so the case's cheapest may lie where a neighbour failed (morris, alpha 0.02, Re 100: N 16 met
    1 % from 0.019 U, N 10 not below 0.0349 U). Then the answer is the run of the case's scan,
    cheapest in this scene's time step, that lies in a band of every one of them: measured in the
    case named, and inside what every neighbour met. None where the case's cheapest already lies
    there, or where the bands share nothing the case ran."""
    study = _study(verdict["source"], folder)
    if study is None or _larger_failed(study, best["c0_over_U"], verdict["eps_tol"]) is None:
        return None
    scenes, shared = _band_scenes(sol, verdict["eps_tol"], folder)  # this scene's regime only
    if len(scenes) < 2:
        return None
    if _in_bands(best["c0_over_U"], shared):
        return None
    reference, metric = study.case.get("reference", "rho0"), study.case.get("metric", "max")
    ok = [r for r in study.results if _in_bands(r.c0, shared)
          and r.passes(verdict["eps_tol"], reference=reference, metric=metric)]
    if not ok:
        return None
    r = min(ok, key=lambda r: (_steps(sol, r.c0 * sol["U"])[0], r.c0))
    return {"c0_over_U": r.c0, "eps_max": r.compaction(reference, metric), "u_err_l2": r.u_err_l2,
            "shared": [[a, b] for a, b in shared], "scenes": [f"N {o[0]}, Re {o[1]:.3g}" for o in scenes]}


def _cheaper(sol: dict, run: dict | None, than: dict | None) -> bool:
    """``run`` costs fewer steps per unit time than ``than`` in this scene (None costs nothing less)."""
    U = sol["U"]
    return run is not None and (than is None or _steps(sol, run["c0_over_U"] * U)[0]
                                < _steps(sol, than["c0_over_U"] * U)[0] * (1 - 1e-9))


def _unrefined(sol: dict, verdict: dict, folder) -> dict | None:
    """Where eps0 lies above the committed tolerance used: the run of this scene's scan that meets
    eps0 itself, where it is cheaper than the committed cheapest (or there is none)."""
    if sol["eps0"] <= verdict["eps_tol"] * (1 + 1e-9):
        return None
    study = _study(verdict["source"], folder)
    own = _runs_at(study, sol["eps0"], sol) if study is not None else None
    return own if _cheaper(sol, own, verdict["cheapest"]) else None


def _cheaper_here(sol: dict, verdict: dict, folder) -> dict | None:
    """Of the nearest case's runs that met its tolerance, the one cheapest in this scene's time
    step, where it is cheaper here than the case's own cheapest (which may have been free below
    that case's c0x, and lie above this scene's)."""
    study = _study(verdict["source"], folder)
    here = _runs_at(study, verdict["eps_tol"], sol) if study is not None else None
    return here if _cheaper(sol, here, verdict["cheapest"]) and verdict["cheapest"] is not None else None


def _both(study: Study, eps_tol: float, u_err_tol: float) -> dict | None:
    """The cheapest run of the committed scan that met both the compaction and the velocity tolerance."""
    ok = [r for r in study.results if r.passes(eps_tol, u_err_tol)]  # the engine's one pass rule
    if not ok:
        return None
    best = min(ok, key=lambda r: (1.0 / r.dt, r.eps_max))
    return {"c0_over_U": best.c0, "eps_max": best.eps_max, "u_err_l2": best.u_err_l2}


def _alpha_lever(case: dict, alpha: float, eps_tol: float, mass: str, folder,
                 scheme: str = "summation") -> dict | None:
    """What the committed study measured at another alpha: for this case's kernel, N, Re, k
    and mass if such a scene is committed, else for any committed pair of scenes that differ
    in alpha only (the pair named)."""
    studies = [s for s in load_studies(folder) if any(plain_setup(s, m, scheme) for m in MASS_WORDS)]

    def verdict_at(s):
        return next((v for v in s.summary["by_tolerance"] if math.isclose(v["eps_tol"], eps_tol)), None)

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
        pairs.append((key(s) != here, s.source, s, base))
    if not pairs:
        return None
    _, _, s, base = min(pairs, key=lambda p: (p[0], p[1]))
    v, vb = verdict_at(s), verdict_at(base)
    return {"source": s.source, "kernel": s.summary["kernel"], "layers": s.summary["layers"], "re": s.re,
            "alpha": s.summary["alpha"], "base_alpha": alpha, "eps_tol": eps_tol, "cheapest": v["cheapest"],
            "base_cheapest": vb["cheapest"], "this_case": key(s) == here}


def _alpha_words(lever: dict | None, sol: dict, u_err_tol: float) -> str:
    """What the committed study says alpha does: "the lever" only where its other alpha met the
    velocity tolerance; otherwise the measurement, and that it did not."""
    if lever is None:
        what = "no disordered start at another alpha" if sol.get("jitter") else "no other alpha"
        return (f"A lower --alpha (now {sol['alpha']:g}) lowers alpha c0 h; {what} is committed, so "
                "measure it with c0tool tune")
    scene = f"{lever['kernel']}, N = {lever['layers']}, Re = {lever['re']:.3g}"
    here = lever["cheapest"]
    there = lever["base_cheapest"]
    got = (f"its cheapest c0 meeting {lever['eps_tol']:g} was {here['c0_over_U']:.3g} U with a velocity error of "
           f"{_pct(here['u_err_l2'])}" if here else f"no c0 of its scan met {lever['eps_tol']:g}")
    base = (f"{there['c0_over_U']:.3g} U and {_pct(there['u_err_l2'])}" if there else "none feasible")
    where = "this case's scene" if lever["this_case"] else "another scene of the study"
    met = here is not None and here.get("u_err_l2") is not None and here["u_err_l2"] <= u_err_tol
    head = "Alpha is the lever" if met else "A lower alpha lowers alpha c0 h"
    tail = "" if met or here is None else f", still above {_pct(u_err_tol)}"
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
        if (_case_c0x({"k": s.summary["k"], "re": s.re, "layers": s.summary["layers"]}) is None) != here:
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
        run = next((r for r in s.results if math.isclose(r.c0, c["c0_over_U"], rel_tol=1e-9)), None)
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
        got = [(s, v) for s in members for v, covers in [_tolerance(s, eps0)] if covers]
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
    or None where no c0 met it in every seed: ``jitter``, ``seeds``, ``c0_over_U``."""
    from .table import every_seed

    by: dict[float, list[Study]] = {}
    for s in seeds:
        by.setdefault(float(s.case["jitter"]), []).append(s)
    return [{"jitter": j, "seeds": len(ss), "c0_over_U": (found[0] if (found := every_seed(ss, eps_tol)) else None)}
            for j, ss in sorted(by.items())]


def span(lo: float, hi: float, unit: str = "") -> str:
    """"0.0349 to 0.0566 U" (3 significant digits; one value where both ends print alike)."""
    a, b = f"{lo:.3g}", f"{hi:.3g}"
    return f"{a}{unit}" if a == b else f"{a} to {b}{unit}"


def _disorder_words(entries: list[dict], here: str | None = None) -> str | None:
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
            each = [f"{a['c0_over_U']:.3g} U at {100 * a['jitter']:g} % of d" if a["c0_over_U"] is not None
                    else f"none at {100 * a['jitter']:g} % of d" for a in e["every_seed"] if a["seeds"] > 1]
            got += "; the cheapest that every seed of an amplitude ran and met: " + ", ".join(each)
        if e["rule_10U_c0"] is not None:
            got += (f"; the 10 U rule at {e['eps_tol']:g} (U/sqrt({e['eps_tol']:g}) = {e['rule_10U_c0']:.3g} U) met it "
                    f"in {e['rule_10U_met']} of {e['seeds']}")
        parts.append(f"{e['scene']}, disordered by {amps} ({runs}): {got}")
    other = ("" if here is None or any(e["scene"] == here for e in entries) else
             f" None of these is this scene ({here}): how much more a disordered start needs here is not measured, "
             "and their factors need not carry over.")
    return ("this c0 is for particles started on the perfect lattice (solve's start without --jitter); from a "
            "disordered start the committed study measured: " + "; ".join(parts) + "." + other
            + " c0tool solve --jitter A answers from the committed seeds; c0tool tune --jitter A --seed S "
            "measures your scene from a disordered start.")


def _warnings(rec: dict, sol: dict, folder) -> list[str]:
    """Warnings on the recommended c0 itself (not on the paper's)."""
    out = []
    c0, U = rec["c0"], sol["U"]
    if c0 is not None and c0 < U and rec["basis"] in ("measured", "nearest", "model"):
        where = ("In the engine this channel met the tolerance there (measured"
                 + ("" if rec["this_scene"] else " in the committed case named") + "), so it is fine for this flow; "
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
            above = f"--u-err {tol:g}" if rec["u_err_tol_given"] else f"{_pct(tol)} (the default without --u-err)"
            out.append(
                f"the velocity error at the predicted c0 is not measured; in the {len(seen)} committed scene(s) of the "
                f"{regime} at alpha = {sol['alpha']:g} it was {_pct(min(seen))} to {_pct(max(seen))} at their "
                f"cheapest c0, above {above} in {sum(e > tol for e in seen)} of them. {_alpha_words(lever, sol, tol)}; "
                "c0tool tune --u-err measures this scene.")
    if rec["basis"] == "model" and (low := _regime_eps_min(sol, sol["eps0"], folder)):
        under = [e for e, t in low if -e > t]
        if under:  # as the velocity error: what the prediction cannot measure, the regime's scenes did
            regime = "acoustic regime" if sol.get("c0x") is None else "viscous plateau"
            out.append(
                f"how far the density falls below rho0 at the predicted c0 is not measured; in the {len(low)} committed "
                f"scene(s) of the {regime} at alpha = {sol['alpha']:g} the lowest rho/rho0 - 1 at their cheapest c0 was "
                f"{_pct(min(e for e, _ in low))} to {_pct(max(e for e, _ in low))}, further below rho0 than their "
                f"tolerance in {len(under)} of them (the tolerance bounds max(rho/rho0 - 1) only); c0tool tune "
                "--metric abs measures this scene with |rho/rho0 - 1| bounded.")
    if u is not None and u > tol:
        h, nu = sol["k"] * sol["d"], sol["nu"]
        av = sol["alpha"] * c0 * h
        lever = None if sol.get("jitter") else _alpha_lever(  # only lattice starts are committed at another alpha
            dict(rec["case"], kernel=sol["kernel"]), sol["alpha"], rec["eps_tol"], sol.get("mass", "rho0"), folder,
            sol.get("scheme", "summation"))
        study = _study(rec["file"], folder) if rec.get("file") else None
        both = _both(study, rec["eps_tol"], tol) if study else None
        above = f"--u-err {tol:g}" if rec["u_err_tol_given"] else f"{_pct(tol)} (the default without --u-err)"
        if both and both["c0_over_U"] * U > c0 * (1 + 1e-9):
            # a larger c0 met both: the error falls with c0 here, so it is not alpha c0 h that sets it
            steps, _ = _steps(sol, both["c0_over_U"] * U)
            out.append(
                f"the velocity error at the recommended c0 is {_pct(u)}, above {above}; a larger c0 met both "
                f"here: in the committed scan the cheapest c0 meeting both eps {rec['eps_tol']:g} and u-err {tol:g} was "
                f"{both['c0_over_U']:.4g} U (max eps {_pct(both['eps_max'])}, velocity error "
                f"{_pct(both['u_err_l2'])}), at {steps:.3g} x the steps per unit time of c0 = 10 U; the artificial "
                f"viscosity alpha c0 h is {av / nu:.3g} x nu at the recommended c0.")
        else:
            scan = (f"in the committed scan the cheapest c0 meeting both eps {rec['eps_tol']:g} and u-err {tol:g} was "
                    f"{both['c0_over_U']:.4g} U (max eps {_pct(both['eps_max'])}, velocity error "
                    f"{_pct(both['u_err_l2'])})" if both else
                    f"no c0 of the committed scan met both eps {rec['eps_tol']:g} and u-err {tol:g}") if study else ""
            if both and (band := rec.get("shared_band")) and not _in_bands(both["c0_over_U"], band["c0_over_U"]):
                scan += (", outside what the bands of " + " and ".join(band["scenes"]) + " share, so not carried over "
                         "to this scene")
            out.append(
                f"the velocity error at the recommended c0 is {_pct(u)}, above {above}: the artificial viscosity "
                f"alpha c0 h = {av:.3g} is {av / nu:.3g} x nu = {nu:.3g} here"
                + (f"; {scan}" if scan else "") + f". {_alpha_words(lever, sol, tol)}.")
    if (f := rec.get("failed_above")) is not None:
        lo, hi = f["c0_over_U"]
        seeds = len((rec.get("disordered") or {}).get("seeds", []))
        where = (f"this scene's committed scans ({seeds} seeds)" if seeds else
                 "this scene's committed scan" if rec["this_scene"] else "the committed scan of the case named")
        runs = (f"the run at {lo:.3g} U" if f["runs"] == 1 else
                f"all {f['runs']} runs from {lo:.3g} to {hi:.3g} U" if f["count"] == f["runs"] else
                f"{f['count']} of the {f['runs']} runs from {lo:.3g} to {hi:.3g} U")
        if seeds:  # several scans, one band each
            runs = f"{f['count']} of their {f['runs']} runs from {lo:.3g} to {hi:.3g} U"

        again = (f"; it met it again from {f['again_from']:.3g} U" + (
                 f", at a velocity error of {_pct(f['again_u_err'])}" if f.get("again_u_err") is not None else "")
                 if f["again_from"] is not None else ", and no run above them met it")
        bands, common = ([], "") if rec["this_scene"] else _bands(sol, rec["eps_tol"], folder)
        other = ("" if rec["this_scene"] else
                 " That band is the case's: where the feasible c0 lie in this scene is not measured"
                 + (f", and the bands move from scene to scene ({sol['kernel']} at alpha {sol['alpha']:g}, eps "
                    f"{rec['eps_tol']:g}: " + "; ".join(bands) + f"; {common})" if len(bands) > 1 else "") + ".")
        alone = ""
        study = _study(rec["file"], folder) if rec.get("file") and not seeds else None
        if study is not None and math.isclose(f["band_top"], rec["c0_over_U"], rel_tol=1e-9):
            below = max((r for r in study.results if r.c0 < rec["c0_over_U"] * (1 - 1e-9)), key=lambda r: r.c0,
                        default=None)
            if below is not None and not below.passes(rec["eps_tol"]):  # a band of one run: an island
                alone = (f" This c0 met it alone: the nearest runs below and above it, at {below.c0:.3g} U"
                         f"{' (it blew up)' if not below.stable else ''} and {lo:.3g} U, failed.")
        out.append(f"a larger c0 is not safe here: in {where}, {runs} failed eps {rec['eps_tol']:g} "
                   f"(the band holding this c0 ends between {f['band_top']:.3g} U, its last run that met it, and "
                   f"{lo:.3g} U{again}).{alone}{other} Do not round this c0 "
                   "up; c0tool tune measures the c0 you mean to use.")
    if (words := _floor_words(rec, sol, folder)) is not None:
        out.append(words)
    if (words := _rarefaction_words(rec, sol, folder)) is not None:
        out.append(words)
    here = scene_label(sol["kernel"], sol["layers"], sol["re"], alpha=sol["alpha"], k=sol["k"],
                       scheme=sol.get("scheme", "summation"), mass=sol.get("mass", "rho0")) if sol.get("re") else None
    if c0 is not None and (words := _disorder_words(rec["disordered_start"], here)):
        out.append(words)
    return out


def _floor_words(rec: dict, sol: dict, folder) -> str | None:
    """Where eps0 is at or below the lattice's own compaction (a summation density from the
    lattice): what the paper's lattice says, what the committed runs reached
    (:func:`c0tool.study.floor.floor_words`), and the other particle mass where it compresses less."""
    from .floor import floor_words

    floor, eps0, mass = sol.get("eps_kinematic"), sol["eps0"], sol.get("mass", "rho0")
    if (not lattice_bounds(sol.get("scheme", "summation"), sol.get("jitter", 0.0)) or floor is None
            or not math.isfinite(floor) or eps0 > floor * (1 + 1e-12)):
        return None
    text = floor_words(eps0, floor, sol["kernel"], sol["k"], MASS_WORDS[mass], mass, folder)
    other = next(m for m in MASS_WORDS if m != mass)
    other_floor = (sol.get("eps_kinematic_by_mass") or {}).get(other)
    if other_floor is not None and other_floor < eps0:
        text += f". With {MASS_WORDS[other]} the lattice compresses {_pct(other_floor)}"
        ov = committed_case(sol["kernel"], sol["layers"], sol["re"], sol["alpha"], sol["k"], eps0, folder=folder,
                            mass=other, scheme=sol.get("scheme", "summation")) if sol.get("re") else None
        if ov and ov["this_scene"] and ov["covers"] and ov["cheapest"]:
            rng = min(lo for lo, _ in ov["feasible_ranges"])
            text += (f", and the engine measured this scene feasible from {rng:.3g} U, cheapest "
                     f"{ov['cheapest']['c0_over_U']:.4g} U ({ov['source']})")
    return text + ("." if rec["this_scene"] else "; c0tool tune measures this scene.")


def _rarefaction_words(rec: dict, sol: dict, folder) -> str | None:
    """Sets ``rec["rarefaction"]`` and says it, where the measured c0's runs fell below rho0 by
    more than the tolerance they met (:mod:`c0tool.study.rarefaction`)."""
    from .rarefaction import rarefaction

    if not rec["measured"] or rec["c0_over_U"] is None:
        return None
    sources = (rec["disordered"] or {}).get("sources") or [rec["file"]]
    scans = [s for s in (_study(x, folder) for x in sources) if s is not None]
    if len(scans) != len(sources):
        return None
    physics = None if rec["this_scene"] else (sol["k"], sol["nu"] / (sol["U"] * sol["d"]))
    got = rarefaction(rec["c0_over_U"], rec["eps_tol"], scans, physics)
    if got is None:
        return None
    U, tol, seeds = sol["U"], rec["eps_tol"], len(scans)
    if got["abs"] is not None:
        got["abs"]["steps_vs_10U"] = _steps(sol, got["abs"]["c0_over_U"] * U)[0]
    rec["rarefaction"] = got
    scan = ("this scene's committed scans" if seeds > 1 else
            "this scene's committed scan" if rec["this_scene"] else "the committed scan of the case named")
    seen = f"{seeds} seeds, " if seeds > 1 else ""
    cutoff = (" The cut-off EOS (13) puts p = 0 below rho0, so no pressure resists an expansion."
              if sol.get("scheme", "summation") == "summation" else "")
    a = got["abs"]
    bounded = (f"bounding |rho/rho0 - 1| by {tol:g} as well (--metric abs), the cheapest c0 of {scan} is "
               f"{a['c0_over_U']:.4g} U ({seen}max |eps| {_pct(a['eps'])}, velocity error {_pct(a['u_err_l2'])}"
               f"{' in the worst seed' if seeds > 1 else ''}, {a['steps_vs_10U']:.3g} x the steps per unit time "
               f"of c0 = 10 U)" if a is not None else
               f"no c0 of {scan} ({seen}up to {got['scan_top']:.3g} U) kept |rho/rho0 - 1| within {tol:g}: "
               f"{tune_command(sol, tol) or 'c0tool tune'} --metric abs measures where it does")
    return (f"the density falls below rho0 further than the tolerance at the recommended c0: min (rho/rho0 - 1) = "
            f"{_pct(got['eps_min'])} over the interior particles and the window"
            f"{' (the lowest over the seeds)' if seeds > 1 else ''}, while eps {tol:g} bounds the compression only, "
            f"max(rho/rho0 - 1), as the paper measures it.{cutoff} If the expansion matters to you, {bounded}.")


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
        the search refined, the answer being that run), ``case_cheapest_c0_over_U`` (set where
        the nearest case's own cheapest costs more in this scene than another run of its scan
        meeting the tolerance: that cheapest; the answer is the run cheapest here), ``failed_above``
        (measured or nearest: the committed runs above the recommended c0 that failed its tolerance,
        ``c0_over_U`` [lowest, highest], ``count`` of ``runs``, ``band_top``, ``again_from``; None if
        every run above it passed), ``rarefaction`` (measured or nearest, where the density at the
        recommended c0 fell below rho0 by more than its tolerance:
        :func:`c0tool.study.rarefaction.rarefaction`, with ``steps_vs_10U`` of its ``abs`` run;
        else None), ``warnings``, and ``disordered_start``
        (:func:`disordered_starts`: what the committed disordered starts needed, beside the
        lattice start every answer is for; a warning says it wherever a c0 is recommended).
    """
    # longer than 60 lines and read better whole: one decision in order (none, measured, model, nearest, rule): each branch returns, and split apart the order would hide
    eps0, U, mass = sol["eps0"], sol["U"], sol.get("mass", "rho0")
    rec = {"c0_over_U": None, "c0": None, "source": "", "basis": "rule", "this_scene": False, "measured": False,
           "file": None, "case": None, "scene_distance": None, "eps_tol": None, "mach": None, "eps_max": None,
           "u_err_l2": None, "steps_vs_10U": None, "dt_limit": None,
           "u_err_tol": DEFAULT_U_ERR if u_err_tol is None else u_err_tol, "u_err_tol_given": u_err_tol is not None,
           "tune_command": tune_command(sol, eps0), "reason": None, "warnings": [], "model_error": None,
           "tune_wall_time_s": expected_tune_time(sol["layers"], folder, sol.get("re")),
           "disordered_start": disordered_starts(sol["eps0"], folder), "refined_at": None,
           "case_cheapest_c0_over_U": None, "failed_above": None, "disordered": None, "shared_band": None,
           "rarefaction": None}
    if sol.get("jitter"):
        return _disordered(rec, sol, folder)
    case_ok = verdict is not None and verdict.get("covers", True)
    if case_ok and verdict["this_scene"]:
        rec.update(this_scene=True, file=verdict["source"], case=verdict["case"], scene_distance=0.0,
                   eps_tol=verdict["eps_tol"], tune_command=None)
        best = verdict["cheapest"]
        own = _unrefined(sol, verdict, folder)
        if own is not None:
            rec.update(basis="measured", measured=True, eps_tol=eps0, tune_command=tune_command(sol, eps0),
                       refined_at=verdict["eps_tol"],
                       source=(f"this scene, measured: {verdict['source']}, the cheapest of its runs meeting eps0 = "
                               f"{eps0:g} itself (its search refined the tolerance {verdict['eps_tol']:g}, not "
                               f"eps0: the tune command refines it)"))
            best = own
        elif best is None:
            closest = verdict.get("closest")
            study = _study(verdict["source"], folder)
            results = study.results if study is not None else []
            c0s = sorted(r.c0 for r in results)
            blew = sorted(r.c0 for r in results if not r.stable)
            scan = f" ({span(c0s[0], c0s[-1], ' U')})" if c0s else ""
            rec.update(basis="measured", source=f"this scene, measured: {verdict['source']}",
                       reason=f"no c0 of the committed scan{scan} met {verdict['eps_tol']:g}"
                       + (f" (closest: c0 = {closest['c0_over_U']:.4g} U, max eps {_pct(closest['eps_max'])})"
                          if closest else "")
                       + (f"; its run{'s' if len(blew) > 1 else ''} at {', '.join(f'{c:.3g}' for c in blew)} U blew up"
                          if blew else "") + ": loosen the tolerance")
            rec["warnings"] = _warnings(rec, sol, folder)  # (on a c0 of None: the lattice's own compaction only)
            return rec
        else:
            rec.update(basis="measured", measured=True, source=f"this scene, measured: {verdict['source']}")
    elif (model := _model(sol, verdict, folder)) is not None:
        c0 = model["c0_over_U"] * U
        steps, limit = _steps(sol, c0)
        rec.update(basis="model", c0_over_U=model["c0_over_U"], c0=c0, mach=U / c0, steps_vs_10U=steps,
                   dt_limit=limit, model_error=model["model_error"],
                   source=(f"predicted, not measured: the model between scenes fitted on {model['scenes']} committed "
                           f"scenes, {model['formula']}; leave-one-scene-out error up to x{model['model_error']:.3g} "
                           f"(median x{model['median_error']:.3g}) in the {model['regime']} regime"))
        rec["warnings"] = _warnings(rec, sol, folder)
        return rec
    elif (case_ok and verdict["cheapest"] is not None
          and (sol.get("c0x") is None) == (_case_c0x(verdict["case"]) is None)):
        best = verdict["cheapest"]
        source = f"another scene: the nearest committed case, {verdict['source']}"
        here = _cheaper_here(sol, verdict, folder)
        if here is not None:
            source += (f", the run of its scan meeting {verdict['eps_tol']:g} that costs least in this scene's time "
                       f"step (its own cheapest, {best['c0_over_U']:.4g} U, lies above this scene's c0x, where it "
                       f"would cost {_steps(sol, best['c0_over_U'] * U)[0]:.3g} x the steps of 10 U)")
            rec["case_cheapest_c0_over_U"] = best["c0_over_U"]
            best = here
        if (band := _in_shared_band(sol, verdict, best, folder)) is not None:
            source += (f", the run of its scan cheapest in this scene's time step that lies in a band of every "
                       f"committed scene of {sol['kernel']} at alpha {sol['alpha']:g} whose answer lies in a band ("
                       + "; ".join(band["scenes"]) + f": " + " and ".join(span(a, b, " U") for a, b in band["shared"])
                       + f"); its own cheapest, {best['c0_over_U']:.4g} U, lies outside a band of another of them")
            if rec["case_cheapest_c0_over_U"] is None:  # (the c0x rule above may have set it already)
                rec["case_cheapest_c0_over_U"] = best["c0_over_U"]
            rec["shared_band"] = {"c0_over_U": band["shared"], "scenes": band["scenes"]}
            best = band
        rec.update(basis="nearest", measured=True, file=verdict["source"], case=verdict["case"],
                   scene_distance=verdict["scene_distance"], eps_tol=verdict["eps_tol"], source=source)
    else:
        name, rule = _rule(sol)
        why = ("no committed engine case of this kernel, alpha, k and mass"
               + ("" if sol.get("scheme", "summation") == "summation" else f" with --scheme {sol['scheme']}"))
        if verdict is not None:
            c = verdict["case"]
            where = f"N = {c['layers']}, Re = {c['re']:.3g}"
            if not case_ok:
                why = f"the committed tolerances are all above eps0 = {eps0:.4g}"
            elif verdict["cheapest"] is None:
                why = f"the nearest committed case ({where}) has no feasible c0 at {verdict['eps_tol']:g}"
            else:
                plateau = "a plateau of equal cost below c0x = 2 nu/h - U"
                why = (f"the nearest committed case ({where}) is in another time-step regime ("
                       + (f"that case has {plateau}; this scene has none" if sol.get("c0x") is None
                          else f"this scene has {plateau}; that case has none") + ")")
        c0 = rule["c0"]
        steps, limit = _steps(sol, c0)
        rec.update(c0_over_U=c0 / U, c0=c0, basis="rule", source=f"{LABELS[name]}, not measured", reason=why,
                   mach=U / c0, steps_vs_10U=steps, dt_limit=limit)
        rec["warnings"] = _warnings(rec, sol, folder)
        return rec
    c0 = best["c0_over_U"] * U
    steps, limit = _steps(sol, c0)
    rec.update(c0_over_U=best["c0_over_U"], c0=c0, mach=U / c0, eps_max=best["eps_max"],
               u_err_l2=best["u_err_l2"], steps_vs_10U=steps, dt_limit=limit,
               failed_above=_larger_failed(_study(rec["file"], folder), best["c0_over_U"], rec["eps_tol"]))
    rec["warnings"] = _warnings(rec, sol, folder)
    return rec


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
    steps, limit = _steps(sol, c0)
    rec.update(basis="measured", measured=True, c0_over_U=ans["c0_over_U"], c0=c0, mach=U / c0,
               eps_max=ans["eps_max"], u_err_l2=ans["u_err_l2"], steps_vs_10U=steps, dt_limit=limit,
               failed_above=ans["failed_above"])
    if ans["eps_tol"] < eps0 * (1 - 1e-9):  # the runs past the committed top were stopped early: refine at eps0
        rec["tune_command"] = tune_command(sol, eps0)
    rec["warnings"] = _warnings(rec, sol, folder)
    return rec


def expected_tune_time(N: int, folder=None, re: float | None = None, studies: list | None = None) -> dict | None:
    """What a ``c0tool tune`` of this scene is expected to take, from the committed study's own
    timings: the median wall time of its scenes at this N and Re, else at this N, else at
    every N, with how many (``same_N``, ``same_re``) and the committed tunes' ``N_range``.

    Re matters as much as N: the committed N = 16 tunes took 4.4 to 15 min at Re = 10 (5
    tunes), 26 and 43 min at Re = 100 and 36 min at Re = 1 (monaghan), whose viscous limit
    doubles the steps of a run."""
    import statistics

    times = [(s.summary["layers"], s.re, s.summary.get("tune_wall_time_s"))
             for s in (load_studies(folder) if studies is None else studies)]
    times = [(n, r, t) for n, r, t in times if isinstance(t, (int, float)) and t > 0]
    same_n = [(r, t) for n, r, t in times if n == N]
    same_re = [t for r, t in same_n if re is not None and math.isclose(r, re, rel_tol=1e-9)]
    pool = same_re or [t for _, t in same_n] or [t for *_, t in times]
    if not pool:
        return None
    return {"median_s": statistics.median(pool), "scenes": len(pool), "same_N": bool(same_n),
            "same_re": bool(same_re), "N_range": [min(n for n, *_ in times), max(n for n, *_ in times)]}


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
    is this scene, its tolerance is eps0 and its c0 is this one (to 1e-6): then
    ``feasible``, ``eps_max``, ``u_err_l2``, ``eps_tol`` and ``source``; else None.
    """
    if c0_over_U is None or verdict is None or not verdict.get("this_scene"):
        return None
    c = (verdict.get("criteria") or {}).get("paper") or {}
    if (c.get("c0_over_U") is None or c.get("feasible") is None  # None: that tune did not run it
            or not math.isclose(c["c0_over_U"], c0_over_U, rel_tol=1e-6)
            or not math.isclose(verdict["eps_tol"], eps0, rel_tol=1e-9)):
        return None
    return {"feasible": bool(c["feasible"]), "eps_max": c.get("eps_max"), "u_err_l2": c.get("u_err_l2"),
            "eps_tol": verdict["eps_tol"], "source": verdict["source"]}
