"""The committed study replayed: every goal gives the committed answer on every committed scene.

The replay engine (:mod:`c0tool.engine.replay`) answers a run from the committed results
files in reports/tune: exactly where a c0 was run, by log-c0 interpolation between its
neighbours otherwise. The expected answers are read from the committed runs here, not
from the search under test:

* cheapest, where a plateau exists: if both committed runs around c0x pass a tolerance,
  the answer is c0x itself (any c0 below it costs the same, and interpolation between two
  passing runs passes); otherwise it is the crossing above c0x that the committed runs
  bracket, (failing run, lowest passing run], located as both searches locate a crossing:
  the answer passes, lies above the committed failing run and at most ``rel_tol`` above
  the committed passing one, and the new search has a failing run within ``rel_tol``
  below it;
* cheapest on a plateau whose c0x fails, where a criterion's c0 below c0x (which every
  search runs) passes: a passing c0 at c0x's cost;
* cheapest without a plateau: in the committed bracket of the lowest passing run;
* smallest: the lower end of the committed feasible range that holds c0x, in its bracket;
* map: the committed runs themselves (bisection repeats them exactly), so the committed
  feasible ranges, and a cheapest of the same cost as the committed one.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from c0tool.core.errors import InputError
from c0tool.engine.replay import ReplayEngine
from c0tool.engine.runner import SimulatedRunner
from c0tool.engine.search import margin
from c0tool.engine.spec import RunResult
from c0tool.engine.tune import TuneCase, criteria_c0, steps_per_time, tune

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "reports" / "tune"
CASE_FIELDS = ("kernel", "scheme", "N", "re", "nu", "alpha", "k", "jitter", "seed", "mass", "reference", "points",
               "rel_tol", "c0_min", "c0_max", "window_periods", "ncols", "t_settle", "max_steps", "u_err_tol",
               "eps_tols", "criteria")  # the criteria's c0 are scan points: the replay searches as the study did
_DOCS = {p.name: json.loads(p.read_text()) for p in sorted(FOLDER.glob("*.json"))}
SCENES = [name for name, doc in _DOCS.items() if "summary" in doc]


def _kind(doc: dict) -> tuple:
    """What a scene exercises in the searches: scheme, start, k, alpha, mass, regime, and whether a
    run blew up (the kernel and N only move the numbers)."""
    c = doc["case"]
    return (c.get("scheme"), bool(c.get("jitter")), c.get("k"), c.get("alpha"), c.get("mass"),
            doc["summary"].get("c0x") is not None, any(not r["stable"] for r in doc["runs"]))


#: the first scene of each kind replays in the default suite, every scene in the slow step: the
#: study adds scenes, and each costs about 0.3 s a goal, while a new kind is what can break a search
SAMPLE = {next(n for n in SCENES if _kind(_DOCS[n]) == k) for k in {_kind(_DOCS[n]) for n in SCENES}}
EVERY_SCENE = [pytest.param(n, marks=() if n in SAMPLE else pytest.mark.slow) for n in SCENES]


@pytest.fixture(scope="module")
def engine():
    return ReplayEngine(FOLDER)


def committed(name: str):
    doc = _DOCS[name]
    case = {k: doc["case"][k] for k in CASE_FIELDS if k in doc["case"]}
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"] if "+" not in r["key"]), key=lambda r: r.c0)
    return doc, case, runs


def lowest_pass_bracket(runs, ok, above: float = 0.0):
    """(failing neighbour below or None, lowest passing run) among committed runs above ``above``."""
    prev = None
    for r in runs:
        if r.c0 <= above * (1 + 1e-9):
            prev = r
            continue
        if ok(r):
            return prev, r
        prev = r
    return None


def expected_cheapest(case: TuneCase, runs, e: float):
    """('c0x', c0x), ('plateau', c0x), ('bracket', lo, hi) or ('none',): the answer the committed runs give."""
    ok = lambda r: case.passes(r, e)  # noqa: E731
    c0x = case.c0x
    if c0x is not None and c0x >= runs[-1].c0:
        # the plateau holds the whole scan (Re = 1, N = 16: c0x = 26.7 U above the 25 U top):
        # every c0 of it costs the same, and the search's plateau edge is the scan's top run
        if ok(runs[-1]):
            return ("c0x", runs[-1].c0)
        found = lowest_pass_bracket(runs, ok)
    elif c0x is not None:
        below = max((r for r in runs if r.c0 <= c0x), key=lambda r: r.c0)
        above = min((r for r in runs if r.c0 > c0x), key=lambda r: r.c0)
        if ok(below) and ok(above):
            return ("c0x", c0x)
        # every search runs the criteria's c0; one on the plateau that passes costs what c0x
        # costs (monaghan wcsph N = 16, Re = 10: c0x = 1.77 U fails 2 %, the paper's 0.0634 U meets it)
        crit = [c for tol in case.eps_tols for c in criteria_c0(case, tol).values() if c]
        if any(r.c0 <= c0x and ok(r) and any(math.isclose(r.c0, c, rel_tol=1e-9) for c in crit) for r in runs):
            return ("plateau", c0x)
        found = lowest_pass_bracket(runs, ok, above=c0x)
    else:
        found = lowest_pass_bracket(runs, ok)
    if found is None:
        return ("none",)
    lo, hi = found
    return ("bracket", lo.c0 if lo is not None else None, hi.c0)


def check(answer, expected, what, res=None, e=None, exact=True):
    if expected[0] == "none":
        assert answer is None, what
    elif expected[0] == "plateau":  # a passing run below c0x, at c0x's cost
        assert answer is not None and answer.c0 <= expected[1] * (1 + 1e-12) and res.case.passes(answer, e), what
        assert cost(res.case, answer.c0) == pytest.approx(cost(res.case, expected[1]), rel=1e-9), what
    elif expected[0] == "c0x" and exact:
        # c0x, unless another run the search made costs the same (the viscous plateau) and
        # compresses less: the tie rule takes the smaller joint margin (at Re = 1 the 10 U run
        # compressed 0.191 % against c0x's 0.199 %)
        assert answer is not None, what
        plateau = cost(res.case, expected[1])
        tied = [r for r in res.runs if res.case.passes(r, e) and cost(res.case, r.c0) == pytest.approx(plateau, rel=1e-9)]
        best = min(tied, key=lambda r: margin(r, e, res.case.u_err_tol, res.case.reference))
        assert answer.c0 == pytest.approx(best.c0, rel=1e-12), what
        assert any(r.c0 == pytest.approx(expected[1], rel=1e-12) for r in tied), what  # c0x was run and met it
    elif expected[0] == "c0x":  # a plateau run of the same cost and a smaller joint margin may win
        assert answer is not None and answer.c0 <= expected[1] * (1 + 1e-12), what
        assert cost(res.case, answer.c0) == pytest.approx(cost(res.case, expected[1]), rel=1e-9), what
    else:
        _, lo, hi = expected
        assert answer is not None, what
        tol = 1 + res.case.rel_tol
        assert (lo is None or answer.c0 > lo * (1 + 1e-12)) and answer.c0 <= hi * tol, (what, lo, answer.c0, hi)
        if lo is not None:  # the new search closed its own bracket below the answer
            below = [r.c0 for r in res.runs if r.c0 < answer.c0 and not res.case.passes(r, e)]
            assert below and answer.c0 / max(below) <= tol * (1 + 1e-12), (what, below, answer.c0)


def cost(case: TuneCase, c0: float) -> float:
    """Steps per unit time of c0 in this case (the rule's, as tune's verdict counts it)."""
    from c0tool.core.timestep import time_step

    return time_step(c0, 1.0, case.h, case.viscosity[0]).steps_per_time()


@pytest.mark.parametrize("name", EVERY_SCENE)
def test_cheapest_gives_the_committed_answer(engine, name):
    doc, fields, runs = committed(name)
    case = TuneCase(**fields)
    # replayed with the workers it ran with, on the replay clock: with 2 workers the search asks
    # for runs in the order they finish, and one worker can walk another path (monaghan N16 Re100
    # wcsph: 25 runs serially, through c0 between 10 U and the run at 13.7 U that blew up, which
    # the replay can only interpolate; 24 on 2 workers, as committed)
    jobs = max((int(x.get("jobs") or 1) for x in doc.get("sessions", [])), default=1)
    res = tune(case, engine=engine, runner=SimulatedRunner(engine, jobs=jobs))
    for v in res.verdicts:
        check(v.cheapest, expected_cheapest(case, runs, v.eps_tol), (name, v.eps_tol), res, v.eps_tol)
    assert len(res.runs) <= len(runs)  # never more runs than the committed map


@pytest.mark.parametrize("name", EVERY_SCENE)
def test_smallest_gives_the_lower_end_of_the_committed_range(engine, name):
    doc, fields, runs = committed(name)
    case = TuneCase(**fields, find="smallest")
    res = tune(case, engine=engine)
    for v in res.verdicts:
        check(v.cheapest, expected_cheapest(case, runs, v.eps_tol), (name, v.eps_tol), res, v.eps_tol, exact=False)
        if v.cheapest is None:
            continue
        ok = lambda r: case.passes(r, v.eps_tol)  # noqa: E731
        # the committed range that holds the answer, and the failing run just below it
        inside = [r for r in runs if r.c0 <= v.cheapest.c0 * (1 + 1e-9)]
        start = len(inside)
        while start > 0 and ok(inside[start - 1]):
            start -= 1
        low = inside[start].c0 if start < len(inside) else v.cheapest.c0
        below = inside[start - 1].c0 if start > 0 else None
        # the range that holds the answer (a scene may have another feasible band below it:
        # Re = 1, N = 16 meets 0.5 % at 0.051-0.090 U, fails up to 0.37 U and meets it again)
        smallest = max(lo for lo, _ in v.ranges if lo <= v.cheapest.c0 * (1 + 1e-9))
        tol = 1 + case.rel_tol
        assert smallest <= low * tol and (below is None or smallest > below), (name, v.eps_tol, below, smallest, low)


@pytest.mark.parametrize("name", EVERY_SCENE)
def test_map_repeats_the_committed_runs_and_ranges(engine, name):
    doc, fields, runs = committed(name)
    case = TuneCase(**{**fields, "criteria": "all"}, find="map")
    try:
        res = tune(case, engine=engine)
    except InputError as exc:  # a scene tuned only by a faster goal: no map scan to repeat
        assert "outside the committed runs" in str(exc) and doc["case"].get("find") not in (None, "map")
        return
    # a map repeats a map's runs exactly (bisection in log c0); a scene that only the faster
    # goals made was refined by secant steps, so the map's bisection lands between its runs
    mapped = any(s.get("find") in (None, "map") for s in doc["sessions"])
    if mapped:
        replayed = [r for r in res.runs if not r.details["replay"]["interpolated"]]
        interpolated = [r for r in res.runs if r.details["replay"]["interpolated"]]
        assert {round(r.c0, 12) for r in replayed} == {round(r.c0, 12) for r in runs}
        # the map adds c0x to the scan; it is interpolated unless the committed file has run it
        ran_c0x = case.c0x is not None and any(math.isclose(r.c0, case.c0x, rel_tol=1e-9) for r in runs)
        assert [r.c0 for r in interpolated] == pytest.approx([case.c0x] if case.c0x and not ran_c0x else [])
    for v, old in zip(res.verdicts, doc["summary"]["by_tolerance"]):
        assert v.eps_tol == old["eps_tol"]
        # the lower ends are the science; an upper end is the top of whichever scan made the
        # summary (the study's resumed --find smallest scans to a lower top than the old map)
        lows, old_lows = [lo for lo, _ in v.ranges], [lo for lo, _ in old["feasible_ranges"]]
        if mapped:
            assert lows == pytest.approx(old_lows)
        else:  # the same crossings, each inside the bracket the committed runs give it
            assert len(lows) == len(old_lows), (name, v.eps_tol, lows, old_lows)
            for a, b in zip(lows, old_lows):
                below = [r.c0 for r in runs if r.c0 < b * (1 - 1e-9)]
                if below and b / below[-1] > (1 + case.rel_tol) * (1 + 1e-9):
                    # a crossing the committed search did not refine (--find smallest refines the
                    # band holding the answer only; morris N10 Re100 alpha 0.02 has a second band
                    # from 14.1 U): the map refines it, inside (failing run, committed lower end]
                    assert below[-1] < a <= b * (1 + 1e-9), (name, v.eps_tol, a, below[-1], b)
                else:  # refined by both searches: the same crossing to within rel_tol
                    assert abs(math.log(a / b)) <= math.log1p(case.rel_tol) * (1 + 1e-9), (name, v.eps_tol, a, b)
        if old["cheapest"] is None:
            assert v.cheapest is None
        else:  # the same cost: on the plateau c0x or a committed run of equal steps per unit time
            cost = steps_per_time(case, v.cheapest)
            old_run = min(runs, key=lambda r: abs(r.c0 - old["cheapest"]["c0"]))
            if mapped or not any(math.isclose(old_run.c0, b, rel_tol=1e-9) for b in old_lows):
                assert cost == pytest.approx(steps_per_time(case, old_run), rel=1e-9)
            else:  # a committed crossing where the cost rises with c0 (c0x <= 0): the map's cheapest
                # is the same crossing, which the map located (checked above) between the committed runs
                i = next(i for i, b in enumerate(old_lows) if math.isclose(old_run.c0, b, rel_tol=1e-9))
                assert v.cheapest.c0 == pytest.approx(lows[i], rel=1e-12), (name, v.eps_tol, v.cheapest.c0, lows)


@pytest.mark.parametrize("name, expected", [
    # the committed runs' own velocity errors: the crossing of 1 % between these two runs
    ("monaghan_summation_N10_re10_a0.1_k1_j0_mrho0.json", (1.103, 1.501)),
    ("morris_summation_N10_re10_a0.1_k1_j0_mrho0.json", (2.214, 4.425)),
    ("morris_summation_N16_re10_a0.1_k1_j0_mrho0.json", (2.067, 4.226)),
    ("monaghan_summation_N10_re100_a0.1_k1_j0_mrho0.json", None),  # u error >= 3.9 % in every committed run
])
def test_a_one_percent_velocity_tolerance_moves_the_cheapest(engine, name, expected):
    doc, fields, runs = committed(name)
    # the committed tolerances, so that the scan is the committed one: with --eps 0.01 alone the
    # scan's points move, and the morris N = 10 band (about 3.5 to 5.3 U) falls between two of them
    res = tune(TuneCase(**{**fields, "u_err_tol": 0.01}), engine=engine)
    c = next(v for v in res.verdicts if v.eps_tol == 0.01).cheapest
    if expected is None:
        assert c is None and min(r.u_err_l2 for r in runs) > 0.01
    else:
        assert expected[0] < c.c0 <= expected[1] * (1 + 1e-9) and c.u_err_l2 <= 0.01 and c.eps_max <= 0.01


def test_the_replay_engine_says_what_it_interpolated(engine):
    doc, fields, runs = committed("morris_summation_N16_re10_a0.1_k1_j0_mrho0.json")
    case = TuneCase(**fields)
    exact = engine(case.params(runs[3].c0))
    assert exact.eps_max == runs[3].eps_max and not exact.details["replay"]["interpolated"]
    mid = engine(case.params(math.sqrt(runs[3].c0 * runs[4].c0)))
    assert mid.details["replay"]["interpolated"] and mid.details["replay"]["between"] == [runs[3].c0, runs[4].c0]
    assert min(runs[3].eps_max, runs[4].eps_max) <= mid.eps_max <= max(runs[3].eps_max, runs[4].eps_max)
    with pytest.raises(ValueError):
        engine(case.params(runs[-1].c0 * 2))  # nothing is extrapolated


def test_the_morris_target_on_the_replay_clock(engine):
    """The issue's command, modelled from the committed runs' own wall times (2 workers, one
    compile of 12 s): the answer c0x after one run; smallest within 5 % of 0.0945 U in at
    most half of the committed 26 runs."""
    doc, fields, runs = committed("morris_summation_N16_re10_a0.1_k1_j0_mrho0.json")
    fields = {**{k: v for k, v in fields.items() if k != "criteria"}, "eps_tols": (0.01,)}  # the command's own criteria
    res = tune(TuneCase(**fields), engine=engine, runner=SimulatedRunner(engine, jobs=2, compile_s=12.0))
    assert res.headline.cheapest.c0 == pytest.approx(1.7713, abs=1e-4)
    assert res.time_to_answer_s <= 60 and len(res.runs) == 2  # c0x and the 10 U rule
    small = tune(TuneCase(**fields, find="smallest"), engine=engine)
    low = min(lo for lo, _ in small.headline.ranges)
    assert abs(low / 0.09446 - 1) <= 0.05 and len(small.runs) <= 26 // 2
