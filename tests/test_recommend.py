"""What a practitioner acts on (issue 17): one recommended c0 with its evidence, the free
range below c0x, warnings on the recommendation itself, engine verdicts only beside the c0
the engine measured, the particle mass, and the scene named.

Engine results are real ``c0tool tune`` results files made on the fake engine
(:mod:`c0tool.engine.fake`) or the committed study (reports/tune); nothing here runs PySPH.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from c0tool.core.channel import viscosity
from c0tool.core.lattice import MASS_CHOICES
from c0tool.core.timestep import time_step
from c0tool.study.calibration import TUNE_DIR, load_studies


def _fake_tune(folder, **case):
    """A real tune results file, made by c0tool tune on the fake engine (every criterion
    measured, as the committed study does: --criteria all)."""
    from c0tool.engine.fake import FakeEngine
    from c0tool.engine.tune import TuneCase, tune

    tune(TuneCase(**{"criteria": "all", **case}), engine=FakeEngine(), out_dir=folder)
    return json.loads(next(folder.glob(f"{case['kernel']}_*N{case['N']}_*.json")).read_text())


def _text(out: str) -> str:
    return " ".join(out.split())


# -- c0x in solve ---------------------------------------------------------------------------------------

def test_solve_reports_c0x_and_null_where_the_cfl_limit_always_binds(run_cli):
    sol = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--json")[1])
    assert sol["c0x"] == pytest.approx(2 * sol["nu"] / (sol["k"] * sol["d"]) - sol["U"])
    assert sol["re"] == pytest.approx(10.0) and "from Re = 10" in sol["p_source"]
    sol = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json")[1])  # N = 20, Re = 100
    assert 2 * sol["nu"] - 1 < 0 and sol["c0x"] is None
    out = _text(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")[1])
    assert "Free range: up to c0x = 2 nu/h - U = 1.771 U" in out and "alpha c0 h" in out and "x nu" in out
    assert "No free range" in _text(run_cli("solve", "--kernel", "morris", "--eps", "0.01")[1])


# -- the particle mass --------------------------------------------------------------------------------------

def test_solves_mass_choices_are_the_core_and_engine_ones():
    from c0tool.cli.common import Mass
    from c0tool.engine.spec import MASS_CHOICES as ENGINE

    assert tuple(m.value for m in Mass) == MASS_CHOICES == ENGINE


def test_wendland_c2_headline_warnings_and_mass_agree(run_cli):
    """With the mass of (11) no committed run met 1 % (the lattice alone compresses 2.96 %); with the
    lattice mass the committed scene is feasible: the headline never recommends a c0 it then says
    cannot work."""
    args = ["solve", "--kernel", "wendland-c2", "--eps", "0.01", "--layers", "16", "--re", "10"]
    sol = json.loads(run_cli(*args, "--json")[1])
    rec = sol["recommendation"]
    assert sol["eps_kinematic"] > 0.01 and rec["c0"] is None and rec["basis"] == "measured"
    assert "no c0 of the committed scan" in rec["reason"]
    assert any("no c0 can meet this tolerance on the paper's lattice" in w for w in sol["warnings"])
    lattice = sol["eps_kinematic_by_mass"]["lattice"]
    (w,) = [w for w in rec["warnings"] if "at or below the lattice's own compaction" in w]
    assert lattice < 0.01 and f"{100 * lattice:.3g} %" in w
    out = _text(run_cli(*args)[1])
    assert "no c0 to recommend" in out and "use c0" not in out.split("Free range")[0]
    assert run_cli("-q", *args)[1].strip() == "none"
    sol = json.loads(run_cli(*args, "--mass", "lattice", "--json")[1])
    rec = sol["recommendation"]
    committed = next(s for s in load_studies(TUNE_DIR) if s.case.get("mass") == "lattice"
                     and s.summary["kernel"] == "wendland-c2")
    best = next(v for v in committed.summary["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
    assert rec["basis"] == "measured" and rec["c0_over_U"] == best["c0_over_U"] and rec["u_err_l2"] == best["u_err_l2"]
    assert sol["eps_kinematic"] == lattice and not any("no c0 can meet" in w for w in sol["warnings"])
    assert not any("at or below the lattice's own compaction" in w for w in rec["warnings"])
    assert run_cli("solve", "--kernel", "morris", "--mass", "bogus")[0] == 2


# -- one answer with its evidence ---------------------------------------------------------------------------

def test_the_first_line_is_the_recommendation_with_its_evidence(run_cli):
    """The committed morris N = 16, Re = 10 scene: the first line gives c0, its file, Mach, the
    measured compaction and velocity error and the steps against 10 U, each from the results file
    and the time-step rule."""
    args = ["solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10"]
    sol = json.loads(run_cli(*args, "--json")[1])
    rec = sol["recommendation"]
    study = next(s for s in load_studies(TUNE_DIR) if s.source == rec["file"])
    best = next(v for v in study.summary["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
    assert rec["basis"] == "measured" and rec["this_scene"] and rec["c0_over_U"] == best["c0_over_U"]
    assert (rec["eps_max"], rec["u_err_l2"]) == (best["eps_max"], best["u_err_l2"])
    assert rec["mach"] == pytest.approx(1 / best["c0_over_U"])
    h, nu = 1.0, viscosity(10.0, 16)
    assert rec["steps_vs_10U"] == pytest.approx(time_step(10, 1, h, nu).dt / time_step(best["c0_over_U"], 1, h, nu).dt)
    for key in ("c0_over_U", "source", "mach", "eps_max", "u_err_l2", "steps_vs_10U"):
        assert key in rec
    first = run_cli(*args, env={"COLUMNS": "1000"})[1].splitlines()[0]
    for fragment in (f"use c0 = {best['c0_over_U']:.4g} U", "measured in this scene", rec["file"],
                     f"Mach {rec['mach']:.3g}", f"max compaction {100 * best['eps_max']:.3g} %",
                     f"velocity error {100 * best['u_err_l2']:.3g} %",
                     f"{rec['steps_vs_10U']:.3g} x the steps per unit time of c0 = 10 U"):
        assert fragment in first, fragment
    assert run_cli("-q", *args)[1].strip() == f"{best['c0_over_U']:.6g}"


def test_without_a_committed_case_the_rule_is_marked_not_measured(run_cli, tmp_path):
    env = {"C0TOOL_TUNE_DIR": str(tmp_path)}
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.02", "--json", env=env)[1])
    rec = sol["recommendation"]
    assert sol["engine"] is None and rec["basis"] == "rule" and rec["eps_max"] is None and not rec["measured"]
    assert rec["c0_over_U"] == pytest.approx(1 / math.sqrt(0.02))
    assert rec["tune_command"] == "c0tool tune --kernel monaghan --layers 20 --re 100 --eps 0.02"
    out = _text(run_cli("solve", "--kernel", "monaghan", "--eps", "0.02", env=env)[1])
    assert "not measured" in out.split(" Free range")[0] and rec["tune_command"] in out


#: how the warning that a recommendation is a lattice start's begins (tested on its own below)
DISORDER = "this c0 is for particles started on the perfect lattice (solve's start without --jitter)"


#: the starts of the rarefaction warnings, measured and predicted (tests/test_rarefaction.py checks them)
RAREFIED = ("the density falls below rho0", "how far the density falls below rho0")


def _own(warnings: list[str]) -> list[str]:
    """The warnings on this recommendation's velocity, Mach number and band (not the disordered-start
    one, nor the rarefaction one)."""
    return [w for w in warnings if not w.startswith((DISORDER, *RAREFIED))]


def test_supersonic_and_velocity_error_warnings_are_on_the_recommendation(run_cli):
    """Issue 17's quoted cases: monaghan N = 10, Re = 100 recommends 6.6 U at a velocity error of
    37 % (warned, with the study's alpha = 0.02 figure read from its file); at alpha = 0.02 it
    recommends 0.053 U, Mach 19 (warned as supersonic)."""
    args = ["solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "100"]
    rec = json.loads(run_cli(*args, "--json")[1])["recommendation"]
    low = next(s for s in load_studies(TUNE_DIR) if s.summary["alpha"] == 0.02 and s.summary["layers"] == 10
               and s.summary["kernel"] == "monaghan")
    low_best = next(v for v in low.summary["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
    assert rec["u_err_l2"] > 0.05 and not rec["u_err_tol_given"]
    (w,) = _own(rec["warnings"])
    assert "above 5 %" in w and "alpha c0 h" in w and low.source in w
    assert f"{low_best['c0_over_U']:.3g} U with a velocity error of {100 * low_best['u_err_l2']:.3g} %" in w
    # --u-err moves the threshold: above the measured error there is no warning
    assert _own(json.loads(run_cli(*args, "--u-err", "0.5", "--json")[1])["recommendation"]["warnings"]) == []
    assert run_cli(*args, "--u-err", "-1")[0] == 2
    rec = json.loads(run_cli(*args, "--alpha", "0.02", "--json")[1])["recommendation"]
    assert rec["c0_over_U"] == low_best["c0_over_U"] and rec["mach"] > 1
    assert any("supersonic" in w and "pressure-driven" in w for w in rec["warnings"])
    out = _text(run_cli(*args, "--alpha", "0.02")[1])
    assert "warning: the recommended c0" in out.split(" Free range")[0]


# -- the engine's verdict belongs to the c0 it measured ------------------------------------------------------

_VERDICT = re.compile(r"= ([0-9.e+-]+) U: (meets|does not meet) ")


def _verdict_lines(out: str) -> dict[float, str]:
    lines = {}
    for ln in out.splitlines():
        m = _VERDICT.search(ln)
        if m:
            lines[float(m.group(1))] = m.group(2)
    return lines


@pytest.mark.parametrize("N, eps", [(8, 0.02), (16, 0.01)])
def test_each_printed_verdict_belongs_to_the_c0_printed_beside_it(run_cli, tmp_path, N, eps):
    """Issue 17's case (monaghan N = 8, Re = 10, eps 0.02, with a tune dir): solve's paper c0
    (Laplacian seed) is not the one the engine ran (Laplacian morris, as tune computes it). Every
    verdict line names the c0 of the results file's criterion, the engine's paper c0 that solve
    computes is that number, and solve's seed c0 gets no verdict."""
    doc = _fake_tune(tmp_path, kernel="monaghan", N=N, re=10.0, eps_tols=(eps,))
    crit = doc["summary"]["by_tolerance"][0]["criteria"]
    args = ["solve", "--kernel", "monaghan", "--layers", str(N), "--re", "10", "--eps", str(eps)]
    env = {"C0TOOL_TUNE_DIR": str(tmp_path), "COLUMNS": "1000"}
    sol = json.loads(run_cli(*args, "--json", env=env)[1])
    seed, engine = sol["c0"], sol["paper_engine"]
    assert engine["laplacian"] == "morris" and engine["c0_over_U"] == pytest.approx(crit["paper"]["c0_over_U"],
                                                                                     rel=1e-12)
    assert not math.isclose(seed, engine["c0"], rel_tol=0.05)  # two different numbers
    assert engine["verdict"]["feasible"] is crit["paper"]["feasible"]
    out = run_cli(*args, env=env)[1]
    verdicts = _verdict_lines(out)
    assert verdicts, out
    for c0, said in verdicts.items():
        name = next(n for n, c in crit.items() if math.isclose(c["c0_over_U"], c0, rel_tol=1e-3))
        assert said == ("meets" if crit[name]["feasible"] else "does not meet"), (c0, said)
    assert not any(math.isclose(c0, seed, rel_tol=1e-3) for c0 in verdicts)  # no verdict on the seed c0
    seed_line = next(ln for ln in out.splitlines() if f"{seed:.4g} U: not run by the engine" in ln)
    assert "Laplacian seed" in seed_line
    paper_line = next(ln for ln in out.splitlines() if "Laplacian morris, as tune computes it" in ln)
    assert f"{crit['paper']['c0_over_U']:.4g} U" in paper_line


def test_another_scenes_verdict_is_never_shown_as_this_ones(run_cli, tmp_path):
    _fake_tune(tmp_path, kernel="monaghan", N=8, re=10.0, eps_tols=(0.02,))
    env = {"C0TOOL_TUNE_DIR": str(tmp_path), "COLUMNS": "1000"}
    args = ["solve", "--kernel", "monaghan", "--layers", "9", "--re", "10", "--eps", "0.02"]
    sol = json.loads(run_cli(*args, "--json", env=env)[1])
    assert sol["paper_engine"]["verdict"] is None and not sol["engine"]["this_scene"]
    out = run_cli(*args, env=env)[1]
    assert "Engine verdict of another scene" in out and "for that scene" in out
    engine_c0 = sol["paper_engine"]["c0_over_U"]
    assert f"{engine_c0:.4g} U: not run by the engine" in out  # this scene's own paper c0: no verdict


# -- the command line ---------------------------------------------------------------------------------------

def test_a_single_valued_option_given_twice_is_refused(run_cli):
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--eps", "0.02")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "--eps" in err
    assert run_cli("solve", "--kernel", "morris", "--eps=0.01", "--eps", "0.02")[0] == 2
    assert run_cli("table", "--kernels", "morris", "--kernels", "monaghan", "--json")[0] == 0  # repeatable


def test_the_summary_names_the_scene_it_answered(run_cli):
    out = run_cli("solve", "--kernel", "morris", "--eps", "0.01", env={"COLUMNS": "1000"})[1]
    assert out.startswith("Summary for eps0 = 0.01 (morris, N = 20, Re = 100, alpha = 0.1, k = 1, summation density): ")
    # a committed case of another time-step regime (Re = 10: a viscous plateau) is never quoted;
    # one of this regime (no plateau) may be, as another scene's beside the rule
    rec = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json")[1])["recommendation"]
    first = out.splitlines()[0]
    if rec["basis"] == "rule" and rec["nearest"] is not None:
        assert rec["nearest"]["case"]["re"] >= 50 and "Another scene's c0, not the answer" in first  # acoustic, like Re = 100
    elif rec["basis"] == "model":  # inside the acoustic regime's fitted span (N 10 to 24 once N 24 was committed)
        assert "predicted, not measured" in first and "in the acoustic regime" in first
    else:
        assert rec["basis"] == "rule" and "another time-step regime" in first


def _study(name: str):
    return next(s for s in load_studies(TUNE_DIR) if s.source.endswith(name))


def _cheapest_meeting(study, eps0: float):
    """The run of a committed scan meeting eps0 that costs fewest steps per unit time (the real rule)."""
    h, nu = float(study.summary["k"]), float(study.summary["nu"])
    ok = [r for r in study.results if r.complete and r.eps_max <= eps0]
    return min(ok, key=lambda r: (1 / time_step(r.c0, 1.0, h, nu).dt, r.eps_max)) if ok else None


def test_a_committed_verdict_answers_only_the_tolerances_it_covers(run_cli):
    """A c0 that met 1 % meets 1.5 %: the committed 1 % verdict answers eps0 = 0.015 (named as
    such). Below every committed tolerance (0.5 %) the scene's own runs still answer: each run
    is judged at eps0 (a run stopped early passed 2 % first), the cheapest that met it is the
    answer, and where it lies on the viscous plateau no c0 costs less, so no refinement is offered."""
    args = ["solve", "--kernel", "morris", "--layers", "16", "--re", "10", "--json", "--eps"]
    rec = json.loads(run_cli(*args, "0.015")[1])["recommendation"]
    assert rec["basis"] == "measured" and rec["eps_tol"] == 0.01
    study = _study("morris_summation_N16_re10_a0.1_k1_j0_mrho0.json")
    c0x = 2 * float(study.summary["nu"]) / float(study.summary["k"]) - 1
    for eps0 in (0.003, 0.0005):
        sol = json.loads(run_cli(*args, f"{eps0:g}")[1])
        rec = sol["recommendation"]
        best = _cheapest_meeting(study, eps0)
        assert rec["basis"] == "measured" and rec["this_scene"] and rec["eps_tol"] == eps0
        assert rec["refined_at"] == 0.005 and rec["c0_over_U"] == pytest.approx(best.c0, rel=1e-12)
        assert rec["eps_max"] == pytest.approx(best.eps_max, rel=1e-12) and best.eps_max <= eps0
        on_plateau = best.c0 <= c0x * (1 + 1e-9)
        assert (rec["tune_command"] is None) == on_plateau, eps0
        if not on_plateau:
            assert rec["tune_command"] == f"c0tool tune --kernel morris --layers 16 --re 10 --eps {eps0:g}"
    assert _cheapest_meeting(study, 0.003).c0 <= c0x < _cheapest_meeting(study, 0.0005).c0  # both cases ran
    rec = json.loads(run_cli(*args, "1e-05")[1])["recommendation"]  # below every run
    assert rec["c0"] is None and rec["basis"] == "measured" and "met eps0 = 1e-05" in rec["reason"]
    assert rec["tune_command"] == "c0tool tune --kernel morris --layers 16 --re 10 --eps 1e-05"


def test_above_every_committed_tolerance_a_run_stopped_early_is_neither_a_pass_nor_a_failure(run_cli):
    """The search stops a run once its running max passes its largest tolerance (2 %): asked at
    5 %, such a run has not shown whether it meets it. It is no failure above the answer (solve
    said 'a larger c0 is not safe here' for runs stopped at 2.98 %), and where such runs are
    cheaper than the answer the summary says the answer is unrefined for them."""
    args = ["solve", "--kernel", "wendland-c2", "--eps", "0.05", "--json"]
    study = _study("wendland-c2_summation_N16_re10_a0.1_k1_j0_mrho0.json")
    stopped = [r for r in study.results if r.stopped_early is not None and r.stable and r.eps_max < 0.05]
    assert stopped  # runs stopped past 2 %, at a running max under 5 %
    rec = json.loads(run_cli(*args, "--layers", "16", "--re", "10")[1])["recommendation"]
    assert rec["failed_above"] is None or all(
        not any(math.isclose(r.c0, c, rel_tol=1e-12) for r in stopped) for c in rec["failed_above"]["c0_over_U"])
    assert not any("not safe" in w for w in rec["warnings"])
    study = _study("wendland-c2_summation_N10_re100_a0.1_k1_j0_mrho0.json")
    sol = json.loads(run_cli(*args, "--layers", "10", "--re", "100")[1])
    rec = sol["recommendation"]
    best = _cheapest_meeting(study, 0.05)
    assert rec["c0_over_U"] == pytest.approx(best.c0, rel=1e-12) and rec["refined_at"] == 0.02
    h, nu = float(study.summary["k"]), float(study.summary["nu"])
    cheaper = [r for r in study.results if time_step(r.c0, 1.0, h, nu).dt > time_step(best.c0, 1.0, h, nu).dt * (1 + 1e-9)
               and r.stopped_early is not None and r.stable and r.eps_max < 0.05]
    u = rec["unjudged_cheaper"]
    assert cheaper and u["count"] == len(cheaper)
    assert u["c0_over_U"] == pytest.approx([min(r.c0 for r in cheaper), max(r.c0 for r in cheaper)], rel=1e-12)
    text = " ".join(run_cli(*args[:-1], "--layers", "10", "--re", "100", env={"COLUMNS": "1000"})[1].split())
    assert f"{len(cheaper)} runs from {u['c0_over_U'][0]:.3g} to {u['c0_over_U'][1]:.3g} U, cheaper, were stopped early" in text


# -- the scheme the answer is for ----------------------------------------------------------------------

def test_solve_answers_for_the_scheme_asked_and_never_with_the_others(run_cli, tmp_path):
    """A wcsph scene answers ``--scheme wcsph`` only, and the summation scene the default only."""
    wcsph = _fake_tune(tmp_path, kernel="monaghan", N=10, re=10.0, eps_tols=(0.01,), scheme="wcsph")
    env = {"C0TOOL_TUNE_DIR": str(tmp_path), "COLUMNS": "1000"}
    args = ["solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "10"]
    sol = json.loads(run_cli(*args, "--scheme", "wcsph", "--json", env=env)[1])
    best = wcsph["summary"]["by_tolerance"][0]["cheapest"]
    assert sol["scheme"] == "wcsph" and sol["engine"]["source"] == "committed"
    assert sol["engine"]["case"]["scheme"] == "wcsph"
    assert sol["recommendation"]["basis"] == "measured" and sol["recommendation"]["c0_over_U"] == best["c0_over_U"]
    # the default (summation) has no committed case here: the rule, and the command that measures it
    sol = json.loads(run_cli(*args, "--json", env=env)[1])
    assert sol["scheme"] == "summation" and sol["engine"] is None and sol["recommendation"]["basis"] == "rule"
    assert "--scheme" not in sol["recommendation"]["tune_command"]
    # and the committed study (summation only, so far) does not answer wcsph with its summation scenes
    sol = json.loads(run_cli(*args, "--scheme", "wcsph", "--json")[1])
    assert sol["engine"] is None or sol["engine"]["case"]["scheme"] == "wcsph"
    if sol["engine"] is None:
        rec = sol["recommendation"]
        assert rec["basis"] == "rule" and rec["tune_command"].endswith("--scheme wcsph")
        out = _text(run_cli(*args, "--scheme", "wcsph", env=env | {"C0TOOL_TUNE_DIR": str(TUNE_DIR)})[1])
        assert "with the wcsph scheme" in out and "--scheme wcsph" in out


def test_a_results_file_is_read_again_when_it_changes(tmp_path):
    """load_studies parses each file once per process while it is unchanged (solve asks
    several times); a rewritten file is read again."""
    doc = _fake_tune(tmp_path, kernel="monaghan", N=10, re=10.0, eps_tols=(0.01,))
    (first,) = load_studies(tmp_path)
    assert load_studies(tmp_path)[0].summary is first.summary  # the same parse, not a new one
    path = next(tmp_path.glob("*.json"))
    doc["summary"]["alpha"] = 0.05
    path.write_text(json.dumps(doc, indent=2))  # a different size, and a new mtime
    (again,) = load_studies(tmp_path)
    assert again.summary["alpha"] == 0.05 and first.summary["alpha"] == 0.1


def test_a_prediction_warns_with_the_velocity_error_its_regime_measured(run_cli):
    """The model gives no velocity error; where the committed scenes of the regime measured one
    above the tolerance at their cheapest c0, solve says so, with their range."""
    sol = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "14", "--re", "100",
                             "--json")[1])
    rec = sol["recommendation"]
    if rec["basis"] != "model":
        pytest.skip("the committed study does not put this scene inside the model")  # it would be measured or refused
    acoustic = [s for s in load_studies(TUNE_DIR) if s.ideal and s.summary["alpha"] == 0.1 and s.summary["k"] == 1
                and s.summary.get("c0x") is None and s.summary["scheme"] == "summation"]
    cheapest = [next(v for v in s.summary["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"] for s in acoustic]
    errs = [c["u_err_l2"] for c in cheapest if c is not None]  # (wendland-c2 with mass rho0 meets nothing)
    assert errs and max(errs) > 0.05
    (w,) = [w for w in _own(rec["warnings"]) if w.startswith("the velocity error at the predicted c0 is not measured")]
    assert f"in the {len(errs)} committed scene(s) of the acoustic regime" in w
    assert f"{100 * min(errs):.3g} % to {100 * max(errs):.3g} %" in w
    assert f"above 5 % (the default without --u-err) in {sum(e > 0.05 for e in errs)} of them" in w


def test_the_expected_tune_time_comes_from_the_same_n_and_re_first():
    """At Re = 1 a tune takes several times one at Re = 10: the estimate uses the committed
    tunes of this N and Re where there are any, else this N, else every N."""
    import statistics

    from c0tool.study.recommend import expected_tune_time

    timed = [(s.summary["layers"], s.re, s.summary["tune_wall_time_s"]) for s in load_studies(TUNE_DIR)
             if s.summary.get("tune_wall_time_s")]
    at_16_re_1 = [t for n, r, t in timed if n == 16 and r == 1.0]
    got = expected_tune_time(16, TUNE_DIR, 1.0)
    assert got["same_re"] and got["scenes"] == len(at_16_re_1) > 0
    assert got["median_s"] == pytest.approx(statistics.median(at_16_re_1))
    assert got["median_s"] > 2 * expected_tune_time(16, TUNE_DIR, 10.0)["median_s"]
    other = expected_tune_time(16, TUNE_DIR, 3.0)  # no tune at Re = 3: this N's
    assert other["same_N"] and not other["same_re"] and other["scenes"] == sum(n == 16 for n, *_ in timed)


def test_the_disordered_starts_are_the_files_and_warned_on_every_recommendation(run_cli, tmp_path):
    """What the committed disordered starts needed at a tolerance, computed here from their
    files and their lattice twin's, is what solve reports beside every recommended c0."""
    from c0tool.study.caveats import disordered_starts

    jittered = [s for s in load_studies(TUNE_DIR) if s.case.get("jitter")]
    assert jittered  # the committed study has disordered starts
    for eps0 in (0.01, 0.015, 0.02):
        tol = max(t for t in (0.005, 0.01, 0.02) if t <= eps0)
        (e,) = [e for e in disordered_starts(eps0, TUNE_DIR) if e["scene"] == "monaghan, N 16, Re 10"]
        mine = [s for s in jittered if s.summary["kernel"] == "monaghan" and s.summary["layers"] == 16]
        verdicts = [next(v for v in s.summary["by_tolerance"] if v["eps_tol"] == tol) for s in mine]
        cheap = [v["cheapest"]["c0_over_U"] for v in verdicts if v["cheapest"]]
        base = next(s for s in load_studies(TUNE_DIR) if s.source == e["base_source"])
        assert not base.case.get("jitter") and base.summary["kernel"] == "monaghan" and base.summary["layers"] == 16
        b = next(v for v in base.summary["by_tolerance"] if v["eps_tol"] == tol)["cheapest"]["c0_over_U"]
        assert e["eps_tol"] == tol and e["seeds"] == len(mine) and e["feasible"] == len(cheap)
        assert e["cheapest"] == [min(cheap), max(cheap)] and e["base_cheapest"] == b
        assert e["factor"] == [min(cheap) / b, max(cheap) / b]
        assert e["rule_10U_met"] == sum(v["criteria"]["rule_10U"]["feasible"] for v in verdicts)
        assert sorted(e["jitters"]) == sorted({s.case["jitter"] for s in mine})
    # below every committed tolerance: the tightest committed one, said as such (the answer there
    # is now the lattice start's own runs, and the warning must not vanish with it)
    tight = disordered_starts(0.004, TUNE_DIR)
    assert tight and all(e["eps_tol"] == 0.005 for e in tight)
    rec = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.004", "--layers", "16", "--re", "10")["recommendation"]
    assert any("(at 0.005, the tightest tolerance committed: eps0 = 0.004 asks for no less)" in w for w in rec["warnings"])
    # the warning, on a measured answer, on another scene's and on a rule
    for args in (("--layers", "16", "--re", "10"), ("--layers", "20", "--re", "100"), ("--alpha", "0.05")):
        rec = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", *args, "--json")[1])["recommendation"]
        (w,) = [w for w in rec["warnings"] if w.startswith(DISORDER)]
        e = next(e for e in rec["disordered_start"] if e["scene"] == "monaghan, N 16, Re 10")
        assert f"{e['cheapest'][0]:.3g} to {e['cheapest'][1]:.3g} U" in w and "c0tool tune --jitter" in w
    # no disordered start committed: no such warning
    empty = tmp_path / "empty"
    empty.mkdir()
    rec = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--json",
                             env={"C0TOOL_TUNE_DIR": str(empty)})[1])["recommendation"]
    assert rec["disordered_start"] == [] and not any(w.startswith(DISORDER) for w in rec["warnings"])


