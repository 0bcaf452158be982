"""The study figures README and docs/engine.md quote are the committed results files' own
(issue 18, item 8; README's longer text moved to docs/engine.md).

Each figure is computed here from reports/tune/*.json (or from the time-step rule) and
must appear in the text, formatted as it prints it. A sentence that drifts from the files
fails this test.
"""

from __future__ import annotations

import json
import math
import re
import statistics
from pathlib import Path


import pytest

from c0tool.engine.search import plateau_end
from c0tool.engine.tune import TuneCase

ROOT = Path(__file__).resolve().parents[1]
TUNE = ROOT / "reports" / "tune"
README = " ".join(" ".join((ROOT / name).read_text(encoding="utf-8") for name in ("README.md", "docs/engine.md")).split())


def study(stem: str) -> dict:
    return json.loads((TUNE / f"{stem}.json").read_text())


def at(doc: dict, eps_tol: float) -> dict:
    return next(v for v in doc["summary"]["by_tolerance"] if math.isclose(v["eps_tol"], eps_tol))


def run_at(doc: dict, c0: float) -> dict:
    return next(r for r in doc["summary"]["runs"] if math.isclose(r["c0_over_U"], c0, rel_tol=1e-12))


def quoted(text: str) -> None:
    assert " ".join(text.split()) in README, text


def test_the_plateau_ends_readme_gives():
    c10 = plateau_end(1.0, TuneCase("morris", N=10, re=10.0).viscosity[0])
    c16 = plateau_end(1.0, TuneCase("morris", N=16, re=10.0).viscosity[0])
    quoted(f"{c10:.2f} U at N = 10 and {c16:.2f} U at N = 16")
    # "the committed runs on both sides of c0x meet 1 %", in all four ideal Re = 10 scenes it names
    for kernel in ("monaghan", "morris"):
        for N in (10, 16):
            doc = study(f"{kernel}_summation_N{N}_re10_a0.1_k1_j0_mrho0")
            c0x = TuneCase(kernel, N=N, re=10.0).c0x
            runs = sorted(doc["summary"]["runs"], key=lambda r: r["c0_over_U"])
            below = max((r for r in runs if r["c0_over_U"] <= c0x), key=lambda r: r["c0_over_U"])
            above = min((r for r in runs if r["c0_over_U"] > c0x), key=lambda r: r["c0_over_U"])
            assert below["eps_max"] <= 0.01 and above["eps_max"] <= 0.01, (kernel, N)


def test_the_re_100_and_jitter_figures_of_the_opening():
    a01 = at(study("monaghan_summation_N10_re100_a0.1_k1_j0_mrho0"), 0.01)["cheapest"]
    a002 = at(study("monaghan_summation_N10_re100_a0.02_k1_j0_mrho0"), 0.01)["cheapest"]
    quoted(f"{a01['c0_over_U']:.2g} U at Re = 100 (monaghan, N = 10) with a velocity error of "
           f"{100 * a01['u_err_l2']:.0f} %")
    quoted(f"{a002['c0_over_U']:.2g} U with {100 * a002['u_err_l2']:.2g} % at alpha = 0.02")
    # every committed seed of the disordered starts at 1 and 2 % of d, never one seed alone
    import statistics

    seeds = [json.loads(f.read_text()) for f in sorted(TUNE.glob("monaghan_summation_N16_re10_a0.1_k1_j0.0[12]s*_mrho0.json"))]
    cheap = [at(d, 0.01)["cheapest"]["c0_over_U"] for d in seeds]
    quoted(f"about {statistics.median(cheap):.0f} U ({min(cheap):.3g} to {max(cheap):.3g} U over {len(seeds)} seeds) "
           "from starts disordered by 1 or 2 % of d")
    every = [json.loads(f.read_text()) for f in sorted(TUNE.glob("*_j0.0*s*_mrho0.json"))]  # every disordered start
    ten = [next(r for r in d["runs"] if math.isclose(r["params"]["c0"], 10.0)) for d in every]
    measured = [f"{100 * e:.3g} %" for e in sorted(r["eps_max"] for r in ten if not r.get("stopped_early"))]
    assert all(r["eps_max"] > 0.01 for r in ten)  # 10 U missed 1 % in every one
    assert all(r["eps_max"] > 0.02 * (1 - 1e-3) for r in ten if r.get("stopped_early"))
    words = dict(enumerate("zero one two three four five six seven eight nine ten eleven twelve".split()))
    listed = ", ".join(measured[:-1]) + (" and " if len(measured) > 1 else "") + measured[-1]
    quoted(f"from every disordered start ({listed} for {words[len(measured)]} of the {words[len(ten)]} seeds; the "
           f"other {words[len(ten) - len(measured)]} were stopped early past 2 %)")


