"""solve --jitter A: a disordered start is answered by its own committed seeds (issue 19: a
committed scene gets its own verdict, never one seed as the answer), or gets no c0.

The expected numbers are read from the committed results files (reports/tune) here, by the
engine's pass rule, not from the code under test."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from c0tool.engine.spec import RunParams, RunResult
from c0tool.study.calibration import TUNE_DIR

SCENE = ("solve", "--kernel", "monaghan", "--layers", "16", "--re", "10")


def _text(out: str) -> str:
    return " ".join(out.split())


def _seeds(jitter: str) -> list[list[RunResult]]:
    files = sorted(TUNE_DIR.glob(f"monaghan_summation_N16_re10_a0.1_k1_j{jitter}s*_mrho0.json"))
    assert len(files) == 3
    return [[RunResult.from_dict(r) for r in json.loads(f.read_text())["runs"]] for f in files]


def _own_cheapest(runs, eps):
    # above c0x every larger c0 costs more steps, and these answers lie far above it (1.77 U)
    ok = [r.c0 for r in runs if r.passes(eps)]
    return min(ok) if ok else None


def test_the_answer_holds_in_every_seed(run_cli):
    code, out, _ = run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01", "--json")
    assert code == 0
    sol = json.loads(out)
    rec = sol["recommendation"]
    seeds = _seeds("0.01")
    # every seed's run at the answer met 1 %, and no cheaper c0 was run and met it in all three
    at = [[r for r in runs if math.isclose(r.c0, rec["c0_over_U"], rel_tol=1e-9)] for runs in seeds]
    assert all(len(a) == 1 and a[0].passes(0.01) for a in at)
    below = {round(r.c0, 9) for r in seeds[0] if r.c0 < rec["c0_over_U"] * (1 - 1e-9)}
    for c in below:
        assert not all(any(math.isclose(r.c0, c, rel_tol=1e-9) and r.passes(0.01) for r in runs) for runs in seeds)
    assert rec["basis"] == "measured" and rec["this_scene"] and sol["jitter"] == 0.01
    assert rec["eps_max"] == pytest.approx(max(a[0].eps_max for a in at))
    own = [_own_cheapest(runs, 0.01) for runs in seeds]
    assert [p["cheapest_c0_over_U"] for p in rec["disordered"]["seeds"]] == pytest.approx(own)
    assert rec["c0_over_U"] >= max(own) * (1 - 1e-9)
    assert sol["engine"]["source"] == "committed" and len(sol["engine"]["files"]) == 3
    # the lattice start's verdict and its disorder warning are another scene's: neither is shown
    assert rec["disordered_start"] == [] and sol["paper_engine"] is None
    text = _text(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01")[1])
    assert "the seeds' own cheapest: " + ", ".join(f"{x:.3g}" for x in own) + " U" in text
    assert "Engine verdict, this scene from a start disordered by 0.01 d (3 seeds, tolerance 0.01)" in text
    assert "No committed engine case" not in text
    assert run_cli("-q", *SCENE, "--eps", "0.01", "--jitter", "0.01")[1].strip() == f"{rec['c0']:.6g}"


def test_no_c0_where_a_seed_found_none(run_cli):
    """At 0.5 % of d one seed's scan met 1 % nowhere: no c0 is given, and the tune that can find
    one scans higher."""
    seeds = _seeds("0.005")
    own = [_own_cheapest(runs, 0.01) for runs in seeds]
    assert None in own  # the committed files' own fact the answer rests on
    rec = json.loads(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.005", "--json")[1])["recommendation"]
    assert rec["c0"] is None and rec["basis"] == "measured"
    top = max(r.c0 for runs in seeds for r in runs)
    assert f"--jitter 0.005 --seed 1 --c0-max {2 * top:.3g}" in rec["tune_command"]
    assert run_cli("-q", *SCENE, "--eps", "0.01", "--jitter", "0.005")[1].strip() == "none"


def test_a_scene_without_committed_seeds_gets_no_c0_and_the_tune_command(run_cli):
    code, out, _ = run_cli("solve", "--kernel", "morris", "--layers", "10", "--re", "10", "--eps", "0.01",
                           "--jitter", "0.01", "--json")
    rec = json.loads(out)["recommendation"]
    assert code == 0 and rec["c0"] is None and rec["basis"] == "none"
    assert rec["tune_command"].endswith("--jitter 0.01 --seed 1")
    assert "nor a rule is given here" in rec["reason"]
    # the lattice start of the same scene does get its measured c0
    lattice = json.loads(run_cli("solve", "--kernel", "morris", "--layers", "10", "--re", "10", "--eps", "0.01",
                                 "--json")[1])["recommendation"]
    assert lattice["basis"] == "measured" and lattice["c0"] is not None


def test_no_jitter_is_the_lattice_start(run_cli):
    args = (*SCENE, "--eps", "0.01")
    assert run_cli(*args)[1] == run_cli(*args, "--jitter", "0")[1]


@pytest.mark.parametrize("value", ["0.5", "-0.1", "nan", "inf"])
def test_a_jitter_outside_tunes_range_is_refused(run_cli, value):
    code, out, err = run_cli(*SCENE, "--eps", "0.01", "--jitter", value)
    assert code == 2 and out == "" and "--jitter" in err and len(err.strip().splitlines()) == 1


def test_the_tables_every_seed_column_is_solves_answer(run_cli):
    """One rule for both: the engine table's 'met in every seed' c0 of a disordered scene is
    solve --jitter's c0, and the median it shows beside it failed in a seed here."""
    from c0tool.study.calibration import load_studies
    from c0tool.study.table import engine_table

    rows = [r for r in engine_table(load_studies(), (0.01,), (None,)) if r.jitter]
    row = next(r for r in rows if r.kernel == "monaghan" and r.jitter == 0.01)
    (cell,) = row.cells
    rec = json.loads(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01", "--json")[1])["recommendation"]
    assert cell.every_seed_c0_over_U == pytest.approx(rec["c0_over_U"])
    median_runs = [[r for r in runs if math.isclose(r.c0, cell.cheapest_c0_over_U, rel_tol=1e-9)]
                   for runs in _seeds("0.01")]
    assert any(not rs or not rs[0].passes(0.01) for rs in median_runs)  # why the median is not the answer
    # where a seed found none, no c0 met it in every seed
    none = next(r for r in rows if r.kernel == "monaghan" and r.jitter == 0.005)
    assert none.cells[0].feasible_seeds < none.cells[0].seeds and none.cells[0].every_seed_c0_over_U is None


def test_the_rules_and_the_papers_c0_are_judged_in_every_seed(run_cli):
    """The 10 U rule at 1 % (U/sqrt(0.01)) and the paper's c0, as tune ran them, beside the
    seeds' answer: what each seed's run at that c0 did, read from the committed runs."""
    code, out, _ = run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01", "--json")
    crit = json.loads(out)["recommendation"]["disordered"]["criteria"]
    seeds = _seeds("0.01")
    assert set(crit) == {"paper", "rule_10U", "morris1997"} and crit["rule_10U"]["c0_over_U"] == pytest.approx(10.0)
    for name, v in crit.items():
        at = [next((r for r in runs if math.isclose(r.c0, v["c0_over_U"], rel_tol=1e-6)), None) for runs in seeds]
        assert v["met_in"] == [k + 1 for k, r in enumerate(at) if r is not None and r.passes(0.01)]
        assert v["failed_in"] == [k + 1 for k, r in enumerate(at) if r is not None and not r.passes(0.01)]
        assert v["not_run_in"] == [k + 1 for k, r in enumerate(at) if r is None]
    assert crit["rule_10U"]["failed_in"] == [1, 2, 3]  # the study's finding: 10 U is not enough from a disordered start
    done = [r.eps_max for runs in seeds for r in runs if math.isclose(r.c0, 10.0) and r.stopped_early is None]
    assert crit["rule_10U"]["eps_max"] == pytest.approx([min(done), max(done)])
    text = _text(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01")[1])
    assert f"10 U rule = 10 U: does not meet 0.01 in seeds 1, 2, 3 (max eps {100 * min(done):.3g} %" in text
    readme = " ".join((Path(__file__).resolve().parents[1] / "README.md").read_text().split())
    assert (f"(the 10 U rule, 10 U: failed 1 % in all 3 seeds, max eps {100 * min(done):.3g} to "
            f"{100 * max(done):.3g} % in the {len(done)} whose run went to the end)") in readme


def test_the_runs_above_the_scans_in_readme_are_the_files():
    """README's numbers above the committed scans of monaghan N16 Re10 at 1 % of d are the runs
    benchmarks/disordered_top.py wrote: each the run tune would make at that c0 in that seed."""
    root = Path(__file__).resolve().parents[1]
    runs = [json.loads(f.read_text()) for f in sorted((root / "reports/verify/disordered_top").glob("*.json"))]
    seeds = _seeds("0.01")
    by_c0 = {}
    for r in runs:
        top = max(seeds[r["seed"] - 1], key=lambda x: x.c0)  # the seed's committed run it was built from
        assert RunParams.from_dict(r["params"]).replace(c0=top.c0).key() == top.params.key()
        assert r["stable"] and r["params"]["jitter"] == 0.01
        by_c0.setdefault(r["c0"], []).append(r)
    assert sorted(by_c0) == [25.0, 35.36] and all(len(v) == 3 for v in by_c0.values())
    readme = " ".join((root / "README.md").read_text().split())
    lo = lambda rs, k: f"{100 * min(x[k] for x in rs):.3g}"  # noqa: E731
    hi = lambda rs, k: f"{100 * max(x[k] for x in rs):.3g}"  # noqa: E731
    a, b = by_c0[25.0], by_c0[35.36]
    assert (f"the 3 seeds compressed {lo(a, 'eps_max')} to {hi(a, 'eps_max')} % at 25 U and {lo(b, 'eps_max')} to "
            f"{hi(b, 'eps_max')} % at 35.4 U, with velocity errors of {lo(a + b, 'u_err_l2')} to "
            f"{hi(a + b, 'u_err_l2')} %") in readme
    s1 = max(seeds[0], key=lambda x: x.c0)
    assert f"seed 1 met 1 % by a hair ({100 * s1.eps_max:.4g} %)" in readme and s1.passes(0.01)


def test_a_seeds_cheapest_not_run_elsewhere_is_quoted_with_the_nearest_runs(run_cli):
    """Seed 1's cheapest at 1 % of d, 16.68 U, was not run in seeds 2 and 3, which ran 16.6755 and
    16.6743 U and failed (a reviewer read 'not run' as false): the nearest runs within 1 % are
    quoted, read from the committed files."""
    rec = json.loads(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01", "--json")[1])["recommendation"]
    seeds = _seeds("0.01")
    for p in rec["disordered"]["seeds"]:
        e, c = p.get("elsewhere"), p["cheapest_c0_over_U"]
        if not e:
            continue
        want = []
        for k in e["not_run_in"]:
            x = min(seeds[k - 1], key=lambda r: abs(math.log(r.c0 / c)))
            if abs(math.log(x.c0 / c)) <= 0.01:
                want.append({"seed": k, "c0_over_U": x.c0, "met": x.passes(0.01)})
        assert e["nearest"] == want
    s1 = next(p for p in rec["disordered"]["seeds"] if p["seed"] == 1)
    assert [n["seed"] for n in s1["elsewhere"]["nearest"]] == [2, 3] and not any(n["met"] for n in s1["elsewhere"]["nearest"])


def test_a_compaction_that_just_met_the_tolerance_is_not_printed_as_the_tolerance(run_cli):
    """At 1 % of d the answer's largest compaction over the seeds is 0.9996 % (seed 1): printed
    to 3 digits it read '1 %', the tolerance itself."""
    sol = json.loads(run_cli(*SCENE, "--eps", "0.01", "--jitter", "0.01", "--json")[1])
    worst = sol["recommendation"]["eps_max"]
    assert worst < 0.01 and f"{100 * worst:.3g}" == "1"
    assert f"max compaction {100 * worst:.4g} %" in _text(sol["summary"])