# -- a new user's review (session 7): what the first lines must not get wrong ---------------------------

def _solve(run_cli, *args):
    code, out, err = run_cli("solve", *args, "--json")
    assert code == 0, err
    return json.loads(out)


def _committed(stem: str):
    return next(s for s in load_studies(TUNE_DIR) if s.source.endswith(stem + ".json"))


def test_wcsph_is_not_refused_by_the_summation_densitys_lattice_limit(run_cli):
    """wendland-c2's lattice alone compresses 2.96 % under a summation density; PySPH's
    WCSPHScheme runs met 1 % anyway, and that measured answer is the one given."""
    for N in (10, 16):
        s = _committed(f"wendland-c2_wcsph_N{N}_re10_a0.1_k1_j0_mrho0")
        best = next(v for v in s.summary["by_tolerance"] if v["eps_tol"] == 0.01)["cheapest"]
        args = ("--kernel", "wendland-c2", "--eps", "0.01", "--layers", str(N), "--re", "10")
        rec = _solve(run_cli, *args, "--scheme", "wcsph")["recommendation"]
        assert rec["basis"] == "measured" and rec["c0_over_U"] == best["c0_over_U"]
        assert run_cli("-q", "solve", *args, "--scheme", "wcsph")[1].strip() == f"{best['c0_over_U']:.6g}"
        summ = _solve(run_cli, *args)["recommendation"]  # the summation density: its scan met 1 % nowhere
        assert summ["basis"] == "measured" and summ["c0"] is None