def test_the_bands_of_the_re_100_scenes():
    doc = study("monaghan_summation_N10_re100_a0.02_k1_j0_mrho0")
    band = [r for r in doc["summary"]["runs"] if 0.1 <= r["c0_over_U"] <= 1.0]
    lo, hi = min(r["c0_over_U"] for r in band), max(r["c0_over_U"] for r in band)
    e_lo, e_hi = min(r["eps_max"] for r in band), max(r["eps_max"] for r in band)
    quoted(f"the runs at {lo:.2f} to {hi:.2f} U compress by {100 * e_lo:.2g} to {100 * e_hi:.3g} %")
    low = at(doc, 0.01)["feasible_ranges"][0]
    quoted(f"a feasible band at {low[0]:.2g} to {low[1]:.2g} U lies below them")


def test_the_worked_tune_of_the_first_scene():
    doc = study("monaghan_summation_N16_re10_a0.1_k1_j0_mrho0")
    summary = doc["summary"]
    v = at(doc, 0.01)
    paper, ten = v["criteria"]["paper"], v["criteria"]["rule_10U"]
    p_run, t_run = run_at(doc, paper["c0_over_U"]), run_at(doc, ten["c0_over_U"])
    cheap = v["cheapest"]
    c0x = TuneCase("monaghan", N=16, re=10.0).c0x
    assert cheap["c0_over_U"] == pytest.approx(c0x) and all(
        t["cheapest"]["c0_over_U"] == pytest.approx(c0x) for t in summary["by_tolerance"])
    quoted(f"`reports/tune/monaghan_summation_N16_re10_a0.1_k1_j0_mrho0.json`): {len(doc['runs'])} runs, "
           f"{summary['runs_used']} of which the answer rests on")
    (lo, hi), = v["feasible_ranges"]
    quoted(f"every c0 in [{lo:.3g}, {hi:.3g}] U passed")
    quoted(f"the paper's c0 ({paper['c0_over_U']:.3g} U) gave {100 * p_run['eps_max']:.3g} %")
    quoted(f"up to c0x = {c0x:.3g} U, which met all three tolerances: max eps {100 * cheap['eps_max']:.2g} %, "
           f"velocity error {100 * cheap['u_err_l2']:.2g} %, at {1.0 / run_at(doc, c0x)['dt']:.3g} steps per unit time")
    # the earlier search's answer: the largest plateau run below c0x
    earlier = max((r for r in summary["runs"] if r["dt_limit"] == "viscous" and r["c0_over_U"] < c0x),
                  key=lambda r: r["c0_over_U"])
    quoted(f"had taken {earlier['c0_over_U']:.3g} U (max eps {100 * earlier['eps_max']:.2g} %, velocity error "
           f"{100 * earlier['u_err_l2']:.2g} %)")
    quoted(f"passed with {100 * t_run['eps_max']:.2g} % and a velocity error of {100 * t_run['u_err_l2']:.3g} %, "
           f"at {ten['steps_vs_cheapest']:.3g} times the steps per unit time")
    first, regen = doc["sessions"][0], next(x for x in doc["sessions"] if x.get("new_runs") == 1)
    quoted(f"{first['wall_time_s']:.0f} s for the earlier search, {regen['wall_time_s']:.0f} s for the "
           f"regeneration's c0x run")


def test_readme_no_longer_says_what_the_files_contradict():
    for wrong in ("0.44 to 1.4 U", "near 0.2-2 U", "for the smallest tolerance)", "`tune_wall_time_s` is their sum"):
        assert wrong not in README, wrong
    assert re.search(r"smallest paper's c0 \(eq\. 34; the smallest is that of the largest tolerance\)", README)


