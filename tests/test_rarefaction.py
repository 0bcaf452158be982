"""The density below rho0 at a recommended c0, which the one-sided tolerance does not bound,
and ``--metric abs``, which bounds it: read from the committed study (reports/tune) with this
test's own reading of the runs; nothing here runs PySPH."""

from __future__ import annotations

import json
import math

import pytest

from c0tool.engine.spec import METRICS, RUNNING_MAX_BOUNDS
from c0tool.study.calibration import TUNE_DIR


def _runs(name: str) -> list[dict]:
    return json.loads((TUNE_DIR / name).read_text())["runs"]


def _complete(r: dict) -> bool:
    return r["stable"] and not r["truncated"] and not r.get("stopped_early")


def _at(runs: list[dict], c0: float) -> dict:
    return next(r for r in runs if math.isclose(r["params"]["c0"], c0, rel_tol=1e-9))


def test_abs_bounds_the_two_sided_compaction_and_is_never_below_the_max():
    assert METRICS["abs"] == "compaction_max" and "abs" in RUNNING_MAX_BOUNDS
    for r in _runs("monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.json"):
        if _complete(r):  # |eps| >= eps: what lets the running max stop and refuse abs runs too
            assert r["compaction_max"] >= r["eps_max"] - 1e-15
            assert r["compaction_max"] == pytest.approx(max(r["eps_max"], -r["eps_min"]), rel=1e-12)


def test_solve_warns_where_the_recommended_c0_rarefies_past_the_tolerance(run_cli):
    name = "monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.json"
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "100",
                             "--json")[1])
    rec = sol["recommendation"]
    runs = _runs(name)
    at = _at(runs, rec["c0_over_U"])
    assert rec["rarefaction"]["eps_min"] == at["eps_min"] < -0.01 and at["eps_max"] <= 0.01
    # this test's own reading: no complete run of the scan kept |eps| within 1 %
    met = [r for r in runs if _complete(r) and r["compaction_max"] <= 0.01]
    assert (rec["rarefaction"]["abs"] is None) == (not met)
    words = " ".join(w for w in rec["warnings"] if "below rho0" in w)
    assert f"{100 * at['eps_min']:.3g} %" in words and "--metric abs" in words and "cut-off EOS" in words


def test_the_abs_answer_is_the_scans_cheapest_run_with_the_two_sided_bound(run_cli):
    name = "monaghan_wcsph_N10_re100_a0.1_k1_j0_mrho0.json"  # Tait EOS, no cut-off
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "10", "--re", "100",
                             "--scheme", "wcsph", "--json")[1])
    rec = sol["recommendation"]
    got = rec["rarefaction"]["abs"]
    met = [r for r in _runs(name) if _complete(r) and r["compaction_max"] <= 0.01]
    assert got is not None and got["c0_over_U"] >= min(r["params"]["c0"] for r in met)
    run = _at(met, got["c0_over_U"])
    assert got["eps"] == run["compaction_max"] and got["u_err_l2"] == run["u_err_l2"]
    # in the acoustic regime the cheapest is the smallest c0 that met it and not alone between two
    # failures (c0tool.study.table.lone_runs: 14.1 U met |eps| <= 1 % alone, 13.7 and 15 U failing)
    from c0tool.study.calibration import load_studies
    from c0tool.study.table import lone_runs

    study = next(s for s in load_studies() if s.source.endswith(name))
    lone = {r.c0 for r in study.results if id(r) in lone_runs(study, 0.01, metric="abs")}
    assert got["c0_over_U"] == min(r["params"]["c0"] for r in met if r["params"]["c0"] not in lone)
    assert got["c0_over_U"] > rec["c0_over_U"] and got["steps_vs_10U"] > rec["steps_vs_10U"]
    words = " ".join(w for w in rec["warnings"] if "below rho0" in w)
    assert f"{got['c0_over_U']:.4g} U" in words and "cut-off" not in words


def test_no_rarefaction_warning_where_the_density_stays_within_the_tolerance(run_cli):
    sol = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--json")[1])
    rec = sol["recommendation"]
    at = _at(_runs("morris_summation_N16_re10_a0.1_k1_j0_mrho0.json"), rec["c0_over_U"])
    assert -at["eps_min"] <= 0.01 and rec["rarefaction"] is None
    assert not any("below rho0" in w for w in rec["warnings"])