def test_a_tolerance_above_the_committed_ones_is_judged_on_the_runs_themselves(run_cli):
    """eps0 = 5 % for wendland-c2 N16 Re10: no c0 met the committed 2 %, but its runs met 5 %;
    the answer is the run of its scan cheapest by the time step among those, said to be unrefined."""
    s = _committed("wendland-c2_summation_N16_re10_a0.1_k1_j0_mrho0")
    h, nu = s.summary["k"], s.summary["nu"]
    ok = [r for r in s.runs if r["eps_max"] < 0.05 and r["stable"] and r.get("stopped_early") in (None, False)]
    cost = lambda r: 1 / time_step(r["params"]["c0"], 1.0, h, nu).dt  # noqa: E731
    cheapest = min(cost(r) for r in ok)
    tied = [r for r in ok if cost(r) <= cheapest * (1 + 1e-9)]
    args = ("--kernel", "wendland-c2", "--eps", "0.05", "--layers", "16", "--re", "10")
    out = _solve(run_cli, *args)
    rec = out["recommendation"]
    assert rec["basis"] == "measured" and rec["refined_at"] == 0.02 and rec["eps_tol"] == 0.05
    assert rec["c0_over_U"] in {r["params"]["c0"] for r in tied} and rec["eps_max"] < 0.05
    assert "its search refined the tolerance 0.02, not this one" in out["summary"]
    # on the viscous plateau (at or below c0x) no c0 costs fewer steps: nothing to refine
    assert rec["c0_over_U"] * 1.0 <= out["c0x"] * (1 + 1e-9)
    assert rec["tune_command"] is None and "no c0 costs fewer steps" in out["summary"]


def test_the_nearest_cases_runs_are_ranked_by_this_scenes_time_step(run_cli, tmp_path):
    """morris N16 Re1.9 borrows morris N16 Re1 (a factor 1.9 in Re, within NEAREST_WITHIN), whose
    cheapest (25 U) was free below its own c0x = 26.7 U but costs more than 10 U here (c0x = 13.6 U):
    the run cheapest here is given. (A folder of that scene alone: no model between scenes.)"""
    import shutil

    folder = tmp_path / "tune"
    folder.mkdir()
    shutil.copy(TUNE_DIR / "morris_summation_N16_re1_a0.1_k1_j0_mrho0.json", folder)
    code, raw, err = run_cli("solve", "--kernel", "morris", "--eps", "0.05", "--layers", "16", "--re", "1.9", "--json",
                             env={"C0TOOL_TUNE_DIR": str(folder)})
    assert code == 0, err
    out = json.loads(raw)
    rec = out["recommendation"]
    near = rec["nearest"]  # quoted beside the rule, never the answer
    assert rec["basis"] == "rule" and near["file"].endswith("morris_summation_N16_re1_a0.1_k1_j0_mrho0.json")
    assert near["case_cheapest_c0_over_U"] == 25.0
    assert near["c0_over_U"] <= out["c0x"] and near["steps_vs_10U"] <= 1.0 + 1e-9
    assert "lies above this scene's c0x" in out["summary"]
    study = next(s for s in load_studies(folder) if s.source == near["file"])
    assert near["c0_over_U"] in {r["params"]["c0"] for r in study.runs}  # a measured run, not an interpolation


def test_a_c0_at_the_edge_of_a_failing_stretch_next_door_is_warned(run_cli):
    """The model's c0x at morris N 22, Re 10 (2.81 U) lies 12 % below N 24's run at 3.16 U, which
    failed 1 % (2.01 %), as did its run below, at 0.0221 U: too far for 'either side within a
    factor 2', and the answer had no word. Now the nearer run within EDGE_OF_FAILING says it."""
    from c0tool.study.caveats import EDGE_OF_FAILING

    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "22", "--re", "10")
    rec = out["recommendation"]
    s = _committed("morris_summation_N24_re10_a0.1_k1_j0_mrho0")
    above = min((r for r in s.runs if r["params"]["c0"] > rec["c0_over_U"]), key=lambda r: r["params"]["c0"])
    below = max((r for r in s.runs if r["params"]["c0"] < rec["c0_over_U"]), key=lambda r: r["params"]["c0"])
    assert above["eps_max"] > 0.01 and below["eps_max"] > 0.01  # the premise, from the file
    assert above["params"]["c0"] / rec["c0_over_U"] <= EDGE_OF_FAILING < rec["c0_over_U"] / below["params"]["c0"]
    (w,) = [w for w in rec["warnings"] if "failed eps 0.01" in w]
    assert f"its run nearest it, at {above['params']['c0']:.4g} U" in w and "N 24" in w
    # a c0 farther from every failing run than EDGE_OF_FAILING gets no such word (N 20: c0x 2.46 U)
    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "20", "--re", "10")
    assert not [w for w in out["recommendation"]["warnings"] if "its run nearest it" in w]


@pytest.mark.parametrize("re, quoted", [(20.0, True), (20.1, False)])
def test_a_nearest_cases_c0_is_quoted_up_to_ln_2_away_and_no_farther(run_cli, tmp_path, re, quoted):
    """morris N16 Re10 alone in the folder: Re 20 lies ln 2 away (NEAREST_WITHIN), Re 20.1 beyond.
    Either way the rule answers; within, the case's c0 is quoted beside it."""
    import shutil

    folder = tmp_path / "tune"
    folder.mkdir()
    shutil.copy(TUNE_DIR / "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json", folder)
    code, raw, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", repr(re), "--json",
                             env={"C0TOOL_TUNE_DIR": str(folder)})
    assert code == 0, err
    out = json.loads(raw)
    rec = out["recommendation"]
    assert out["c0x"] is not None and rec["basis"] == "rule" and rec["c0_over_U"] == pytest.approx(10.0)
    assert (rec["nearest"] is not None) is quoted
    if quoted:
        assert rec["reason"] == "no committed case of this scene" and f"{math.log(re / 10):.3g} away" in out["summary"]
    else:
        assert f"lies {math.log(re / 10):.3g} away" in rec["reason"] and "beyond ln 2 = 0.693" in rec["reason"]


def test_alpha_is_called_the_lever_only_where_the_study_shows_it(run_cli):
    # wendland-c2 WCSPH N16: alpha c0 h is 0.6 % of nu and a larger c0 met both tolerances
    ws = _solve(run_cli, "--kernel", "wendland-c2", "--eps", "0.01", "--layers", "16", "--re", "10", "--scheme",
                "wcsph")["recommendation"]["warnings"]
    (w,) = [w for w in ws if "velocity error at the recommended" in w]
    assert "a larger c0 met both here" in w and "lever" not in w and "Lower --alpha" not in w
    # monaghan N10 Re100: alpha = 0.02 met 5 % (2.4 %): the lever; at --u-err 0.01 it did not
    args = ("--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "100")
    (w,) = [w for w in _solve(run_cli, *args)["recommendation"]["warnings"] if "velocity error at" in w]
    assert "Alpha is the lever" in w
    (w,) = [w for w in _solve(run_cli, *args, "--u-err", "0.01")["recommendation"]["warnings"] if "velocity error at" in w]
    assert "Alpha is the lever" not in w and "A lower alpha lowers alpha c0 h" in w and "still above 1 %" in w


def test_the_review_wording(run_cli):
    # the disordered starts' 10 U rule is named at their tolerance, not at eps0
    rec = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.05", "--layers", "16", "--re", "10")["recommendation"]
    (w,) = [w for w in rec["warnings"] if w.startswith("this c0 is for particles started")]
    assert "the 10 U rule at 0.02 (U/sqrt(0.02) = 7.07 U)" in w and "U/sqrt(eps0)" not in w
    # the regime sentence names both sides
    code, out, _ = run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                           "--alpha", "0.02")
    assert "this scene has a plateau of equal cost below c0x = 2 nu/h - U; that case has none" in _text(out)
    # a tune outside the committed N says so
    rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.05", "--layers", "40", "--re", "3")["recommendation"]
    lo, hi = rec["tune_wall_time_s"]["N_range"]
    assert (lo, hi) == (min(s.summary["layers"] for s in load_studies(TUNE_DIR)),
                        max(s.summary["layers"] for s in load_studies(TUNE_DIR)))
    code, out, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.05", "--layers", "40", "--re", "3")
    assert f"all at N = {lo} to {hi}: at N = 40 expect longer" in _text(out)
    # the runs a verdict rests on against those the file holds
    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")
    s = _committed("morris_summation_N16_re10_a0.1_k1_j0_mrho0")
    assert out["engine"]["runs_in_file"] == len(s.runs) > out["engine"]["runs"] == s.summary["runs_used"]
    code, text, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")
    assert f"{s.summary['runs_used']} runs of its search ({len(s.runs)} in the file)" in _text(text)
    assert "the viscous and cfl limits are equal there" in _text(text) and "viscous = cfl limit" not in text


@pytest.mark.parametrize("fmt", [("--md", "--csv"), ("--md", "--json"), ("--csv", "--json")])
def test_the_engine_table_takes_one_format(run_cli, fmt):
    code, out, err = run_cli("table", "--engine", *fmt)
    assert code == 2 and out == "" and "mutually exclusive" in err and len(err.strip().splitlines()) == 1