def test_the_study_status_readme_gives_is_the_files():
    """README's count of the study's done scenes is the plan's own status over reports/tune."""
    from c0tool.study.calibration import load_studies, unfinished_scans
    from c0tool.study.speed import plan_status

    status = plan_status(load_studies(TUNE), unfinished=unfinished_scans(TUNE))
    quoted(f"The committed study holds {sum(s['done'] for s in status)} of the {len(status)} scenes of its plan")
    from c0tool.report.build import _left

    left = _left(status)
    # an unfinished scene's time so far is taken off its expected time, as the report's is
    assert left["spent"] == len(unfinished_scans(TUNE))
    assert left["scenes"] == len(status) - sum(s["done"] for s in status)
    if left["scenes"] and left["estimated"]:
        quoted(f"Of the {left['scenes']} left, the {left['timed']} at an N already timed would take about "
               f"{left['hours']:.2g} h on this machine's 2 cores")
    elif left["timed"]:  # what is left already overran its expected time: no hours to quote
        quoted(f"Of the {left['scenes']} left, the {left['overrun']} at an N already timed "
               f"{'has' if left['overrun'] == 1 else 'have'} already run longer than expected")
        assert "would take about" not in README
    if left["scenes"]:
        if left["untimed"]:
            quoted(f"no tune at N = {', '.join(map(str, left['untimed_N']))} is committed yet")
        else:  # every N left is timed: README must not say one is not
            assert "is committed yet" not in README


def disorder_text(L: dict) -> str:
    """README's disordered-start bullet as the lessons give it: per lattice scene, each
    amplitude (largest first) with its seeds' median and range at 1 %, or that none met it."""
    def amplitude(j):
        seeds = f"{j['seeds']} seed{'s' if j['seeds'] > 1 else ''}"
        if j["cheapest"] is None:
            return f"at {100 * j['jitter']:g} % of d, {seeds}, no c0 of {'their scans' if j['seeds'] > 1 else 'its scan'} met 1 %"
        short = "" if j["feasible_seeds"] == j["seeds"] else f"; {j['seeds'] - j['feasible_seeds']} found none"
        if j["seeds"] == 1 or not j["range"]:
            return f"at {100 * j['jitter']:g} % of d, {seeds}, {j['cheapest']:.3g} U{short}"
        # the answer is what every seed met, never one seed's or the median (which may have failed in a seed)
        every = (f"{j['every_seed']:.3g} U met it in every seed, with a velocity error of "
                 f"{100 * j['every_seed_u_err'][0]:.3g} to {100 * j['every_seed_u_err'][1]:.3g} %"
                 if j["every_seed"] else "no c0 met it in every seed")
        return (f"at {100 * j['jitter']:g} % of d, {seeds}: {every} (the seeds' own cheapest {j['range'][0]:.3g} to "
                f"{j['range'][1]:.3g} U, median {j['cheapest']:.3g} U{short})")

    groups = {}
    for j in L["jitter"]:
        groups.setdefault(j["base"], []).append(j)
    parts = [f"{base} (lattice start {js[0]['base_cheapest']:.3g} U): "
             + "; ".join(amplitude(j) for j in sorted(js, key=lambda j: -j["jitter"]))
             for base, js in sorted(groups.items())]
    return "- **Disordered start**, the cheapest c0 at 1 %: " + "; ".join(parts) + "."


def alpha_text(L: dict) -> str:
    """README's alpha = 0.02 clause as the lessons give it: each scene's cheapest at 1 % with its
    velocity error, and where runs above the cheapest failed, the span they failed over."""
    every = [a for a in L["alpha"] if a["alpha"] == 0.02]
    lows = [a for a in every if a["cheapest"] is not None]
    assert lows
    said = [f"{a['cheapest']:.3g} U with {100 * a['u_err']:.2g} % ({', '.join(a['scene'].split(', ')[:2])})" for a in lows]
    text = "at alpha = 0.02 it was " + (", ".join(said[:-1]) + " and " if len(said) > 1 else "") + said[-1]
    banded = [a for a in lows if a["failed_above"]]
    if banded:
        lo, hi = min(a["failed_above"][0] for a in banded), max(a["failed_above"][1] for a in banded)
        which = "each" if len(banded) == len(lows) else f"{len(banded)} of them"
        text += f", {which} at the bottom of a band (larger c0 failed, from {lo:.3g} U up to as much as {hi:.3g} U)"
    nowhere = [", ".join(a["scene"].split(", ")[:2]) for a in every if a["cheapest"] is None]
    if nowhere:
        text += "; no c0 met it in " + " or ".join(nowhere)
    return text + "; there alpha c0 h, not c0, sets the velocity error."


