"""Speed against error: the committed tune studies read back, scene by scene, and the rule checks.

The studies are real ``c0tool tune`` results files made on the fake engine
(:mod:`c0tool.engine.fake`), so no PySPH is needed.
"""

import math

import pytest

from c0tool.study.calibration import load_studies
from c0tool.engine.fake import FakeEngine
from c0tool.engine.tune import TuneCase, tune
from c0tool.study.plan import committed_plan_path, load_plan
from c0tool.study.speed import plan_status, rule_checks, scene_verdicts


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    for N in (16, 10):
        # the committed study's goal and criteria (reports/tune/study.sh: --find smallest --criteria all)
        tune(TuneCase(kernel="monaghan", N=N, re=10.0, eps_tols=(0.005, 0.01, 0.02), find="smallest", criteria="all"),
             engine=FakeEngine(),
             out_dir=folder)
    (folder / "unfinished.json").write_text('{"format": "c0tool-tune/1", "case": {}, "runs": []}')
    return load_studies(folder)


def test_only_finished_studies_are_read(studies):
    assert len(studies) == 2 and all(s.ideal for s in studies)


def test_scene_verdicts_are_the_studies_own(studies):
    for v in scene_verdicts(studies, 0.01):
        study = next(s for s in studies if s.source == v.source)
        tol = next(t for t in study.summary["by_tolerance"] if t["eps_tol"] == 0.01)
        assert v.cheapest == tol["cheapest"] and v.feasible_ranges == tol["feasible_ranges"]
        assert v.smallest_feasible == min(lo for lo, _ in tol["feasible_ranges"])
        # each criterion's measured numbers are those of its run in the scan
        paper = v.criteria["paper"]
        run = next(r for r in study.summary["runs"] if math.isclose(r["c0_over_U"], paper.c0_over_U))
        assert paper.eps_max == run["eps_max"] and paper.feasible == (run["eps_max"] <= 0.01)
    assert scene_verdicts(studies, 0.03) == []  # a tolerance no study scanned


def test_rules_are_fitted_on_N16_and_checked_on_the_others(studies):
    verdicts = scene_verdicts(studies, 0.01)
    by_n = {v.layers: v for v in verdicts}
    paper_rule, mach_rule = rule_checks(verdicts)
    # one training scene: the fit reproduces it exactly, and predicts the other one from its own paper c0
    assert paper_rule.train_error == pytest.approx(1.0)
    factor = by_n[16].smallest_feasible / by_n[16].criteria["paper"].c0_over_U
    assert paper_rule.factor == pytest.approx(factor)
    (_, measured, predicted), = paper_rule.test
    assert measured == by_n[10].smallest_feasible
    assert predicted == pytest.approx(factor * by_n[10].criteria["paper"].c0_over_U)
    assert paper_rule.test_error == pytest.approx(math.exp(abs(math.log(predicted / measured))))
    # the fake engine does not depend on N: a fixed c0/U predicts the other N within the search's 5 %
    assert mach_rule.test_error < 1.06


def test_the_plan_knows_what_is_done(studies):
    status = plan_status(studies)
    assert len(status) == len(load_plan(committed_plan_path()).scenes)
    done = {s["case"] for s in status if s["done"]}
    assert done == {"monaghan_summation_N16_re10_a0.1_k1_j0_mrho0", "monaghan_summation_N10_re10_a0.1_k1_j0_mrho0"}
    assert all(s["command"].startswith("c0tool tune --kernel ") for s in status)


@pytest.mark.slow  # writes a whole report (about 4 s): the default suite stays under a minute
def test_the_report_opens_with_the_summary_then_speed_against_error(studies, tmp_path):
    from pathlib import Path

    from c0tool.report.build import write_report

    folder = Path(studies[0].source).parent
    write_report(tmp_path / "r", formats=("md",), layers=8, tune_dir=folder)
    md = (tmp_path / "r" / "report.md").read_text()
    first = md.index("## ")
    assert md[first:].startswith("## Summary: which c0 to use")  # the answer first, then the study
    assert "## Speed against error" in md and "**The engine's answer**" in md
    assert "| monaghan, N 16, Re 10 |" in md and "| monaghan, N 10, Re 10 |" in md
    assert (tmp_path / "r" / "figures" / "speed_monaghan_N16_re10.png").stat().st_size > 10_000


def test_the_plan_status_refuses_no_scene_on_the_lattices_compaction():
    """tune used to refuse a scene whose every tolerance the lattice alone meets or exceeds, and
    the plan counted it as decided; the engine's particles relax from the lattice, so such a
    scene (wendland-c2 with the mass of (11)) is one to run, with its expected time."""
    plan = load_plan(committed_plan_path())
    status = plan_status([], plan)
    assert all("refused" not in s for s in status) and not any(s["done"] for s in status)
    wendland = [s for s in status if s["kernel"] == "wendland-c2" and s["mass"] == "rho0"]
    assert wendland and all(s["command"].startswith("c0tool tune --kernel wendland-c2") for s in wendland)


def test_a_cheapest_c0_at_c0x_is_on_the_plateau_not_the_cfl_side():
    """At c0x the two limits give the same step; the run's record counts the tie as cfl, the
    verdict says both, so the report lists the scene among those where the viscous limit binds."""
    from c0tool.core.timestep import viscous_crossover
    from c0tool.study.calibration import TUNE_DIR

    ties = 0
    for v in scene_verdicts(load_studies(TUNE_DIR), 0.01):
        if not v.cheapest:
            continue
        h, nu = v.k, next(s for s in load_studies(TUNE_DIR) if s.source == v.source).summary["nu"]
        c0x = viscous_crossover(1.0, h, nu)
        at_c0x = c0x is not None and math.isclose(v.cheapest["c0_over_U"], c0x, rel_tol=1e-9)
        assert (v.cheapest_limit == "viscous = cfl") == at_c0x, v.label
        ties += at_c0x
    assert ties >= 5