def test_a_recommended_c0_whose_larger_c0_failed_says_so(run_cli):
    """morris N10 Re100 at alpha = 0.02 meets 1 % at 0.035 U, then every run from 0.15 to 10 U
    fails: solve's c0 is not a floor, and solve says so (JSON and text); the committed runs
    give the numbers. A scene whose runs above its c0 all pass gets no such warning."""
    from c0tool.engine.spec import RunResult

    args = ("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "10", "--re", "100", "--alpha", "0.02")
    code, out, _ = run_cli(*args, "--json")
    assert code == 0
    rec = json.loads(out)["recommendation"]
    doc = json.loads((TUNE_DIR / "morris_summation_N10_re100_a0.02_k1_j0_mrho0.json").read_text())
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"]), key=lambda r: r.c0)
    failing = [r.c0 for r in runs if r.c0 > rec["c0_over_U"] and not r.passes(0.01, None)]
    f = rec["failed_above"]
    assert rec["basis"] == "measured" and f["c0_over_U"] == pytest.approx([min(failing), max(failing)])
    assert f["count"] == f["runs"] == len(failing)
    assert f["again_from"] == pytest.approx(min(r.c0 for r in runs if r.c0 > max(failing)))
    again = next(r for r in runs if math.isclose(r.c0, f["again_from"], rel_tol=1e-12))
    assert f["again_u_err"] == pytest.approx(again.u_err_l2) and again.u_err_l2 > 0.3  # met 1 % again, at 33 %
    code, text, _ = run_cli(*args)
    assert f"all {len(failing)} runs from {min(failing):.3g} to {max(failing):.3g} U failed eps 0.01" in _text(text)
    assert "Do not round this c0 up" in _text(text)
    code, out, _ = run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10", "--json")
    rec = json.loads(out)["recommendation"]
    assert rec["basis"] == "measured" and rec["failed_above"] is None
    assert not any("not safe" in w for w in rec["warnings"])


def _bands_of_runs(runs, eps):
    """Consecutive passing runs (in c0) as (lowest, highest): the test's own reading of the files."""
    bands, lo = [], None
    for i, r in enumerate(runs):
        if r.passes(eps, None):
            lo = r.c0 if lo is None else lo
            if i + 1 == len(runs) or not runs[i + 1].passes(eps, None):
                bands.append((lo, r.c0))
                lo = None
    return bands


@pytest.mark.parametrize("kernel", ["monaghan", "morris"])
def test_a_band_from_another_scene_is_said_to_move_and_the_answer_lies_in_every_band(run_cli, kernel):
    """At alpha = 0.02, Re = 100 each kernel meets 1 % in a low band at N = 10 and at N = 16, and
    again high up; the bands move with N (monaghan's low bands do not overlap; morris N 16 met
    1 % from 0.019 U, N 10 not below 0.0349 U). A scene between them gets the run of the nearest
    case (N 16) cheapest here that lies in a band of both, read from the committed runs, not the
    case's own cheapest, which lies outside a band of N 10; and where that run has failures above
    it, the warning gives every band of both and what they share."""
    from c0tool.engine.spec import RunResult

    code, out, _ = run_cli("solve", "--kernel", kernel, "--eps", "0.01", "--layers", "13", "--re", "100",
                           "--alpha", "0.02", "--json")
    got = json.loads(out)
    rec = got["recommendation"]
    per, runs16 = [], None
    for N in (10, 16):
        doc = json.loads((TUNE_DIR / f"{kernel}_summation_N{N}_re100_a0.02_k1_j0_mrho0.json").read_text())
        runs = sorted((RunResult.from_dict(r) for r in doc["runs"]), key=lambda r: r.c0)
        per.append(_bands_of_runs(runs, 0.01))
        runs16 = runs
    shared = [(max(a, c), min(b, d)) for a, b in per[0] for c, d in per[1] if max(a, c) <= min(b, d)]
    inside = [r for r in runs16 if r.passes(0.01, None) and any(a <= r.c0 <= b for a, b in shared)]
    near = rec["nearest"]  # quoted beside the rule, never the answer
    assert code == 0 and rec["basis"] == "rule" and near["file"].endswith(f"{kernel}_summation_N16_re100_a0.02_k1_j0_mrho0.json")
    assert near["c0_over_U"] == min(r.c0 for r in inside)  # CFL limit binds: cheapest = smallest c0
    assert near["case_cheapest_c0_over_U"] == min(r.c0 for r in runs16 if r.passes(0.01, None))
    assert not any(a <= near["case_cheapest_c0_over_U"] <= b for a, b in shared)
    assert near["shared_band"]["c0_over_U"] == [list(x) for x in shared]  # the same runs' c0, exactly
    assert "lies outside a band of another of them" in _text(got["summary"])
    if kernel == "monaghan":
        (low10, _), (low16, _) = per
        assert max(low10[0], low16[0]) > min(low10[1], low16[1])  # the low bands do not overlap
        assert near["u_err_l2"] > 0.05 and f"velocity error {100 * near['u_err_l2']:.3g} %" in _text(got["summary"])
    # the scene itself is measured: its own band, no list of others
    rec = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "100",
                             "--alpha", "0.02", "--json")[1])["recommendation"]
    assert rec["basis"] == "measured" and not any("move from scene to scene" in w for w in rec["warnings"])

@pytest.mark.parametrize("kernel", ["monaghan", "morris"])
def test_the_shared_band_answer_was_measured_out_of_sample_and_the_old_one_failed(run_cli, kernel):
    """N 13 at alpha 0.02, Re 100 is not in the study. The engine ran both c0 there
    (reports/verify/shared_band, by c0tool verify --json): the nearest case's c0 quoted beside the
    rule, inside every neighbour's band, met 1 %; the case's own cheapest, quoted before, did not. A
    change of the rule that quotes a c0 nobody measured here fails this test until it is measured."""
    rec = _solve(run_cli, "--kernel", kernel, "--eps", "0.01", "--layers", "13", "--re", "100",
                 "--alpha", "0.02")["recommendation"]
    folder = Path(__file__).resolve().parents[1] / "reports" / "verify" / "shared_band"
    checks = [json.loads(f.read_text()) for f in sorted(folder.glob(f"{kernel}_N13_*.json"))]
    assert all((c["problem"]["N"], c["problem"]["re"], c["problem"]["alpha"], c["eps0"]) == (13, 100.0, 0.02, 0.01)
               for c in checks)
    at = {round(c["c0_over_U"], 12): c for c in checks}
    near = rec["nearest"]
    new, old = at[round(near["c0_over_U"], 12)], at[round(near["case_cheapest_c0_over_U"], 12)]
    assert new["within_eps0"] and new["measured"]["eps_max"] <= 0.01 and new["stable"]
    assert not old["within_eps0"] and old["measured"]["eps_max"] > 0.01


def test_a_measured_scene_where_nothing_met_says_how_far_it_scanned_and_what_blew_up(run_cli):
    """wendland-c2 N10 Re100 with WCSPHScheme: no run met 1 %; the reason gives the scan's range
    and the runs that blew up, read from the committed file, and no c0."""
    from c0tool.engine.spec import RunResult

    rec = _solve(run_cli, "--kernel", "wendland-c2", "--eps", "0.01", "--layers", "10", "--re", "100",
                 "--scheme", "wcsph")["recommendation"]
    doc = json.loads((TUNE_DIR / "wendland-c2_wcsph_N10_re100_a0.1_k1_j0_mrho0.json").read_text())
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"]), key=lambda r: r.c0)
    assert not any(r.passes(0.01) for r in runs) and rec["c0"] is None and rec["basis"] == "measured"
    blew = [r.c0 for r in runs if not r.stable]
    assert blew and f"({runs[0].c0:.3g} to {runs[-1].c0:.3g} U)" in rec["reason"]
    assert f"at {', '.join(f'{c:.3g}' for c in blew)} U blew up" in rec["reason"]


def test_the_bands_of_another_regime_are_not_listed():
    """wendland-c2 WCSPH at N 12, Re 100 (acoustic) borrows N 10, Re 100, whose answer lies in a
    band; N 16, Re 10 (the viscous plateau) has bands too, and is not this scene's regime."""
    from c0tool.study.bands import band_scenes as _band_scenes

    sol = {"kernel": "wendland-c2", "alpha": 0.1, "k": 1.0, "mass": "rho0", "scheme": "wcsph", "c0x": None}
    acoustic = [(o[0], o[1]) for o in _band_scenes(sol, 0.02, TUNE_DIR)[0]]
    plateau = [(o[0], o[1]) for o in _band_scenes(dict(sol, c0x=1.0), 0.02, TUNE_DIR)[0]]
    assert (10, 100.0) in acoustic and (16, 10.0) in plateau
    assert all(re_ == 100.0 for _, re_ in acoustic) and all(re_ == 10.0 for _, re_ in plateau)


def test_a_c0_that_met_the_tolerance_alone_is_said_to(run_cli):
    """monaghan N16 Re100 with WCSPHScheme met 1 % at 14.1 U only: the nearest runs below (13.7 U,
    which blew up) and above (17.7 U) failed. It was given, with a warning; no c0 is now, the
    reason naming the lone run and both neighbours (read from the committed file), -q none."""
    from c0tool.engine.spec import RunResult

    doc = json.loads((TUNE_DIR / "monaghan_wcsph_N16_re100_a0.1_k1_j0_mrho0.json").read_text())
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"]), key=lambda r: r.c0)
    i = next(i for i, r in enumerate(runs) if r.passes(0.01))
    assert not runs[i - 1].passes(0.01) and not runs[i + 1].passes(0.01)
    rec = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "100",
                 "--scheme", "wcsph")["recommendation"]
    assert rec["c0_over_U"] is None and rec["c0"] is None and rec["alone"]["c0_over_U"] == runs[i].c0
    assert (f"at {runs[i].c0:.4g} U, met it alone (its nearest runs below and above, at {runs[i - 1].c0:.4g} and "
            f"{runs[i + 1].c0:.4g} U, failing)") in rec["reason"]
    code, out, _ = run_cli("-q", "solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "100",
                           "--scheme", "wcsph")
    assert code == 0 and out.strip() == "none"


# -- a scene whose own tune has not finished -------------------------------------------------------

def _unfinished_folder(tmp_path, name: str, keep):
    """The committed study copied, with ``name``'s search unfinished: its summary dropped and
    only the runs ``keep`` accepts left (what an interrupted tune commits for the resume)."""
    import shutil

    folder = tmp_path / "tune"
    folder.mkdir()
    for f in TUNE_DIR.glob("*.json"):
        shutil.copy(f, folder / f.name)
    doc = json.loads((folder / name).read_text())
    doc.pop("summary", None)
    doc["runs"] = [r for r in doc["runs"] if keep(r)]
    (folder / name).write_text(json.dumps(doc))
    return folder, doc


def test_a_scenes_unfinished_tune_answers_it_before_any_prediction(run_cli, tmp_path):
    """solve predicted 3.16 U for morris N = 24, Re = 10 while that scene's own committed runs
    (an unfinished tune, kept for the resume) had failed 2 % at 3.16 and 4.07 U. A scene's own
    runs come first: the cheapest that met eps0 answers (measured, not searched); where every run
    failed at or above the predicted c0 there is no c0; a prediction above them stands, warned."""
    from c0tool.engine.spec import RunResult

    name = "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json"
    args = ["solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10", "--json"]
    # every run but the cheapest ones that met 1 %: the answer is the cheapest left that met it
    folder, doc = _unfinished_folder(tmp_path, name, lambda r: not (r["params"]["c0"] < 2 and r["stopped_early"] is None
                                                                    and r["eps_max"] <= 0.01))
    rec = json.loads(run_cli(*args, env={"C0TOOL_TUNE_DIR": str(folder)})[1])["recommendation"]
    runs = [RunResult.from_dict(r) for r in doc["runs"]]
    best = min((r for r in runs if r.passes(0.01)), key=lambda r: (1 / r.dt, r.eps_max))
    assert rec["basis"] == "measured" and rec["this_scene"] and rec["unfinished"]["runs"] == len(runs)
    assert rec["c0_over_U"] == pytest.approx(best.c0, rel=1e-12) and rec["eps_max"] == pytest.approx(best.eps_max)
    assert "unfinished tune" in rec["source"] and rec["file"].endswith(name)
    engine = json.loads(run_cli(*args, env={"C0TOOL_TUNE_DIR": str(folder)})[1])["engine"]
    assert engine["source"] == "committed" and engine["unfinished"] and engine["file"].endswith(name)
    # only runs that failed: none met it, so no c0 where they reach the prediction
    fails = [r for r in doc["runs"] if r["eps_max"] > 0.01]
    assert fails
    (tmp_path / "b").mkdir()
    folder2, _ = _unfinished_folder(tmp_path / "b", name, lambda r: r["eps_max"] > 0.01)
    sol = json.loads(run_cli(*args, env={"C0TOOL_TUNE_DIR": str(folder2)})[1])
    rec = sol["recommendation"]
    top = max(r["params"]["c0"] for r in fails)
    if rec["basis"] == "model":  # the prediction lies above every failed run, and is warned
        assert rec["c0_over_U"] > top and any("own tune has not finished" in w for w in rec["warnings"])
    else:
        assert rec["c0"] is None and rec["basis"] == "measured" and rec["unfinished"]["failed_count"] == len(fails)
        assert "none of the" in rec["reason"] and sol["engine"]["source"] == "committed"