def test_what_the_study_teaches_in_readme_is_the_files():
    """README's lessons are the report's, computed from the committed results files."""
    from c0tool.report.build import speed_section

    L = speed_section(TUNE)["lessons"]
    pl, ac = L["regimes"]["plateau"], L["regimes"]["acoustic"]

    def span(v, unit="", scale=1.0):
        a, b = (f"{scale * x:.3g}" for x in v)
        return f"{a}{unit}" if a == b else f"{a} to {b}{unit}"

    assert L["eps"] == 0.01
    quoted(f"(c0x = 2 nu/h - U > 0; {pl['scenes']} scenes): the cheapest feasible c0 was {span(pl['cheapest'], ' U')}, "
           f"exactly c0x in {pl['at_c0x']} of the {pl['met']} that met 1 %, at {span(pl['cost_vs_10U'])} times the "
           f"steps of 10 U, with a velocity error of {span(pl['u_err'], ' %', 100)}.")
    quoted(f"(the smallest feasible c0 was {span(pl['smallest_over_paper'])} times it)")
    assert pl["paper_met"] and all(", Re 1" in s and s.endswith("Re 1") for s in pl["paper_met"])
    rising = pl["paper_rising"]
    assert [g["scene"] for g in rising] == pl["paper_met"]  # every one of them still rising at the paper's c0
    (periods,) = {g["periods"] for g in rising}
    last = [g["peaks"][1] for g in rising]
    quoted(f"except at Re = 1, where the paper's c0 met 1 % over the window, though its compaction was still rising "
           f"(to {span([min(last), max(last)], ' %', 100)} in the last of {periods} periods).")
    # whether every c0 of those scans met it, read from their runs (morris N 24, Re 1 failed from 7.07 U)
    from c0tool.study.calibration import load_studies, scene_label
    from c0tool.study.table import cell_at

    scans = {scene_label(s.summary["kernel"], s.summary["layers"], s.re, alpha=s.summary["alpha"], k=s.summary["k"],
                         scheme=s.case.get("scheme", "summation"), jitter=s.case.get("jitter"),
                         mass=s.case.get("mass", "rho0")): s for s in load_studies(TUNE)}
    failing = {lab: sorted((r for r in scans[lab].results if r.fails(0.01)), key=lambda r: r.c0) for lab in pl["paper_met"]}
    clean = [lab for lab, f in failing.items() if not f]
    if len(clean) == len(failing):
        quoted("Every c0 of those scans met 1 %.")
    for lab, f in failing.items():
        if f:
            ten = next((r for r in scans[lab].results if abs(r.c0 - 10) < 1e-9), None)
            quoted(f"Every c0 of {len(clean)} of those {len(failing)} scans met 1 %, but in {lab} the runs from "
                   f"{f[0].c0:.3g} to {f[-1].c0:.3g} U failed it (up to {100 * max(r.eps_max for r in f):.3g} %"
                   + (f"; the 10 U rule's 10 U: {100 * ten.eps_max:.3g} %" if ten is not None and ten in f else "")
                   + ")")
            below = [r.c0 for r in scans[lab].results if r.c0 < f[0].c0]
            above = [r.c0 for r in scans[lab].results if r.c0 > f[-1].c0]
            assert below and above and all(r in f for r in scans[lab].results if f[0].c0 <= r.c0 <= f[-1].c0)
            quoted(f"the runs at {min(below):.3g} to {max(below):.3g} U and from {min(above):.3g} U meeting it "
                   f"(none ran between {max(below):.3g} and {f[0].c0:.3g} U).")
            # the late jump from the failures up, against the steady rise below them
            up = [r for r in scans[lab].results if r.c0 >= f[0].c0]
            low = [r for r in scans[lab].results if r.c0 < f[0].c0]
            (n,) = {len(r.eps_max_by_period) for r in scans[lab].results}
            early = [e for r in up for e in r.eps_max_by_period[:-1]]
            last = [r.eps_max_by_period[-1] for r in up]
            assert min(last) > 3 * max(max(r.eps_max_by_period[:-1]) for r in up)  # each jumped past every earlier max
            assert all(list(r.eps_max_by_period) == sorted(r.eps_max_by_period) for r in low)  # rising, no jump
            assert all(r.eps_max_by_period[-1] < 2 * r.eps_max_by_period[-2] for r in low)
            stopped = [r for r in up if not r.complete]
            top_tol = max(t["eps_tol"] for t in scans[lab].summary["by_tolerance"])
            assert all(r.eps_max_by_period[-1] > top_tol for r in stopped)  # stopped once past the top tolerance
            quoted(f"Every run there from {f[0].c0:.3g} U jumped in the last of the {n} periods, met or failed"
                   + (f" ({len(stopped)} of them were stopped early once past {100 * top_tol:g} %, their last max a "
                      "lower bound)" if stopped else "") + f": its max "
                   f"was {100 * min(early):.2g} to {100 * max(early):.3g} % over the first two and {100 * min(last):.2g} "
                   f"to {100 * max(last):.3g} % in the last, its min fell to {100 * max(r.eps_min for r in up):.3g} to "
                   f"{100 * min(r.eps_min for r in up):.3g} %, while the runs at {min(r.c0 for r in low):.3g} to "
                   f"{max(r.c0 for r in low):.3g} U rose steadily (to {100 * min(r.eps_max for r in low):.3g} to "
                   f"{100 * max(r.eps_max for r in low):.3g} %).")
            ans = cell_at(scans[lab], 0.01)["c0"]
            assert ans < 1 and ans == min(r.c0 for r in low)
            quoted(f"So its answer, {ans:.3g} U, lies below the flow speed (Mach {1 / ans:.2g}, which solve warns of)")
            # the two c0 run again over twice the window (reports/verify/long_window, c0tool verify --json)
            long = ROOT / "reports" / "verify" / "long_window"
            top, low_run = (json.loads((long / f"morris_N24_re1_c0_{c:g}.json").read_text(encoding="utf-8"))
                            for c in (max(r.c0 for r in scans[lab].results), round(ans, 4)))
            assert top["window"]["periods"] == low_run["window"]["periods"] == 2 * n
            assert low_run["c0_over_U"] == ans and top["c0_over_U"] == max(r.c0 for r in scans[lab].results)
            per = top["measured"]["eps_max_by_period"]
            committed = scans[lab].result_at(top["c0_over_U"]).eps_max_by_period
            assert not top["within_eps0"] and low_run["within_eps0"] and top["eps0"] == low_run["eps0"] == 0.01
            lp = low_run["measured"]["eps_max_by_period"]
            assert lp[:n] == pytest.approx(list(scans[lab].result_at(ans).eps_max_by_period), rel=1e-4)  # reproduced, to 1.3e-5
            rises = [b - a for a, b in zip(lp, lp[1:])]
            assert all(r > 0 for r in rises) and max(rises) < 1.5 * min(rises)  # a steady rise
            quoted(f"Run over {2 * n:g} periods (`reports/verify/long_window/`), {top['c0_over_U']:.3g} U failed 1 %: "
                   + ", ".join(f"{100 * e:.2g}" if e < 1e-3 else f"{100 * e:.3g}" for e in per[:-1])
                   + f" and {100 * per[-1]:.3g} % per period (the committed run's third: {100 * committed[-1]:.2g} %), "
                   f"min {100 * top['measured']['eps_min']:.3g} %; {ans:.3g} U met it, rising by about "
                   f"{100 * statistics.median(rises):.1g} % a period, to {100 * lp[-1]:.3g} % in the sixth (min "
                   f"{100 * low_run['measured']['eps_min']:.3g} %).")
    for g in pl["paper_gap"]:  # a band at the bottom of the scan, the paper's c0 above it failing
        quoted(gap_text(g))
    quoted(f"(c0x <= 0; {ac['scenes']} scenes, {ac['met']} met 1 %): the cheapest was {span(ac['cheapest'], ' U')}, at "
           f"{span(ac['cost_vs_10U'])} times the steps of 10 U, with a velocity error of {span(ac['u_err'], ' %', 100)}")
    assert ac["met_both"] == 0  # no c0 met a 1 % velocity tolerance at alpha = 0.1
    # every committed alpha = 0.02 scene (the plan runs one per kernel and N at Re = 100), none left out
    assert all(", Re 100," in a["scene"] for a in L["alpha"] if a["alpha"] == 0.02)
    quoted(alpha_text(L))
    assert L["jitter"]
    quoted(disorder_text(L))


