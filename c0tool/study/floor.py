"""The lattice's own compaction against what the engine's runs compressed.

The undisturbed lattice moving exactly as the ideal flow compresses eps_kin (``solve``'s
``eps_kinematic``, :func:`c0tool.engine.tune.lattice_floor`): the c0 -> infinity limit of the
paper's lattice, which no c0 gets below there. A running simulation's particles relax from
the lattice, and the committed study measured less than it: monaghan at h/d = 1.3, N = 10,
Re = 100 (eps_kin 0.588 %) compressed 0.293 % at 14.1 U. So a tolerance below eps_kin is no
proof that no c0 meets it; this module says what the committed runs reached, over the study
and for one kernel, k and mass. Pure, apart from reading the committed studies.
"""

from __future__ import annotations

import math
from typing import Optional

from .calibration import load_studies, scene_label

__all__ = ["below_floor", "floor_words"]


def _floor_of(s) -> Optional[float]:
    """The lattice's own compaction of a committed scene: its summary's, else computed from its
    case (summaries older than the field lack it); None where it is no reference."""
    if (got := s.summary.get("lattice_floor")) is not None:
        return got
    from ..engine.tune import TuneCase, lattice_floor

    c = s.case
    return lattice_floor(TuneCase(kernel=c["kernel"], N=c["N"], re=c.get("re"), nu=c.get("nu"), k=c.get("k", 1.0),
                                  mass=c.get("mass", "rho0"), reference=c.get("reference", "rho0"),
                                  jitter=c.get("jitter", 0.0), scheme=c.get("scheme", "summation"),
                                  metric=c.get("metric", "max")))


def below_floor(kernel: str, k: float, mass: str, folder=None, studies: Optional[list] = None) -> dict:
    """What the committed lattice-start summation runs compressed against their lattice's own
    compaction (the ``lattice_floor`` their summaries record).

    Returns
    -------
    dict
        ``least``: over every such scene, the smallest ratio max eps / eps_kin of a complete run,
        as ``ratio``, ``scene`` (its label) and ``c0_over_U``, or None; ``below``: how many scenes
        had a run below their eps_kin, of ``scenes``; ``same``: for this ``kernel``, ``k`` and
        ``mass``, ``scenes``, their lattice's ``floor`` and the least ``eps_max`` and ``ratio`` of their stable runs (a run
        stopped early counts with its running max, a lower bound on its own: no run compressed
        less than that least; None where none is committed). ``studies`` (the committed ones)
        replaces reading ``folder``.
    """
    least, below, scenes, same = None, 0, 0, {"scenes": 0, "eps_max": None, "ratio": None, "floor": None}
    for s in (load_studies(folder) if studies is None else studies):
        floor = _floor_of(s)
        if floor is None or not floor > 0:
            continue
        if (s.summary["kernel"], s.case.get("mass", "rho0")) == (kernel, mass) and math.isclose(s.summary["k"], k):
            stable = [r.eps_max for r in s.results if r.stable and not r.truncated and math.isfinite(r.eps_max)]
            if stable:
                same["scenes"] += 1
                if same["eps_max"] is None or min(stable) < same["eps_max"]:
                    same.update(eps_max=min(stable), ratio=min(stable) / floor, floor=floor)
        runs = [r for r in s.results if r.complete and math.isfinite(r.eps_max)]
        if not runs:
            continue
        scenes += 1
        r = min(runs, key=lambda r: r.eps_max)
        ratio = r.eps_max / floor
        below += ratio < 1.0
        if least is None or ratio < least["ratio"]:
            c = s.summary
            least = {"ratio": ratio, "c0_over_U": r.c0, "scene": scene_label(
                c["kernel"], c["layers"], s.re, alpha=c["alpha"], k=c["k"], scheme=s.case.get("scheme", "summation"),
                mass=s.case.get("mass", "rho0"))}
    return {"least": least, "below": below, "scenes": scenes, "same": same}


def floor_words(eps0: float, floor: float, kernel: str, k: float, mass_words: str, mass: str,
                folder=None) -> str:
    """The warning on a tolerance at or below the lattice's own compaction: what the paper's
    lattice says and what the committed runs reached."""
    got = below_floor(kernel, k, mass, folder)
    same = got["same"]
    text = (f"eps0 = {eps0:g} is at or below the lattice's own compaction, {100 * floor:.3g} %, which the paper's lattice "
            "cannot get below, but a running simulation's particles relax from the lattice. "
            + (f"In the {same['scenes']} committed scene(s) of {kernel} at k = {k:g} with {mass_words} no run compressed "
               f"less than {100 * same['eps_max']:.3g} % ({same['ratio']:.3g} times their lattice's)" if same["scenes"] else
               f"No scene of {kernel} at k = {k:g} with {mass_words} is committed"))
    if (lo := got["least"]) is not None:
        text += (f"; over the study, in {got['below']} of the {got['scenes']} committed lattice-start summation scenes a "
                 f"run compressed less than its own lattice's compaction, the least {lo['ratio']:.3g} times it "
                 f"({lo['scene']}, {lo['c0_over_U']:.3g} U)")
        if lo["ratio"] * floor > eps0:  # the study's best relaxation, applied here, would still miss eps0
            text += (f", which here would leave {100 * lo['ratio'] * floor:.3g} %, above eps0: no committed run "
                     "relaxed this far below its lattice")
    return text