def test_an_unfinished_tune_on_the_viscous_plateau_says_nothing_is_cheaper_and_names_each_range(run_cli, tmp_path):
    """monaghan N 24, Re 1, unfinished, answered 10 U with 'a cheaper c0 may meet it' and its JSON
    reason 'none of the 21 runs met eps0' (left from the no-c0 branch), while every run met it at
    the one cost of the viscous plateau. Here monaghan N 16, Re 1 is made unfinished (every run
    kept, summary dropped): the reason is gone, nothing is cheaper, and the runs of equal cost are
    named by range, split where runs failed between them (0.5 %: failing from 0.103 to 0.367 U)."""
    from c0tool.engine.spec import RunResult

    name = "monaghan_summation_N16_re1_a0.1_k1_j0_mrho0.json"
    folder, doc = _unfinished_folder(tmp_path, name, lambda r: True)
    out = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.005", "--layers", "16", "--re", "1", "--json",
                             env={"C0TOOL_TUNE_DIR": str(folder)})[1])
    rec = out["recommendation"]
    assert rec["basis"] == "measured" and rec["unfinished"] and rec["reason"] is None
    assert rec["c0_over_U"] * out["U"] <= out["c0x"]  # the premise: on the plateau
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"]), key=lambda r: r.c0)
    bands, lo = [], None
    for r in runs:  # the runs that met 0.5 %, split where one did not
        if r.passes(0.005):
            lo, hi = (r.c0 if lo is None else lo), r.c0
        elif lo is not None:
            bands.append([lo, hi])
            lo = None
    bands += [[lo, hi]] if lo is not None else []
    assert len(bands) == 2 and all(b[1] * out["U"] <= out["c0x"] for b in bands)  # the premise: both on the plateau
    assert [c for b in rec["unfinished"]["same_cost"] for c in b] == pytest.approx([c for b in bands for c in b], rel=1e-12)
    text = " ".join(out["summary"].split())
    assert "no c0 costs fewer steps here" in text and "a cheaper c0 may meet it" not in text
    assert (f"from {bands[0][0]:.3g} U to {bands[0][1]:.3g} U and from {bands[1][0]:.3g} U to {bands[1][1]:.3g} U costs "
            "the same steps (the viscous limit binds; runs between these ranges failed)") in text
    # the finished scene says the same of its feasible ranges
    done = " ".join(_solve(run_cli, "--kernel", "monaghan", "--eps", "0.005", "--layers", "16", "--re", "1")["summary"].split())
    assert (f"Every feasible c0 from {bands[0][0]:.3g} U to {bands[0][1]:.3g} U and from {bands[1][0]:.3g} U to "
            f"{bands[1][1]:.3g} U costs the same steps") in done


def test_asked_at_the_lower_alpha_the_other_alpha_is_not_called_a_lower_one(run_cli):
    """At --alpha 0.02 the committed scene at the other alpha is the alpha = 0.1 one: solve said
    'A lower alpha lowers alpha c0 h: the committed study at alpha = 0.1', a lever the wrong way.
    (monaghan N 16, Re 100 at alpha 0.02 and 0.5 %: measured, velocity error 20 %.)"""
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.005", "--layers", "16", "--re", "100", "--alpha", "0.02")
    (w,) = [w for w in out["recommendation"]["warnings"] if "the committed study at alpha = 0.1" in w]
    assert "A lower alpha" not in w and "A higher alpha raises alpha c0 h" in w


def test_the_alpha_lever_of_another_scene_names_its_k(run_cli):
    """At h/d = 1.3 the alpha pair is the k = 1 scene's: its numbers (6.61 U, 37.4 % at alpha 0.1)
    read as this scene's (6.65 U, 37.7 %) unless its k is named."""
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "100", "--k", "1.3")
    (w,) = [w for w in out["recommendation"]["warnings"] if "the committed study at alpha = 0.02" in w]
    assert "(another scene of the study: monaghan, N = 10, Re = 100, k = 1," in w


def test_a_tune_folder_that_is_not_there_is_bad_input_by_either_name(run_cli, tmp_path):
    """--tune-dir named a missing folder exits 2; $C0TOOL_TUNE_DIR did not (solve answered as if
    nothing were committed). An empty folder is no error, and the table says it is empty."""
    missing = str(tmp_path / "nowhere")
    code, out, err = run_cli("solve", "--kernel", "morris", "--eps", "0.01", env={"C0TOOL_TUNE_DIR": missing})
    assert code == 2 and f"C0TOOL_TUNE_DIR={missing}: no such folder" in err and out == ""
    code, out, err = run_cli("table", "--engine", "--tune-dir", str(tmp_path))
    assert code == 0 and "the table is empty" in err and out.startswith("| scene |")


def test_wcsph_answers_at_its_own_tait_exponent(run_cli):
    """The committed WCSPHScheme runs use its Tait gamma = 7: a PySPH user giving --gamma 7 was told
    the engine does not run the scene. 7 and the default 1 get the scheme's verdict; another
    exponent, or 7 with the summation scheme (the cut-off linear EOS), does not."""
    args = ["--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10"]
    seven, one, three, summ = (_solve(run_cli, *args, *extra) for extra in (
        ("--scheme", "wcsph", "--gamma", "7"), ("--scheme", "wcsph"), ("--scheme", "wcsph", "--gamma", "3"),
        ("--gamma", "7")))
    assert seven["recommendation"]["basis"] == one["recommendation"]["basis"] == "measured"
    assert seven["recommendation"]["c0_over_U"] == one["recommendation"]["c0_over_U"]
    assert seven["recommendation"]["file"].endswith("monaghan_wcsph_N16_re10_a0.1_k1_j0_mrho0.json")
    assert seven["recommendation"]["tune_command"] is None  # measured: nothing to run
    for other in (three, summ):
        assert other["recommendation"]["basis"] == "rule" and other["engine"] is None


def test_a_given_velocity_tolerance_picks_the_cheapest_run_meeting_both(run_cli):
    """-q solve ... --u-err 0.05 printed 1.53 U, whose velocity error was 7.68 %, where the table
    gives 9.59 U for the same tolerance pair. Given, --u-err is a tolerance of the answer: the
    cheapest run meeting both, as the engine's table has it; where none did, the compaction's."""
    from c0tool.study.table import cell_at

    args = ["--kernel", "wendland-c2", "--eps", "0.01", "--layers", "16", "--re", "10", "--mass", "lattice"]
    s = _committed("wendland-c2_summation_N16_re10_a0.1_k1_j0_mlattice")
    both, alone = cell_at(s, 0.01, 0.05), cell_at(s, 0.01)
    assert both["feasible"] and alone["u_err"] > 0.05  # the premise: the compaction's answer misses 5 %
    rec = _solve(run_cli, *args, "--u-err", "0.05")["recommendation"]
    assert rec["c0_over_U"] == pytest.approx(both["c0"], rel=1e-12) and rec["u_err_l2"] <= 0.05
    assert rec["compaction_only"]["c0_over_U"] == pytest.approx(alone["c0"], rel=1e-12)
    code, out, _ = run_cli("-q", "solve", *args, "--u-err", "0.05")
    assert code == 0 and float(out) == pytest.approx(both["c0"], rel=1e-5)
    # without --u-err the answer is the compaction's (the 5 % default only warns)
    rec = _solve(run_cli, *args)["recommendation"]
    assert rec["c0_over_U"] == pytest.approx(alone["c0"], rel=1e-12) and rec["compaction_only"] is None
    # no run met both: the compaction's answer, warned
    s = _committed("monaghan_summation_N10_re100_a0.1_k1_j0_mrho0")
    assert not cell_at(s, 0.01, 0.05)["feasible"]
    rec = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "100",
                 "--u-err", "0.05")["recommendation"]
    assert rec["compaction_only"] is None and rec["u_err_l2"] > 0.05
    assert any("no c0 of the committed scan met both" in w for w in rec["warnings"])


def test_the_alpha_lever_of_another_scene_is_of_the_same_kernel_where_one_is_committed(run_cli):
    """morris N14 Re100 (a prediction) quoted monaghan N10's alpha pair, though morris pairs are committed."""
    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "14", "--re", "100")
    (w,) = [w for w in out["recommendation"]["warnings"] if "the committed study at alpha = 0.02" in w]
    assert "(another scene of the study: morris, N = " in w


def test_an_acoustic_prediction_between_two_measured_neighbours_is_capped_by_them(run_cli):
    """morris at Re = 100: the committed N = 10 and 16 scenes needed 13.8 and 13.5 U at 0.5 %. The
    model's central prediction for N 13 lies below both (it would fail), and the prediction times its
    stated error above both (it cost more steps than the 10 U rule): the c0 given is the larger of
    the two neighbours' cheapest, the first line says so, and no neighbour warning is left."""
    n10, n16 = (_committed(f"morris_summation_N{n}_re100_a0.1_k1_j0_mrho0") for n in (10, 16))

    def cheapest(s, eps):
        return next(v for v in s.summary["by_tolerance"] if v["eps_tol"] == eps)["cheapest"]["c0_over_U"]

    for eps in (0.005, 0.01, 0.02):
        lo, hi = cheapest(n10, eps), cheapest(n16, eps)
        out = _solve(run_cli, "--kernel", "morris", "--eps", str(eps), "--layers", "13", "--re", "100")
        rec = out["recommendation"]
        assert rec["basis"] == "model" and rec["model_c0_over_U"] * rec["model_error"] > max(lo, hi)  # the premise
        assert rec["c0_over_U"] == max(lo, hi)
        head = " ".join(out["summary"].split())
        assert (f"given: the larger of the cheapest c0 that the committed scenes nearest in N at or below and at or "
                f"above it (Re within a factor 2) measured meeting eps0 (N 10: {lo:.4g} U, N 16: {hi:.4g} U)") in head
    # 1 % off in Re the same cap holds (it jumped from 7.81 to 10.5 U at Re 99 and 101)
    for re in ("99", "101"):
        rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", re)["recommendation"]
        assert rec["basis"] == "model" and rec["c0_over_U"] == cheapest(n16, 0.01)
        assert not [w for w in rec["warnings"] if "either side of this N" in w]


def test_the_cap_holds_where_the_study_can_check_it():
    """The rule behind the cap, read from the committed files: every acoustic ideal scene with a
    committed scene of its kernel and Re on both sides in N needed no more than the larger of their
    cheapest c0, at every tolerance (monaghan and morris N 16, between N 10 and 24, when written)."""
    from c0tool.study.caveats import _upper_cheapest

    studies = [s for s in load_studies(TUNE_DIR) if s.ideal and s.summary["alpha"] == 0.1 and s.summary["k"] == 1
               and s.re == 100.0 and s.summary["kernel"] in ("monaghan", "morris")]
    checked = 0
    for s in studies:
        mine = [t for t in studies if t.summary["kernel"] == s.summary["kernel"]]
        below = [t for t in mine if t.summary["layers"] < s.summary["layers"]]
        above = [t for t in mine if t.summary["layers"] > s.summary["layers"]]
        if not below or not above:
            continue
        lo = max(below, key=lambda t: t.summary["layers"])
        hi = min(above, key=lambda t: t.summary["layers"])
        for eps in (0.005, 0.01, 0.02):
            own, a, b = (_upper_cheapest(t, eps) for t in (s, lo, hi))
            if None in (own, a, b):
                continue
            assert own <= max(a, b) * (1 + 1e-9), (s.source, eps, own, a, b)
            checked += 1
    assert checked >= 6


def test_the_model_gives_its_prediction_times_its_stated_error(run_cli):
    """The model's acoustic predictions mostly lay below the measured cheapest (a c0 there fails): the
    c0 given is the cheapest that the predicted c0_up times the stated leave-one-scene-out error
    implies (capped, in the acoustic regime, by two measured neighbours in N: the test above). On
    the plateau that is c0x where the scaled threshold stays below it, else the scaled threshold
    itself; the first line says which, and the cost figure is the given c0's."""
    from c0tool.study.model import answer
    from c0tool.study.scan import steps_here

    for layers, eps, at_c0x in (("20", "0.01", True), ("12", "0.005", False)):
        out = _solve(run_cli, "--kernel", "monaghan", "--eps", eps, "--layers", layers, "--re", "10")
        rec = out["recommendation"]
        assert rec["basis"] == "model" and rec["model_error"] > 1
        assert out["engine"]["source"] == "model" and out["engine"]["model_error"] == rec["model_error"]
        m = answer(out)
        c0x = out["c0x"] / out["U"]
        assert rec["c0_over_U"] == pytest.approx(max(m["c0_up"] * m["model_error"], c0x), rel=1e-12)
        head = " ".join(out["summary"].split())
        assert f"use c0 = {rec['c0_over_U']:.4g} U, predicted" in head
        assert f"predicts a cheapest c0 of {rec['model_c0_over_U']:.4g} U" in head
        if at_c0x:
            assert rec["c0_over_U"] == pytest.approx(c0x, rel=1e-9) and "given: c0x" in head
        else:
            assert rec["c0_over_U"] > c0x and f"c0_up = {m['c0_up']:.4g} U times x{m['model_error']:.3g}" in head
        assert rec["steps_vs_10U"] == pytest.approx(steps_here(out, rec["c0"])[0], rel=1e-9)


def test_the_nearest_case_is_looked_for_in_the_scenes_own_regime(run_cli):
    """monaghan N13 Re30 (no viscous plateau) fell back to the rule: 'the nearest committed case
    (N = 13, Re = 10) is in another time-step regime', though acoustic monaghan scenes are
    committed. The nearest of its own regime is the one looked for (and, at Re 100, lies beyond
    NEAREST_WITHIN, so the rule answers for the distance); within it, it answers, marked as
    another scene's."""
    from c0tool.study.calibration import _has_plateau

    assert not _has_plateau(13, 30.0, 1.0) and _has_plateau(13, 10.0, 1.0)  # the premise
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "13", "--re", "30")
    case = out["engine"]["case"]
    assert not _has_plateau(case["layers"], case["re"], 1.0)
    # that case (Re = 100) lies beyond a factor 2 (NEAREST_WITHIN): the rule, and the reason is the distance
    rec = out["recommendation"]
    assert rec["basis"] == "rule" and "beyond ln 2 = 0.693" in rec["reason"] and "another time-step regime" not in rec["reason"]
    # within a factor 2 (N 13 against 16, Re 75 against 100) the nearest of its own regime is quoted beside
    # the rule, as another scene's
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "13", "--re", "75", "--scheme", "wcsph")
    rec = out["recommendation"]
    assert rec["basis"] == "rule" and not _has_plateau(rec["nearest"]["case"]["layers"], rec["nearest"]["case"]["re"], 1.0)
    assert "Another scene's c0, not the answer" in out["summary"]