def wcsph_text() -> str:
    """README's WCSPHScheme bullet as the lessons over the committed table give it: each scene's
    cheapest at 1 % beside the summation density's, per Re (with the velocity errors where the
    acoustic limit binds), and monaghan N 10, Re 10 at 0.5 %."""
    from c0tool.study.calibration import load_studies
    from c0tool.study.lessons import regime_lessons
    from c0tool.study.speed import plan_status
    from c0tool.study.table import engine_table

    studies = load_studies(TUNE)
    rows = engine_table(studies, (0.005, 0.01), (None, 0.01))
    at1 = regime_lessons(rows, eps=0.01, studies=studies)["scheme"]

    def one(w, with_u):
        name = ", ".join(w["scene"].removesuffix(" (wcsph)").split(", ")[:2])
        got = f"{w['cheapest']:.3g} U" if w["cheapest"] else "none"
        base = (f"{w['base_cheapest']:.3g} U" if w["base_cheapest"] else
                "none" if w["base"] is not None else "not committed yet")
        u = (f", velocity error {100 * w['u_err']:.3g} % ({100 * w['base_u_err']:.3g} %)"
             if with_u and w["cheapest"] and w["base_cheapest"] else "")
        more = ""
        if w["cheapest"] and w["failed_above"]:  # a band: larger c0 failed (the answer may stand alone)
            lo, hi = w["failed_above"]
            more += f", larger c0 failed ({lo:.3g} U)" if math.isclose(lo, hi) else f", larger c0 failed ({lo:.3g} to {hi:.3g} U)"
        if w["unstable"]:  # runs that blew up (PySPH's continuity density can fly apart)
            more += f", its run{'s' if len(w['unstable']) > 1 else ''} at " + (
                ", ".join(f"{c:.3g}" for c in w["unstable"][:-1]) + " and " if len(w["unstable"]) > 1 else "") + (
                f"{w['unstable'][-1]:.3g} U blew up")
        return f"{name}: {got} ({base}){u}{more}"

    def re_of(w):  # "monaghan, N 10, Re 100 (wcsph)" -> 100.0
        return float(w["scene"].split(", Re ")[1].split()[0].rstrip(","))

    parts = []
    for re_, regime in sorted({(re_of(w), w["regime"]) for w in at1}):
        ws = [w for w in at1 if re_of(w) == re_]
        where = ("on the plateau, where every c0 up to c0x costs the same step" if regime == "plateau" else
                 "where the acoustic limit binds, with the velocity errors")
        parts.append(f"At Re = {re_:g} ({where}): " + "; ".join(one(w, regime != "plateau") for w in ws))
    (mon,) = [w for w in regime_lessons(rows, eps=0.005)["scheme"] if w["scene"].startswith("monaghan, N 10, Re 10 ")]
    return (f"- **PySPH's WCSPHScheme** (continuity density, Tait EOS; {len(at1)} scenes), its cheapest at 1 % "
            f"and, in brackets, the summation density's. " + ". ".join(parts)
            + f". At 0.5 % monaghan, N 10, Re 10 needed {mon['cheapest']:.3g} U, against {mon['base_cheapest']:.3g} U.")