def test_a_disordered_start_takes_the_lowest_over_its_seeds(run_cli):
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--jitter", "0.01", "--json")[1])
    rec = sol["recommendation"]
    lows = [_at(_runs(src.split("/")[-1]), rec["c0_over_U"])["eps_min"] for src in rec["disordered"]["sources"]]
    assert len(lows) == 3 and rec["rarefaction"]["eps_min"] == min(lows)


def test_abs_runs_stop_early_on_the_running_max_and_fail_for_sure_above_it(tmp_path, capsys, monkeypatch):
    """|eps| >= eps, so a running max above the tolerance fails abs as it fails max (and a tune
    with --metric abs stops such runs early), while mean is not stopped on it."""
    from c0tool import cli
    from c0tool.engine.spec import RunResult
    from c0tool.engine.tune import ENGINE_ENV, TuneCase

    case = dict(kernel="monaghan", N=10, re=100.0, eps_tols=(0.01,))
    assert TuneCase(**case, metric="abs").params(5.0, stop=True).stop_eps == 0.01
    assert TuneCase(**case, metric="mean").params(5.0, stop=True).stop_eps is None
    monkeypatch.setenv(ENGINE_ENV, "fake")
    assert cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100", "--metric", "abs",
                     "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    runs = [RunResult.from_dict(r) for r in json.loads(next(tmp_path.glob("*.json")).read_text())["runs"]]
    stopped = [r for r in runs if r.stopped_early]
    assert doc["metric"] == "abs" and stopped
    r = stopped[0]
    assert r.eps_max > 0.01 and r.fails_for_sure((0.01,), metric="abs") and not r.fails_for_sure((0.01,), metric="mean")
    chosen = next(x for x in runs if x.c0 == doc["cheapest"]["c0"])
    assert chosen.compaction_max <= 0.01 and not any(x.passes(0.01, metric="abs") for x in runs if x.c0 < chosen.c0)


def test_a_prediction_says_how_far_its_regimes_scenes_fell_below_rho0(run_cli):
    """The model's c0 has no run; the warning quotes the committed scenes of its regime (here
    the acoustic one, Re = 100 at N 10 and 16), each at its own cheapest c0 meeting 1 %."""
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "13", "--re", "100",
                             "--json")[1])
    rec = sol["recommendation"]
    assert rec["basis"] == "model" and rec["rarefaction"] is None
    lows = []
    for f in sorted(TUNE_DIR.glob("*_summation_N*_re100_a0.1_k1_j0_mrho0.json")):
        doc = json.loads(f.read_text())
        if "summary" not in doc:  # an unfinished tune, committed for the resume: no verdict yet
            continue
        v = next(v for v in doc["summary"]["by_tolerance"] if v["eps_tol"] == 0.01)
        if v["cheapest"] is not None:  # (a scene no c0 met has no cheapest to read)
            lows.append(_at(doc["runs"], v["cheapest"]["c0_over_U"])["eps_min"])
    (w,) = [w for w in rec["warnings"] if w.startswith("how far the density falls below rho0")]
    assert f"in the {len(lows)} committed scene(s)" in w
    assert f"{100 * min(lows):.3g} % to {100 * max(lows):.3g} %" in w


def test_the_rarefaction_is_judged_at_the_tolerance_asked(run_cli):
    """monaghan N 24, Re 10 answers eps0 = 1.2 % with the committed 1 % answer, 1.29 U; its run fell
    to -1.11 %, within the 1.2 % asked though beyond the committed 1 %: no warning (it used to warn,
    and to say no run kept |eps| within 1 % where three kept it within 1.2 %)."""
    args = ["solve", "--kernel", "monaghan", "--layers", "24", "--re", "10", "--json"]
    rec = json.loads(run_cli(*args[:1], "--eps", "0.012", *args[1:])[1])["recommendation"]
    at = _at(_runs("monaghan_summation_N24_re10_a0.1_k1_j0_mrho0.json"), rec["c0_over_U"])
    assert rec["eps_tol"] < 0.012 and -0.012 < at["eps_min"] < -rec["eps_tol"]
    assert rec["rarefaction"] is None and not any("below rho0" in w for w in rec["warnings"])