def test_above_every_committed_tolerance_the_committed_answer_is_judged_at_eps0(run_cli):
    """Asked at 5 %, where the 2 % answer covers it: (a) larger runs stopped once past 2 % are no
    failures at 5 % ('a larger c0 is not safe' named two runs stopped at 2.00 and 2.01 %);
    (b) cheaper runs stopped past 2 % are named as not judged, with the tune command."""
    out = _solve(run_cli, "--kernel", "monaghan", "--scheme", "wcsph", "--gamma", "7", "--eps", "0.05",
                 "--layers", "16", "--re", "10")
    rec = out["recommendation"]
    s = _committed("monaghan_wcsph_N16_re10_a0.1_k1_j0_mrho0")
    above = [r for r in s.results if r.c0 > rec["c0_over_U"] * (1 + 1e-12)]
    assert any(r.stopped_early is not None and r.eps_max < 0.05 for r in above)  # the premise
    f = rec["failed_above"]
    assert (f is None) == (not any(r.fails(0.05) for r in above))
    assert f is None or f["count"] == sum(r.fails(0.05) for r in above)
    assert any("not safe" in w for w in rec["warnings"]) == (f is not None)
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.05", "--layers", "16", "--re", "100")
    rec = out["recommendation"]
    assert rec["eps_tol"] == 0.02 and rec["unjudged_cheaper"]["count"] > 0
    assert rec["tune_command"] == "c0tool tune --kernel monaghan --layers 16 --re 100 --eps 0.05"
    assert "cheaper, were stopped early once past 2 %" in out["summary"]


def test_a_velocity_tolerance_below_the_committed_ones_refines_off_the_plateau(run_cli):
    """morris N16 Re10 at 0.2 % with --u-err 0.01: the run meeting both is 4.23 U, off the plateau,
    so a cheaper c0 may meet both: the tune command is offered (it said 'no c0 costs fewer steps')."""
    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.002", "--layers", "16", "--re", "10", "--u-err", "0.01")
    rec = out["recommendation"]
    assert rec["c0_over_U"] * 1.0 > out["c0x"] and rec["u_err_l2"] <= 0.01
    assert rec["tune_command"] and "no c0 costs fewer steps" not in out["summary"]
    assert rec["compaction_only"] is not None and rec["source"].endswith("meeting --u-err 0.01 too")


def test_a_jump_in_the_last_period_is_warned_though_one_more_period_stays_under(run_cli):
    """morris N24 Re10 at 1 % with --u-err 0.01 answers 6.83 U: 0.023, 0.023 and 0.344 % per period,
    under 1 % one more period on, but a threefold jump in the last (the run beside it reached 1.96 %)."""
    rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "24", "--re", "10",
                 "--u-err", "0.01")["recommendation"]
    g = rec["growth"]
    assert g is not None and g["jumped"] and g["next"] < 0.01
    assert any("more than three times the earlier ones" in w for w in rec["warnings"])


def test_a_p99_the_runs_did_not_record_is_no_failure_above(run_cli):
    """The lattice-mass wendland-c2 scene recorded eps_p99 in 1 of its 27 runs: the table said
    'runs at 2.82 to 17.7 above it failed' of runs that never measured it."""
    from c0tool.study.table import cell_at

    s = _committed("wendland-c2_summation_N16_re10_a0.1_k1_j0_mlattice")
    cell = cell_at(s, 0.01, None, "p99")
    assert cell["feasible"] and cell["failed_above"] is None or all(
        math.isfinite(r.eps_p99) for r in s.results if cell["failed_above"][0] <= r.c0 <= cell["failed_above"][1]
        and r.fails(0.01, metric="p99"))


def test_the_plan_is_the_committed_one_wherever_the_tune_folder_points(run_cli, tmp_path):
    """table --engine on C0TOOL_TUNE_DIR = a folder of one's own results exited 2 (no plan.toml there)."""
    import shutil

    shutil.copy(TUNE_DIR / "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json", tmp_path)
    code, out, err = run_cli("table", "--engine", "--csv", env={"C0TOOL_TUNE_DIR": str(tmp_path)})
    assert code == 0, err
    assert out.count("\n") > 1 and "morris_summation_N16_re10" in out
    code, out, _ = run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                           "--scheme", "wcsph", "--gamma", "5")
    assert code == 0 and "the engine runs --scheme wcsph at gamma = 7 only, not at --gamma 5" in " ".join(out.split())


def test_a_band_one_scene_alone_met_is_not_carried_to_its_neighbours(run_cli):
    """morris N30 Re10 borrowed morris N24 Re10's 0.0109 U (Mach 91), a band below that scene's
    c0_up that no other morris scene at alpha 0.1 met; the c0 quoted beside the rule is the case's
    cheapest run inside what every scene of the regime that met 1 % shares; where they share no c0
    the case ran (morris N 24, Re 1 met 1 % only up to 0.069 U and from 17.8 U, above N 24, Re 10's
    scan), the case's cheapest run in its range reaching the top of its scan."""
    from c0tool.study.bands import band_scenes, in_bands
    from c0tool.study.table import bands_of

    out = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "30", "--re", "10")
    near = out["recommendation"]["nearest"]  # quoted beside the rule
    assert near["file"].endswith("morris_summation_N24_re10_a0.1_k1_j0_mrho0.json")
    assert near["case_cheapest_c0_over_U"] < 0.02 < 1.0 < near["c0_over_U"]
    sol = {"kernel": "morris", "alpha": 0.1, "k": 1.0, "mass": "rho0", "scheme": "summation", "c0x": 1.0}
    _, shared = band_scenes(sol, 0.01, TUNE_DIR, every=True)
    assert [list(x) for x in shared] == near["shared_band"]["c0_over_U"]
    case = next(s for s in load_studies(TUNE_DIR) if s.source.endswith(near["file"].split("/")[-1]))
    assert shared == [] and not any(in_bands(r.c0, shared) for r in case.results)  # they share nothing
    # so the quoted run is the cheapest of its top range, which holds the scan's top
    lo, hi = near["shared_band"]["top_range"]
    assert (lo, hi) == bands_of(case, 0.01)[-1] and hi == max(r.c0 for r in case.results)
    assert near["c0_over_U"] == min(r.c0 for r in case.results if lo <= r.c0 <= hi) and near["eps_max"] <= 0.01
    # and the scenes whose bands leave it out are named with their bands (N 24, Re 1)
    scenes, _ = band_scenes(sol, 0.01, TUNE_DIR, every=True)
    outside = [o[3] for o in scenes if not in_bands(near["c0_over_U"], o[2])]
    assert outside and near["shared_band"]["outside"] == outside and outside[0].startswith("N 24, Re 1:")
    assert "this run too lies outside a band of " + "; ".join(outside) in near["chosen"][-1]


def test_the_quoted_nearest_c0_says_where_its_window_had_not_settled(run_cli):
    """morris N30 Re10 quotes N 24, Re 10's 6.83 U, whose compaction jumped in the last of its 3
    periods (0.0234, 0.0229, 0.344 %): the quote says so, from that run's own periods, as a measured
    answer's growth warning would; a quote whose run rose no more carries no such words."""
    from c0tool.study.growth import growth

    code, out, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "30", "--re", "10", "--json")
    near = json.loads(out)["recommendation"]["nearest"]
    case = next(s for s in load_studies(TUNE_DIR) if s.source.endswith(near["file"].split("/")[-1]))
    run = case.result_at(near["c0_over_U"])
    got = growth(near["c0_over_U"], 0.01, [case])
    assert got is not None and near["growth"]["peaks"] == pytest.approx(list(run.eps_max_by_period))
    assert near["growth"]["jumped"] is True and near["growth"]["next"] < 0.01  # jumped, under eps0 still
    _, text, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "30", "--re", "10")
    assert "Its compaction there had not settled in that case's window" in " ".join(text.split())
    # a quoted run that settled carries none (monaghan N 25, Re 19 quotes N 24, Re 10's 0.671 U); one
    # whose next period passes eps0 says so (monaghan N 12, Re 100, wcsph, 0.5 %: N 16's 16.9 U)
    # and an eps0 between committed tolerances is judged as asked (0.7 %: the 0.5 % case's 16.9 U)
    for args, eps, settled in ((("--layers", "25", "--re", "19"), 0.01, True),
                               (("--layers", "12", "--re", "100", "--scheme", "wcsph"), 0.005, False),
                               (("--layers", "12", "--re", "100", "--scheme", "wcsph"), 0.007, False)):
        code, out, _ = run_cli("solve", "--kernel", "monaghan", "--eps", str(eps), *args, "--json")
        near = json.loads(out)["recommendation"]["nearest"]
        case = next(s for s in load_studies(TUNE_DIR) if s.source.endswith(near["file"].split("/")[-1]))
        got = growth(near["c0_over_U"], eps, [case])
        assert (near["growth"] is None) == (got is None) == settled
        if got is not None:
            assert near["growth"]["next"] == pytest.approx(got["next"]) and got["next"] > eps
            assert near["eps0"] == eps  # judged at the tolerance asked


def test_the_quoted_nearest_c0_says_how_far_its_density_fell_below_rho0(run_cli):
    """monaghan N13 Re100 alpha 0.02 quotes N 16's 11.4 U, whose density fell below rho0 by more than
    the 1 % its compaction met: the quote gives that run's min, which the tolerance does not bound;
    a quote whose run stayed within it (morris N 13, Re 100, alpha 0.02: N 16's 0.0566 U, min -0.539 %)
    does not."""
    from c0tool.report.render import _pc

    for args, fell in ((("--kernel", "monaghan", "--layers", "13", "--re", "100", "--alpha", "0.02"), True),
                       (("--kernel", "morris", "--layers", "13", "--re", "100", "--alpha", "0.02"), False)):
        _, out, _ = run_cli("solve", "--eps", "0.01", *args, "--json")
        near = json.loads(out)["recommendation"]["nearest"]
        case = next(s for s in load_studies(TUNE_DIR) if s.source.endswith(near["file"].split("/")[-1]))
        run = case.result_at(near["c0_over_U"])
        assert near["eps_min"] == pytest.approx(run.eps_min) and (-run.eps_min > 0.01) == fell
        _, text, _ = run_cli("solve", "--eps", "0.01", *args)
        said = f"min (rho/rho0 - 1) {_pc(run.eps_min)} (below rho0 by more than eps0 = 0.01"
        assert (said in " ".join(text.split())) == fell
    # judged against eps0, the tolerance asked, not the case's committed one: at 0.7 % monaghan N 12,
    # Re 100, wcsph quotes a 0.5 % run whose min lies between -0.5 and -0.7 %
    args = ("--kernel", "monaghan", "--eps", "0.007", "--layers", "12", "--re", "100", "--scheme", "wcsph")
    _, out, _ = run_cli("solve", *args, "--json")
    near = json.loads(out)["recommendation"]["nearest"]
    assert near["eps_tol"] == 0.005 and near["eps0"] == 0.007 and 0.005 < -near["eps_min"] < 0.007
    _, text, _ = run_cli("solve", *args)
    assert "below rho0 by more than eps0" not in " ".join(text.split())


def test_a_neighbours_band_below_its_upper_range_is_not_its_c0(run_cli):
    """morris N20 Re10 at 1 % was warned to lie above both neighbours, N 24's being 0.0109 U, a band
    below that scene's upper feasible range (6.83 U up); judged as the model is, it lies between."""
    rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "20", "--re", "10")["recommendation"]
    assert rec["basis"] == "model"
    assert not any("either side of this N" in w for w in rec["warnings"])