def rarefaction_text(L: dict) -> str:
    """README's bullet on the density below rho0, as the lessons give it: how many scenes fell
    below rho0 by more than 1 % at their c0 meeting 1 %, by how much, and which met |eps| <= 1 %."""
    R = L["rarefaction"]
    low = sorted(R["rarefied"], key=lambda x: x["eps_min"])
    met = [x for x in R["rarefied"] if x["abs"] is not None]
    none = [x for x in R["rarefied"] if x["abs"] is None]
    tops = sorted({f"{x['scan_top']:.3g}" for x in none}, key=float)
    text = (f"- **Below rho0**, which the tolerance does not bound (it bounds max(rho/rho0 - 1); the summation "
            f"density's cut-off EOS puts p = 0 below rho0): at the c0 meeting 1 %, {len(low)} of the {R['scenes']} "
            f"scenes that have one fell below rho0 by more than 1 %, by {-100 * low[-1]['eps_min']:.3g} to "
            f"{-100 * low[0]['eps_min']:.3g} % (the most: {low[0]['scene']}). Bounding |rho/rho0 - 1| by 1 % too "
            "(`--metric abs`), ")
    text += "; ".join(f"{x['scene']} met it at {x['abs']:.3g} U" for x in met)
    if none:
        text += (", and " if met else "") + (f"the other {len(none)}" if met else f"all {len(none)}") + (
            f" met it nowhere in their scans (up to {tops[0]}" + (f" to {tops[-1]}" if len(tops) > 1 else "") + " U)")
    return text + ". `solve` warns where this holds at the c0 it recommends."


