"""solve's answers held out against the committed scenes (c0tool.study.holdout, benchmarks/holdout_check.py).

The committed record must be the study's as it is (a scene added without rerunning the
check fails here), its counts must be its rows', each row's verdict must be what the
held-out scene's runs say of the c0 given (and of a nearest case's c0 quoted beside the rule),
and solve must say the record beside its answer. The slow test asks solve again for held-out
scenes and compares.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

from c0tool.study.calibration import TUNE_DIR, load_studies
from c0tool.study.holdout import VERDICTS, committed, held_out_scenes, judge, record

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("holdout_check", ROOT / "benchmarks" / "holdout_check.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def doc():
    d = committed(TUNE_DIR)
    assert d is not None, "reports/tune/holdout.json: run python benchmarks/holdout_check.py --write"
    return d


def test_the_record_is_of_the_committed_study_as_it_is(doc):
    assert doc["current"], ("the study changed since reports/tune/holdout.json was measured: "
                            "python benchmarks/holdout_check.py --write")
    asked = {(r["file"], r["eps_tol"]) for r in doc["rows"]}
    expected = {(Path(s.source).name, v["eps_tol"]) for s in held_out_scenes(TUNE_DIR) for v in s.summary["by_tolerance"]}
    assert asked == expected


def test_the_counts_are_the_rows_and_each_verdict_is_the_held_out_runs(doc):
    studies = {Path(s.source).name: s for s in load_studies(TUNE_DIR)}
    for basis, b in doc["by_basis"].items():
        rows = [r for r in doc["rows"] if r["basis"] == basis]
        assert b["answers"] == len(rows)
        for v in VERDICTS:
            assert b[v] == sum(r["verdict"] == v for r in rows), (basis, v)
            assert b["both"][v] == sum(r["verdict_both"] == v for r in rows), (basis, v)
        assert b["none_right"] == sum(r["c0_over_U"] is None and r["own_cheapest"] is None for r in rows)
        assert b["none_wrong"] == sum(r["c0_over_U"] is None and r["own_cheapest"] is not None for r in rows)
    for r in doc["rows"]:
        if r["borrowed_c0_over_U"] is not None:  # a nearest case's c0, quoted beside the rule
            assert r["basis"] == "rule"
            assert r["borrowed_verdict"] == judge(studies[r["file"]], r["borrowed_c0_over_U"], r["eps_tol"]), r
        if r["c0_over_U"] is None:
            assert r["verdict"] is None
            continue
        assert r["verdict"] == judge(studies[r["file"]], r["c0_over_U"], r["eps_tol"]), r
        assert r["verdict_both"] == judge(studies[r["file"]], r["c0_over_U"], r["eps_tol"], r["u_err_tol"]), r
    beside = [r for r in doc["rows"] if r["borrowed_verdict"] is not None]
    bb = doc["by_basis"]["rule"]["beside_borrowed"]
    assert bb["answers"] == len(beside) > 0 and bb["farthest"] == max(r["borrowed_distance"] for r in beside)
    assert bb["rule_met"] == bb["rule"]["met"] == sum(r["verdict"] == "met" for r in beside)
    assert bb["borrowed_met"] == bb["borrowed"]["met"] == sum(r["borrowed_verdict"] == "met" for r in beside)


def _json(run_cli, *args):
    code, out, err = run_cli(*args, "--json")
    assert code == 0, err
    return json.loads(out)


def test_a_rule_answer_beside_a_nearest_case_says_how_each_fared_on_scenes_it_had_not_seen(run_cli, doc):
    # PySPH's WCSPHScheme at N 13 between the committed N 10 and 16: the rule answers, N 16's c0 quoted beside it
    args = ["solve", "--kernel", "monaghan", "--scheme", "wcsph", "--eps", "0.01", "--layers", "13", "--re", "100"]
    rec = _json(run_cli, *args)["recommendation"]
    assert rec["basis"] == "rule" and rec["nearest"] is not None and rec["c0_over_U"] == pytest.approx(10.0)
    got, b = rec["holdout"], doc["by_basis"]["rule"]
    assert (got["answers"], got["met"], got["failed"]) == (b["answers"], b["met"], b["failed"])
    bb = b["beside_borrowed"]
    code, out, _ = run_cli(*args)
    first = " ".join(out.split("\n\n")[0].split())
    assert code == 0 and (f"Held out one scene at a time, such a c0 met the held-out scene's compaction tolerance in "
                          f"{bb['borrowed_met']} of {bb['answers']} answers, the rule's in {bb['rule_met']} of the same "
                          f"{bb['answers']}.") in first
    assert rec["nearest"]["record"]["borrowed_met"] == bb["borrowed_met"]
    assert (f"the rule's c0, where solve gave it for a held-out scene, met the held-out scene's compaction tolerance "
            f"in {b['met']} of {b['answers']} answers") in first
    assert run_cli(*args, "-q")[1].strip() == "10"  # the answer, not the other scene's c0


def test_a_model_answer_says_its_record_too(run_cli, doc):
    code, out, _ = run_cli("solve", "--kernel", "morris", "--eps", "0.01")  # N 20, Re 100: between committed scenes
    first = " ".join(out.split("\n\n")[0].split())
    b = doc["by_basis"]["model"]
    assert code == 0 and "predicted, not measured" in first
    assert f"c0s from the model met the held-out scene's compaction tolerance in {b['met']} of {b['answers']} answers" in first


def test_the_record_measured_the_nearest_cases_c0_where_solve_quotes_it(doc):
    from c0tool.study.recommend import BASES, NEAREST_WITHIN

    near = [r["borrowed_distance"] for r in doc["rows"] if r["borrowed_c0_over_U"] is not None]
    assert near and max(near) <= NEAREST_WITHIN * (1 + 1e-9)
    assert set(doc["by_basis"]) <= set(BASES)  # the record is of solve's bases as they are


def test_a_measured_answer_carries_no_record(run_cli):
    rec = _json(run_cli, "solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10")["recommendation"]
    assert rec["basis"] == "measured" and rec["holdout"] is None


def test_a_disordered_start_is_not_given_the_lattice_starts_record(run_cli):
    rec = _json(run_cli, "solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                "--jitter", "0.03")["recommendation"]
    assert rec["holdout"] is None


def test_record_of_a_folder_without_one_is_none(tmp_path):
    assert committed(tmp_path) is None and record("rule", tmp_path) is None


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["monaghan_wcsph_N10_re10_a0.1_k1_j0_mrho0", "morris_summation_N16_re10_a0.1_k1_j0_mrho0"])
def test_solve_asked_again_gives_the_committed_rows(doc, stem):
    bench = _bench()
    study = next(s for s in held_out_scenes(TUNE_DIR) if Path(s.source).name == f"{stem}.json")
    every = [p for p in sorted(Path(TUNE_DIR).glob("*.json")) if p.name != "holdout.json"]
    again = list(bench.rows_for(study, every))
    kept = [r for r in doc["rows"] if r["file"] == f"{stem}.json"]
    assert len(again) == len(kept) > 0
    for a, k in zip(again, kept):
        assert (a["basis"], a["verdict"], a["verdict_both"]) == (k["basis"], k["verdict"], k["verdict_both"])
        assert (a["c0_over_U"] is None) == (k["c0_over_U"] is None)
        if a["c0_over_U"] is not None:
            assert math.isclose(a["c0_over_U"], k["c0_over_U"], rel_tol=1e-9)
    json.dumps(again)  # the rows the benchmark writes are plain JSON


def test_readme_and_engine_md_quote_the_committed_record(doc):
    text = " ".join(" ".join((ROOT / n).read_text(encoding="utf-8") for n in ("README.md", "docs/engine.md")).split())
    b = doc["by_basis"]
    bb = b["rule"]["beside_borrowed"]
    near = [r for r in doc["rows"] if r["borrowed_verdict"] is not None]
    wcsph = sum("_wcsph_" in r["file"] for r in near)
    low_alpha = sum("_a0.02_" in r["file"] for r in near)
    for quote in (
            f"which met the tolerance in {b['model']['met']} of {b['model']['answers']} answers for committed scenes "
            f"held out of the study, or the practitioners' rule marked \"not measured\", which met it in "
            f"{b['rule']['met']} of {b['rule']['answers']}",
            f"({len({r['file'] for r in doc['rows']})} scenes held out, {len(doc['rows'])} answers)",
            f"the model's c0 met the compaction tolerance in {b['model']['met']} of {b['model']['answers']} answers, the "
            f"rule's in {b['rule']['met']} of {b['rule']['answers']}, and \"no c0\" was right in "
            f"{b['none']['none_right']} of {b['none']['answers']}",
            f"For {bb['answers']} of the rule's answers a nearest committed case",
            f"its c0 met the held-out scene's compaction tolerance in {bb['borrowed_met']} of them, the rule's in "
            f"{bb['rule_met']}",
            f"{wcsph + low_alpha} of the {len(near)} were for a variant set-up ({wcsph} for `--scheme wcsph`, "
            f"{low_alpha} at alpha = 0.02)"):
        assert " ".join(quote.split()) in text, quote
    row = next(r for r in near if r["file"] == "monaghan_wcsph_N16_re100_a0.1_k1_j0_mrho0.json" and r["eps_tol"] == 0.01)
    assert row["borrowed_verdict"] == "failed"
    assert f"N = 10's {row['borrowed_c0_over_U']:.3g} U, where N = 16 needed {row['own_cheapest']:.3g} U" in text