def test_the_expected_tune_time_knows_the_kernel_and_fits_what_is_not_committed():
    """A tune's wall time depends on the kernel as much as on N and Re (morris's plain tunes
    took 2.2 to 10 times wendland-c2's at the same N and Re). This kernel's own tunes at this N and Re
    answer first; else the kernel, N and Re fit over the plain tunes, whose stated
    leave-one-out error holds for a tune it is not given."""
    import statistics

    from c0tool.study.walltime import expected_tune_time

    studies = load_studies(TUNE_DIR)

    def plain(s, kernel, N, re):
        m = s.summary
        return (s.ideal and m["kernel"] == kernel and m["layers"] == N and math.isclose(s.re, re)
                and math.isclose(m["alpha"], 0.1) and math.isclose(m["k"], 1.0))

    # this kernel's own tunes at this N and Re in this set-up (not its disordered seeds nor its wcsph twin)
    mine = [s.summary["tune_wall_time_s"] for s in studies if plain(s, "morris", 16, 10.0)]
    got = expected_tune_time(16, re=10.0, kernel="morris", studies=studies)
    assert got["basis"] == "kernel" and got["median_s"] == pytest.approx(statistics.median(mine))
    seeds = [s.summary["tune_wall_time_s"] for s in studies if s.summary["kernel"] == "morris"
             and s.summary["layers"] == 16 and math.isclose(s.re, 10.0) and s.case.get("jitter")]
    got = expected_tune_time(16, re=10.0, kernel="morris", studies=studies, setup=("summation", 0.1, 1.0, True, "rho0"))
    assert got["basis"] == "kernel" and got["median_s"] == pytest.approx(statistics.median(seeds))
    # a variant not committed here gets the plain fit, and says so
    got = expected_tune_time(24, re=10.0, kernel="morris", studies=studies, setup=("wcsph", 0.1, 1.0, False, "rho0"))
    assert got["basis"] == "fit" and got["plain_only"] and "for the plain set-up" in got["words"]
    # left out, a committed tune is predicted by the others within the fit's stated worst error
    for kernel, N, re in (("monaghan", 16, 1.0), ("morris", 10, 100.0), ("wendland-c2", 16, 100.0)):
        (held,) = [s for s in studies if plain(s, kernel, N, re)]
        others = [s for s in studies if not (s.summary["kernel"] == kernel and s.summary["layers"] == N
                                             and math.isclose(s.re, re))]
        est = expected_tune_time(N, re=re, kernel=kernel, studies=others)
        assert est["basis"] == "fit", (kernel, N, re)
        t = held.summary["tune_wall_time_s"]
        assert max(est["median_s"] / t, t / est["median_s"]) <= est["fit_error"]["worst"], (kernel, N, re)
    # at Re = 1 every kernel's tunes took longer than at Re = 10: the fit carries that to N = 24
    at_24_10 = [s.summary["tune_wall_time_s"] for s in studies if plain(s, "morris", 24, 10.0)]
    assert expected_tune_time(24, re=1.0, kernel="morris", studies=studies)["median_s"] > max(at_24_10)
    # and between the committed N: N = 20 lies between morris's N = 16 and 24 tunes at Re = 10
    at_16_10 = [s.summary["tune_wall_time_s"] for s in studies if plain(s, "morris", 16, 10.0)]
    between = expected_tune_time(20, re=10.0, kernel="morris", studies=studies)
    assert between["basis"] == "fit" and min(at_16_10) < between["median_s"] < max(at_24_10)


@pytest.mark.parametrize("eps0", [0.015, 0.007])
def test_the_alpha_lever_is_found_between_the_committed_tolerances(run_cli, eps0):
    """An eps0 between the committed tolerances found no committed verdict at another alpha, so
    solve said 'no other alpha is committed' of a scene whose alpha = 0.02 twin is committed.
    The lever is then the cheapest of the twin's runs meeting eps0, read from its file here."""
    twin = next(s for s in load_studies(TUNE_DIR) if s.source.endswith("monaghan_summation_N10_re100_a0.02_k1_j0_mrho0.json"))
    ok = [r for r in twin.results if r.passes(eps0)]
    h, nu = 1.0, viscosity(100.0, 10)
    best = min(ok, key=lambda r: (time_step(r.c0, 1.0, h, nu).steps_per_time(), r.c0))
    code, out, err = run_cli("solve", "--kernel", "monaghan", "--layers", "10", "--re", "100", "--eps", str(eps0),
                             "--json")
    assert code == 0, err
    (w,) = [w for w in _own(json.loads(out)["recommendation"]["warnings"]) if "alpha c0 h" in w]
    assert "no other alpha is committed" not in w
    assert twin.source in w and f"the cheapest of its runs meeting {eps0:g} was {best.c0:.3g} U" in w
    assert f"velocity error of {100 * best.u_err_l2:.3g} %" in w


def test_no_c0_is_given_where_the_nearest_scan_found_none_holding_the_rules_c0(run_cli):
    """The 10 U rule's 14.1 U at morris N 13, Re 100 (wcsph), 0.5 %, was printed as the c0 to use
    ('not measured') while the nearest committed scene, N 16, had run a scan holding it and found no
    c0 meeting 0.5 %; wendland-c2's default scene got 10 U where none of its committed scenes went
    below 2.94 %. Now no c0, the reason naming that scan (read here from the file), and -q none."""
    for args, near in ((("--kernel", "morris", "--layers", "13", "--re", "100", "--scheme", "wcsph", "--eps", "0.005"),
                        "morris_wcsph_N16_re100_a0.1_k1_j0_mrho0.json"),
                       (("--kernel", "wendland-c2", "--eps", "0.01"), ("wendland-c2_summation_N16_re100", "wendland-c2_summation_N24_re100"))):
        code, out, err = run_cli("solve", *args, "--json")
        assert code == 0, err
        doc = json.loads(out)
        rec = doc["recommendation"]
        assert rec["basis"] == "none" and rec["c0"] is None and doc["engine"]["source"] == "none"
        assert any(n in doc["engine"]["file"] for n in ((near,) if isinstance(near, str) else near))  # the nearest
        s = next(s for s in load_studies(TUNE_DIR) if s.source == doc["engine"]["file"])
        eps0 = doc["eps0"]
        assert not [r for r in s.results if r.passes(eps0)]  # the premise: no run of that scan met eps0
        c0s = sorted(r.c0 for r in s.results)
        assert rec["tune_command"].startswith(f"c0tool tune --kernel {args[1]}")
        assert s.source in rec["reason"] and f"{c0s[0]:.3g} to {c0s[-1]:.3g} U" in rec["reason"]
        rule = max(doc["criteria"]["rule_10U"]["c0"], doc["criteria"]["morris1997"]["c0"])
        assert c0s[0] <= rule <= c0s[-1] and f"{rule:.3g} U" in rec["reason"]
        code, out, _ = run_cli("-q", "solve", *args)
        assert code == 0 and out.strip() == "none"
    # where the nearest scan met eps0 somewhere, or does not hold the rule's c0, the rule stays
    code, out, _ = run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.04", "--json")
    assert code == 0 and json.loads(out)["recommendation"]["basis"] == "rule"


def test_the_quoted_nearest_cases_c0_carries_what_the_scenes_next_to_it_measured(run_cli):
    """The nearest case's c0 quoted beside the rule is what a reader may take: monaghan N 12, Re 100,
    wcsph, 0.5 % quotes N 10's 16.9 U, which N 16 ran (17.7 U, within 5 %) and failed; the warning
    says so, and the quote gives its Mach number and velocity error."""
    code, out, err = run_cli("solve", "--kernel", "monaghan", "--layers", "12", "--re", "100", "--scheme", "wcsph",
                             "--eps", "0.005", "--json")
    assert code == 0, err
    doc = json.loads(out)
    near = doc["recommendation"]["nearest"]
    s16 = next(s for s in load_studies(TUNE_DIR) if s.source.endswith("monaghan_wcsph_N16_re100_a0.1_k1_j0_mrho0.json"))
    at = min(s16.results, key=lambda r: abs(r.c0 - near["c0_over_U"]))
    assert abs(at.c0 / near["c0_over_U"] - 1) <= 0.05 and at.fails(0.005)  # the premise, read from the file
    (w,) = [w for w in doc["recommendation"]["warnings"] if w.startswith("the quoted nearest case's c0")]
    assert w.startswith(f"the quoted nearest case's c0 = {near['c0_over_U']:.4g} U failed eps 0.005") and "N 16" in w
    assert near["failed_nearby"] == w
    first = " ".join(doc["summary"].split())
    assert (f"met 0.005 at {near['c0_over_U']:.4g} U (Mach {near['mach']:.3g}, max eps" in first
            and f"velocity error {100 * near['u_err_l2']:.3g} %" in first)
    # the scene the quote comes from, asked itself, is measured: nothing quoted
    rec = json.loads(run_cli("solve", "--kernel", "monaghan", "--layers", "10", "--re", "100", "--scheme", "wcsph",
                             "--eps", "0.005", "--json")[1])["recommendation"]
    assert rec["nearest"] is None


def test_an_answer_not_measured_here_is_warned_where_the_scenes_next_to_it_failed_it(run_cli):
    """An answer not measured in this scene that the committed scenes next to it in N ran and failed
    is warned so (the reviewer's case was the 10 U rule at morris N 13, Re 100, wcsph, 0.5 %, now
    given no c0): the rule's 14.1 U at monaghan N 12, Re 100, wcsph, 0.5 % failed at N 10 and N 16."""
    code, out, err = run_cli("solve", "--kernel", "monaghan", "--layers", "12", "--re", "100", "--scheme", "wcsph",
                             "--eps", "0.005", "--json")
    assert code == 0, err
    rec = json.loads(out)["recommendation"]
    assert rec["basis"] == "rule"
    warned = [w for w in rec["warnings"] if "next to this N" in w and w.startswith("the rule's")]
    s = next(s for s in load_studies(TUNE_DIR) if s.source.endswith("monaghan_wcsph_N16_re100_a0.1_k1_j0_mrho0.json"))
    c0 = rec["c0_over_U"]
    lo = max((r for r in s.results if r.c0 < c0), key=lambda r: r.c0)
    hi = min((r for r in s.results if r.c0 > c0), key=lambda r: r.c0)
    assert lo.fails(0.005) and hi.fails(0.005) and len(warned) == 1  # the premise, read from the file
    assert warned[0].startswith(f"the rule's c0 = {c0:.4g} U failed eps 0.005")
    # named by its run within 5 % of the c0, or by its runs either side
    near = min(s.results, key=lambda r: abs(r.c0 - c0))
    assert (f"N 16 ({s.source}): its run at {near.c0:.4g} U measured" in warned[0] and near.fails(0.005)
            and abs(near.c0 / c0 - 1) <= 0.05) or (
        f"N 16 ({s.source}): its runs either side, at {lo.c0:.4g} U" in warned[0] and f"and {hi.c0:.4g} U" in warned[0])
    # a c0 measured in this very scene is not warned so, nor one beside a scene more than twice as fine
    for args in (("--layers", "16", "--re", "100", "--eps", "0.01"),
                 ("--layers", "60", "--re", "100", "--scheme", "wcsph", "--eps", "0.005")):
        code, out, _ = run_cli("solve", "--kernel", "morris", *args, "--json")
        assert code == 0 and not [w for w in json.loads(out)["recommendation"]["warnings"] if "next to this N" in w], args


def test_the_disordered_warning_gives_the_velocity_error_at_the_c0_every_seed_met(run_cli):
    """Beside every lattice-start answer, the disordered starts' cheapest c0 that every seed met is
    given with the velocity error its seeds measured there (10 to 12 % for monaghan, N 16: the
    lattice start's answer had 0.773 %), read here from the seeds' files."""
    from c0tool.study.table import every_seed

    code, out, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10", "--json")
    (w,) = [w for w in json.loads(out)["recommendation"]["warnings"] if w.startswith(DISORDER)]
    seeds = [s for s in load_studies(TUNE_DIR) if s.summary["kernel"] == "monaghan" and s.case.get("jitter") == 0.01]
    assert len(seeds) == 3
    c0, runs = every_seed(seeds, 0.01)
    errs = [json.loads((TUNE_DIR / Path(s.source).name).read_text()) for s in seeds]
    got = [next(r["u_err_l2"] for r in d["runs"] if math.isclose(r["params"]["c0"], c0, rel_tol=1e-9)) for d in errs]
    assert f"{c0:.3g} U at 1 % of d (velocity error {100 * min(got):.3g} to {100 * max(got):.3g} %)" in w


def test_a_c0_between_two_failed_runs_far_apart_is_not_called_failed():
    """A scan's compaction need not be monotone in c0: morris N 24, Re 10 failed 0.5 % at 0.0221 and
    3.16 U, ran nothing between and met 1 % at 0.0109 U. A c0 between two failed runs more than a
    factor 2 apart is not said to have failed there; one between two close failed runs is."""
    from c0tool.study.caveats import NEARBY, _failed_at

    s = _committed("morris_summation_N24_re10_a0.1_k1_j0_mrho0")
    runs = sorted(s.results, key=lambda r: r.c0)
    far = next((a, b) for a, b in zip(runs, runs[1:]) if b.c0 > a.c0 * NEARBY ** 2 and a.fails(0.005) and b.fails(0.005))
    assert _failed_at(s, (far[0].c0 * far[1].c0) ** 0.5, 0.005) is None
    near = next((a, b) for a, b in zip(runs, runs[1:]) if b.c0 < a.c0 * NEARBY and a.fails(0.005) and b.fails(0.005)
                and a.c0 > 1)
    got = _failed_at(s, (near[0].c0 * near[1].c0) ** 0.5, 0.005)
    assert got is not None and f"{near[0].c0:.4g} U" in got and f"{near[1].c0:.4g} U" in got