def floor_text(L: dict) -> str:
    """README's bullet on the lattice's own compaction, as the lessons give it."""
    F = L["floor"]
    lo, same = F["least"], F["same"]
    return (f"- **The lattice's own compaction is no floor in the engine** (the c0 -> infinity limit of the paper's "
            f"lattice): its particles relax from the lattice, and in {F['below']} of the {F['scenes']} lattice-start "
            f"summation scenes a run compressed less than its own lattice's, the least {lo['ratio']:.3g} times it ({lo['scene']}, at "
            f"{lo['c0_over_U']:.3g} U). wendland-c2 with the mass of rho0 at k = 1 (lattice "
            f"{100 * same['floor']:.3g} %) compressed no less than {100 * same['eps_max']:.3g} % in any run of its "
            f"{same['scenes']} scenes. tune searches a tolerance below it, and solve answers from the runs.")


def gap_text(g: dict) -> str:
    """README's sentence on a plateau scene whose scan bottom met 1 % and whose paper c0 did not."""
    return (f"In {g['scene']} the bottom of the scan, {g['bottom']:.3g} U, met 1 %, but the paper's c0 above it, "
            f"{g['paper']:.3g} U, did not ({100 * g['eps_paper']:.3g} %).")


def growth_text(L: dict) -> str:
    """README's bullet on the compaction that had not settled in the window, as the lessons give it."""
    G = L["growth"]
    jumps = [x for x in G["rising"] if x["jumps"]]
    text = (f"- **Not settled in the window** (three periods): at the c0 meeting 1 %, in {len(G['rising'])} of the "
            f"{G['scenes']} scenes that have one the max per period, carried one more period at its last rise, "
            "passes 1 %, or jumped threefold in the last (" + "; ".join(f"{x['scene']} at {x['c0']:.3g} U" for x in G["rising"]) + ").")
    for x in jumps:
        j = x["jumps"]
        text += (f" In {x['scene']}, {j['count']} run{'s' if j['count'] != 1 else ''} from {j['c0_over_U'][0]:.3g} to "
                 f"{j['c0_over_U'][1]:.3g} U compressed {100 * j['before'][0]:.3g} to {100 * j['before'][1]:.3g} % in "
                 f"the earlier periods and {100 * j['after'][0]:.3g} to {100 * j['after'][1]:.3g} % in the last.")
    return text + " A verdict holds for the simulated time measured; `solve` warns where this holds at its c0."


def test_the_growth_lesson_in_readme_is_the_files():
    """README's bullet on the window: the lessons over the committed files."""
    from c0tool.report.build import speed_section

    L = speed_section(TUNE)["lessons"]
    assert L["growth"]["rising"]
    quoted(growth_text(L))


def test_the_floor_lesson_in_readme_is_the_files():
    """README's bullet on the lattice's own compaction: the lessons over the committed files."""
    from c0tool.report.build import speed_section

    L = speed_section(TUNE)["lessons"]
    assert L["floor"]["least"]["ratio"] < 1
    quoted(floor_text(L))


def test_the_rarefaction_lesson_in_readme_is_the_files():
    """README's bullet on the density below rho0: the lessons over the committed files."""
    from c0tool.report.build import speed_section

    L = speed_section(TUNE)["lessons"]
    assert L["rarefaction"]["rarefied"]
    quoted(rarefaction_text(L))


def test_the_wcsph_lessons_in_readme_are_the_files():
    """README's WCSPHScheme bullet: each scene's cheapest beside the summation density's, from
    the lessons over the committed table."""
    quoted(wcsph_text())


def test_the_disordered_start_answer_readme_gives(run_cli):
    """README's solve --jitter example is solve's own answer from the committed seeds."""
    rec = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--jitter", "0.01", "--json")[1])["recommendation"]
    lattice = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                                 "--json")[1])["recommendation"]
    own = ", ".join(f"{p['cheapest_c0_over_U']:.3g}" for p in rec["disordered"]["seeds"])
    quoted(f"gives {rec['c0_over_U']:.3g} U, the cheapest c0 that met 1 % in each of its "
           f"{len(rec['disordered']['seeds'])} seeds (their own cheapest: {own} U), against "
           f"{lattice['c0_over_U']:.3g} U from the lattice")


def test_each_variant_is_set_beside_the_scene_of_its_own_h_over_d():
    """A variant (alpha, scheme, start, mass) is compared with the ideal scene of the same kernel,
    N, Re and k: the k = 1.3 scenes, whose file names sort first, stood in for the k = 1 ones
    (the seeds were set beside 0.204 U instead of the lattice start's 1.77 U)."""
    from c0tool.report.build import speed_section

    def cheapest_at(path, eps):
        s = json.loads(path.read_text())["summary"]
        v = next(v for v in s["by_tolerance"] if math.isclose(v["eps_tol"], eps))
        return v["cheapest"]

    sp = speed_section(TUNE)
    variants = sp["facts"]["variants"]
    assert len(variants) >= 10
    for x in variants:
        k = 1.3 if ", k 1.3" in x["label"] else 1
        assert (", k 1.3" in x["base"]) == (k == 1.3), x
        name = f"{x['kernel']}_summation_N{x['layers']}_re{x['re']:g}_a0.1_k{k:g}_j0_mrho0.json"
        mine = cheapest_at(TUNE / name, sp["eps0"])
        if mine is None:
            assert x["base_cheapest"] is None, x
        else:
            assert math.isclose(x["base_cheapest"]["c0_over_U"], mine["c0_over_U"]), x


def test_the_disordered_answer_carries_its_velocity_error_from_the_seed_files():
    """README and the report give the c0 every seed met with the velocity error the seeds measured
    there (10 to 12 % for monaghan, N 16: a practitioner acting on 17.7 U should know), read here
    from each seed's results file."""
    from c0tool.report.build import speed_section

    L = speed_section(TUNE)["lessons"]
    seen = 0
    for j in L["jitter"]:
        if not j["every_seed"]:
            assert j["every_seed_u_err"] is None
            continue
        kernel = j["base"].split(",")[0]
        tag = f"{kernel}_summation_N16_re10_a0.1_k1_j{j['jitter']:g}s"
        errs = []
        for f in sorted(TUNE.glob(f"{tag}*_mrho0.json")):
            run = next(r for r in json.loads(f.read_text())["runs"]
                       if math.isclose(r["params"]["c0"], j["every_seed"], rel_tol=1e-9))
            errs.append(run["u_err_l2"])
        assert len(errs) == j["seeds"] > 1
        assert j["every_seed_u_err"] == pytest.approx([min(errs), max(errs)])
        quoted(f"{j['every_seed']:.3g} U met it in every seed, with a velocity error of {100 * min(errs):.3g} to "
               f"{100 * max(errs):.3g} %")
        seen += 1
    assert seen >= 3


@pytest.mark.parametrize("spent, words", [
    (None, "; the 1 at an N already timed would take about 0.5 h"),
    (1000.0, "; the 1 at an N already timed would take about 0.22 h"),
    (5000.0, "; the 1 at an N already timed has already run longer than expected, on a machine shared with other "
             "work, so its rest is not estimated."),
])
def test_the_plans_time_left_reads_right_when_what_is_left_overran(spent, words):
    """With one scene left whose sessions already overran its expected time, the report said it
    'would take about 0 h': its rest is not known, and it says so; otherwise the rest is given."""
    import jinja2

    from c0tool.report.build import _left

    plan = [{"done": True, "expected_s": None, "N": 10},
            {"done": False, "expected_s": 1800.0, "spent_s": spent, "N": 24, "expected_basis": "kernel",
             "fit_error": None}]
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(ROOT / "templates")))
    text = env.from_string('{% import "_prose.j2" as p %}{{ p.speed_plan(sp) }}').render(
        sp={"done": 1, "plan": plan, "left": _left(plan)})
    text = " ".join(text.split())
    assert "Left: 1 scene;" in text and words in text and "about 0 h" not in text