@pytest.mark.parametrize("args, same", [
    (("--kernel", "monaghan", "--layers", "10", "--nu", "0.0866"), ("--kernel", "monaghan", "--layers", "10", "--re", "100")),
    (("--kernel", "morris", "--layers", "16", "--nu", "1.3856"), ("--kernel", "morris", "--layers", "16", "--re", "10")),
    (("--kernel", "morris", "--layers", "16", "--re", "10", "--alpha", "0.1000001"),
     ("--kernel", "morris", "--layers", "16", "--re", "10")),
    (("--kernel", "monaghan", "--layers", "16", "--re", "10", "--jitter", "0.0100000001"),
     ("--kernel", "monaghan", "--layers", "16", "--re", "10", "--jitter", "0.01")),
])
def test_a_committed_scene_given_by_nu_or_a_rounded_value_is_that_scene(run_cli, args, same):
    """Scenes were matched on exact floats: --nu 0.0866 (Re 100.003) at monaghan N 10 was 'from
    another scene, NOT this one' with a tune command to re-measure it, and morris N 16 --nu 1.3856
    got the model's c0 instead of the measured 1.771 U. Within 0.1 % it is the committed scene,
    and a warning says which value was read."""
    code, out, err = run_cli("solve", *args, "--eps", "0.01", "--json")
    assert code == 0, err
    code, ref, err = run_cli("solve", *same, "--eps", "0.01", "--json")
    assert code == 0, err
    got, want = json.loads(out)["recommendation"], json.loads(ref)["recommendation"]
    assert got["basis"] == want["basis"] == "measured" and got["c0_over_U"] == want["c0_over_U"]
    assert got["tune_command"] == want["tune_command"]
    assert any(w.startswith(("Re = ", "alpha = ", "jitter = ")) and "is read as the committed" in w for w in got["warnings"])
    # 1 % off is another scene
    code, out, _ = run_cli("solve", "--kernel", "morris", "--layers", "16", "--re", "10.1", "--eps", "0.01", "--json")
    assert json.loads(out)["recommendation"]["basis"] != "measured"


def test_a_c0_that_met_the_tolerance_alone_between_failures_is_not_the_one_given(run_cli):
    """monaghan N 24, Re 100 met 1 % at 6.57 U alone (6.32 and 6.81 U either side failed, and one more
    period would have passed 1 %): solve gave it, and -q printed it. The c0 given is the cheapest run
    that met 1 % and not alone, read here from the file; the island is named."""
    from c0tool.study.scan import steps_here

    s = _committed("monaghan_summation_N24_re100_a0.1_k1_j0_mrho0")
    runs = sorted(s.results, key=lambda r: r.c0)
    alone = [i for i in range(1, len(runs) - 1) if runs[i].passes(0.01) and runs[i - 1].fails(0.01)
             and runs[i + 1].fails(0.01)]
    assert [runs[i].c0 for i in alone] == [pytest.approx(6.568, rel=1e-3)]  # the premise
    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "100")
    rec = out["recommendation"]
    ok = [r for i, r in enumerate(runs) if r.passes(0.01) and i not in alone]
    want = min(ok, key=lambda r: (steps_here(out, r.c0 * out["U"])[0], r.eps_max))
    assert rec["basis"] == "measured" and rec["this_scene"] and rec["c0_over_U"] == want.c0
    assert rec["eps_max"] == want.eps_max and want.c0 > runs[alone[0]].c0
    i = alone[0]
    assert rec["alone"] == {"c0_over_U": runs[i].c0, "below": runs[i - 1].c0, "above": runs[i + 1].c0}
    assert "met it alone" in " ".join(out["summary"].split())
    code, q, _ = run_cli("-q", "solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "100")
    assert code == 0 and float(q) == pytest.approx(want.c0, rel=1e-5)


def test_a_velocity_tolerance_no_run_met_keeps_the_compaction_answer_past_an_island(run_cli):
    """--u-err 0.2 at monaghan N 24, Re 100, where no run's velocity error is under 20 %, gave
    "no c0: the only run that met 0.01 met it alone" (the run replacing the island was asked to
    meet --u-err too), while 7.07 U and more met 1 % not alone: where no run meets both, the
    answer is the compaction's (issue 17), the same run as without --u-err, and a warning says so."""
    s = _committed("monaghan_summation_N24_re100_a0.1_k1_j0_mrho0")
    assert not any(r.passes(0.01, 0.2) for r in s.results)  # the premise: none met both
    plain = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "100")["recommendation"]
    rec = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "100",
                 "--u-err", "0.2")["recommendation"]
    assert plain["alone"] is not None and rec["alone"] == plain["alone"]
    assert rec["basis"] == "measured" and rec["c0_over_U"] == plain["c0_over_U"] and rec["u_err_l2"] > 0.2
    assert any("met both eps 0.01 and u-err 0.2" in " ".join(w.split()) for w in rec["warnings"])
    code, q, _ = run_cli("-q", "solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "100",
                         "--u-err", "0.2")
    assert code == 0 and float(q) == pytest.approx(plain["c0_over_U"], rel=1e-5)


def test_no_rule_is_given_below_what_every_run_of_the_kernel_compressed(run_cli):
    """wendland-c2 N 16 at Re 3 (between committed scenes, 2.1 to 5 x from each in Re) got the 10 U
    rule at 1 % while every run of its committed scenes had failed 1 %: no c0 now, the reason read
    here from the files, and -q none; at a tolerance some run met the rule stays."""
    mine = [s for s in load_studies(TUNE_DIR) if s.summary["kernel"] == "wendland-c2" and s.ideal
            and s.summary["alpha"] == 0.1 and s.summary["k"] == 1]
    assert len(mine) >= 3 and all(r.fails(0.01) for s in mine for r in s.results)  # the premise
    doc = _solve(run_cli, "--kernel", "wendland-c2", "--layers", "16", "--re", "3", "--eps", "0.01")
    rec = doc["recommendation"]
    assert rec["basis"] == "none" and rec["c0"] is None
    assert rec["reason"].startswith(f"every run of the {len(mine)} committed scenes of wendland-c2 with this set-up")
    code, out, _ = run_cli("-q", "solve", "--kernel", "wendland-c2", "--layers", "16", "--re", "3", "--eps", "0.01")
    assert code == 0 and out.strip() == "none"
    assert any(r.passes(0.04) for s in mine for r in s.results)
    rec = _solve(run_cli, "--kernel", "wendland-c2", "--layers", "16", "--re", "3", "--eps", "0.04")["recommendation"]
    assert rec["basis"] == "rule" and rec["c0_over_U"] is not None


def test_a_c0_that_failed_in_a_scene_close_in_re_is_warned(run_cli):
    """The model's c0x at morris N 24, Re 10.05 (3.14 U) came with no word, while N 24 at Re 10 had
    run 3.157 U and failed 1 % (2.01 %, stopped early): the scenes next to it in N were those at its
    own Re only. A committed scene within a factor 2 in N and Re together is read too."""
    s = _committed("morris_summation_N24_re10_a0.1_k1_j0_mrho0")
    rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "24", "--re", "10.05")["recommendation"]
    near = min(s.results, key=lambda r: abs(r.c0 - rec["c0_over_U"]))
    assert abs(near.c0 / rec["c0_over_U"] - 1) <= 0.05 and near.fails(0.01)  # the premise
    (w,) = [w for w in rec["warnings"] if "close to this one" in w]
    assert f"N 24, Re 10 ({s.source}): its run at {near.c0:.4g} U measured {100 * near.eps_max:.3g} %" in w


def test_the_papers_cost_names_the_rules_c0_where_it_is_not_10_U(run_cli):
    """At eps0 = 5 % the paper's line said '0.506 x the steps of the 10 U rule' two lines after the
    answer's '0.252 x the steps of c0 = 10 U': the first is against U/sqrt(0.05) = 4.47 U. It says so;
    at 1 %, where the rule is 10 U, nothing is added."""
    out = _solve(run_cli, "--kernel", "wendland-c2", "--eps", "0.05", "--layers", "16", "--re", "10")
    rule = out["criteria"]["rule_10U"]["c0_over_U"]
    assert rule == pytest.approx(0.05 ** -0.5)
    code, human, _ = run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.05", "--layers", "16", "--re", "10")
    human = " ".join(human.split())
    assert f"x the steps of the 10 U rule (U/sqrt(eps0) = {rule:.4g} U here)" in human
    code, human, _ = run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.01", "--layers", "16", "--re", "10")
    assert "x the steps of the 10 U rule," in " ".join(human.split()) and "U/sqrt(eps0) =" not in human


def test_a_c0_at_a_crossing_of_a_scene_next_door_is_not_called_failed(run_cli):
    """morris N 12, Re 80, wcsph, 1 %: the quoted nearest case's 11.55 U was warned as 'failed' in
    N 16, Re 100 by its run at 11.46 U (1.35 %), while its run at 11.75 U, also within 5 %, met 1 %.
    c0 lies at a crossing there: no warning calls it failed in that scene."""
    from c0tool.engine.spec import within_refinement

    s = _committed("morris_wcsph_N16_re100_a0.1_k1_j0_mrho0")
    rec = _solve(run_cli, "--kernel", "morris", "--eps", "0.01", "--layers", "12", "--re", "80",
                 "--scheme", "wcsph")["recommendation"]
    quoted = rec["nearest"]["c0_over_U"]
    close = [r for r in s.results if within_refinement(r.c0, quoted)]
    assert any(r.fails(0.01) for r in close) and any(r.passes(0.01) for r in close)  # the premise
    assert not any(f"c0 = {quoted:.4g} U failed" in w and s.source in w for w in rec["warnings"])
    assert rec["nearest"]["failed_nearby"] is None or s.source not in rec["nearest"]["failed_nearby"]


def test_the_nearest_case_of_the_regime_says_a_nearer_one_lies_across_it(run_cli):
    """monaghan N 12, Re 30 named N 10, Re 100 (1.39 away) 'the nearest committed case' while N 13,
    Re 10 lay 1.18 away, in the other time-step regime (a c0 is never carried across it). The
    nearer one is named, read here from the files; where the nearest of all answers, nothing is added."""
    from c0tool.study.calibration import scene_distance

    out = _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "12", "--re", "30")
    v = out["engine"]
    mine = [s for s in load_studies(TUNE_DIR) if s.summary["kernel"] == "monaghan" and s.ideal
            and s.summary["alpha"] == 0.1 and s.summary["k"] == 1 and s.case.get("scheme", "summation") == "summation"]
    nearest = min(mine, key=lambda s: scene_distance(12, 30.0, s.summary["layers"], s.re))
    d = scene_distance(12, 30.0, nearest.summary["layers"], nearest.re)
    assert nearest.source != v["source"] and d < v["scene_distance"]  # the premise: the nearest of all is not given
    other = v["nearer_other_regime"]
    assert other["source"] == nearest.source and other["scene_distance"] == pytest.approx(d)
    text = " ".join(out["summary"].split())
    assert (f"the nearest committed case in this scene's time-step regime (N = {v['case']['layers']}, Re = "
            f"{v['case']['re']:.3g}; a nearer one, N = {nearest.summary['layers']}, Re = {nearest.re:.3g}, {d:.3g} away, "
            "lies in the other regime)") in text
    assert _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "12", "--re", "10")["engine"][
        "nearer_other_regime"] is None


def test_alpha_is_not_offered_as_the_lever_where_a_larger_c0_lowered_the_error(run_cli, tmp_path):
    """monaghan N 24, Re 1 (an unfinished tune) at --u-err 0.005: the warning pointed to a lower alpha,
    while alpha c0 h was 0.048 x nu and the error fell as c0, so alpha c0 h, rose (25 U: 0.63 %), and
    it did not read the unfinished scan. Where the scan's trend shows that, alpha is not offered; where
    the error rises with c0 (one neighbour 1 % lower is scatter: monaghan N 10, Re 100) it is."""
    from c0tool.engine.spec import RunResult

    name = "monaghan_summation_N24_re1_a0.1_k1_j0_mrho0.json"
    folder, doc = _unfinished_folder(tmp_path, name, lambda r: True)
    out = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "24", "--re", "1",
                             "--u-err", "0.005", "--json", env={"C0TOOL_TUNE_DIR": str(folder)})[1])
    rec = out["recommendation"]
    assert rec["unfinished"] and rec["u_err_l2"] > 0.005  # the premise
    (w,) = [" ".join(w.split()) for w in rec["warnings"] if w.startswith("the velocity error at the recommended c0")]
    runs = [RunResult.from_dict(r) for r in doc["runs"]]
    up = sorted((r for r in runs if r.passes(0.01) and r.c0 >= rec["c0_over_U"]), key=lambda r: r.c0)
    low = min(up, key=lambda r: r.u_err_l2)
    assert len(up) >= 3 and up[-1].u_err_l2 < up[0].u_err_l2 and low.c0 > up[0].c0  # the premise: it falls
    assert "a lower alpha is not the lever" in w and "the committed study at alpha" not in w
    assert f"velocity error fell as c0, so alpha c0 h, rose ({len(up)} runs meeting eps 0.01 from this c0 up, to " \
           f"{100 * low.u_err_l2:.3g} % at {low.c0:.4g} U)" in w
    # where the error rises with c0, the lever stays (monaghan N 16, Re 100: 4.9 x nu)
    w = [w for w in _solve(run_cli, "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "100",
                           "--u-err", "0.05")["recommendation"]["warnings"] if "the committed study at alpha" in w]
    assert w and "Alpha is the lever" in w[0]
