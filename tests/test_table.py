"""The engine's c0 table (c0tool table --engine): per scene and tolerance pair the cheapest
feasible c0 by the real time-step rule, read from the runs; checked against the tune
searches' own answers, on the committed study and on fake-engine studies."""

from __future__ import annotations

import csv
import io
import json
import statistics

import pytest

from c0tool import cli
from c0tool.core.timestep import viscous_crossover, time_step
from c0tool.engine.fake import FakeEngine
from c0tool.engine.tune import TuneCase, tune
from c0tool.study.calibration import load_studies
from c0tool.study.table import engine_table, table_csv, table_json, table_markdown


@pytest.fixture(scope="module")
def fake_studies(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    tune(TuneCase(kernel="monaghan", N=10, re=10.0, eps_tols=(0.01, 0.02), u_err_tol=None), engine=FakeEngine(),
         out_dir=folder)
    for seed in (1, 2, 3):
        tune(TuneCase(kernel="morris", N=10, re=100.0, eps_tols=(0.01, 0.02), jitter=0.01, seed=seed),
             engine=FakeEngine(), out_dir=folder)
    return load_studies(folder)


def _cost(run, study):
    return 1.0 / time_step(run["params"]["c0"], 1.0, study.summary["k"], study.summary["nu"]).dt


def test_the_table_gives_each_search_its_own_answer_on_the_committed_study():
    """Where only a compaction tolerance is asked, the table's cheapest is the tune's own
    cheapest on every committed scene (both are the fewest steps per unit time among the
    passing runs, ties broken by the smaller max eps), except where that run met it alone
    between two failures (:func:`c0tool.study.table.lone_runs`): then the cheapest of the others,
    what solve gives too."""
    from c0tool.study.table import cell_at, lone_runs

    studies = load_studies()
    assert len(studies) >= 10
    rows = engine_table(studies, (0.005, 0.01, 0.02), (None,))
    for row in rows:
        seeds = [s for s in studies if s.source in row.sources]  # a disordered start's seeds are one row
        assert len(seeds) == len(row.sources) >= 1
        for cell in row.cells:
            answers = []
            for study in seeds:
                tol = next(t for t in study.summary["by_tolerance"] if t["eps_tol"] == cell.eps_tol)
                c0 = None if tol["cheapest"] is None else tol["cheapest"]["c0_over_U"]
                lone = {r.c0 for r in study.results if id(r) in lone_runs(study, cell.eps_tol)}
                others = [r for r in study.results if r.passes(cell.eps_tol) and r.c0 not in lone]
                if c0 in lone:  # the cheapest of the runs not alone, as solve gives it (none: no c0)
                    c0 = cell_at(study, cell.eps_tol).get("c0")
                    assert (c0 is None) == (not others) and (c0 is None or c0 > tol["cheapest"]["c0_over_U"])
                answers.append(c0)
            met = [a for a in answers if a is not None]
            assert cell.feasible == (len(met) == len(answers)) and cell.feasible_seeds == len(met)
            if met:  # the median over the seeds, with their range
                assert cell.cheapest_c0_over_U == pytest.approx(statistics.median(met), rel=1e-12)
                assert cell.cheapest_range == (None if len(met) == 1 else pytest.approx((min(met), max(met))))


def test_a_velocity_tolerance_moves_the_cheapest_to_a_run_that_meets_both(fake_studies):
    rows = engine_table(fake_studies, (0.01,), (None, 0.05))
    (mon,) = [r for r in rows if r.kernel == "monaghan"]
    alone, both = mon.cells
    (study,) = [s for s in fake_studies if s.source in mon.sources]
    # brute force over the stored runs: the cheapest of those that meet both tolerances
    ok = [r for r in study.runs if r["stable"] and not r["truncated"] and r["eps_max"] <= 0.01
          and r["u_err_l2"] <= 0.05]
    if ok:
        least = min(_cost(r, study) for r in ok)
        assert both.feasible and _cost(study.run_at(both.cheapest_c0_over_U), study) == pytest.approx(least)
        assert both.u_err_at <= 0.05 and both.eps_at <= 0.01
    else:
        assert not both.feasible
    assert alone.feasible and (not both.feasible or
                               _cost(study.run_at(both.cheapest_c0_over_U), study) >= _cost(
                                   study.run_at(alone.cheapest_c0_over_U), study) * (1 - 1e-12))


def test_seeds_are_one_row_with_their_median_and_range(fake_studies):
    rows = engine_table(fake_studies, (0.01, 0.02), (None,))
    (jit,) = [r for r in rows if r.kernel == "morris"]
    assert len(jit.sources) == 3 and all(c.seeds == 3 for c in jit.cells)
    assert "s1" not in jit.scene and "_j0.01_" in jit.scene
    for cell in jit.cells:
        if cell.feasible_seeds == 3 and cell.cheapest_range:
            lo, hi = cell.cheapest_range
            assert lo <= cell.cheapest_c0_over_U <= hi


def test_the_regime_follows_from_the_time_step_rule(fake_studies):
    for row in engine_table(fake_studies, (0.01,), (None,)):
        (study,) = [s for s in fake_studies if s.source == row.sources[0]]
        nu, h = study.summary["nu"], study.summary["k"]
        assert row.c0x == viscous_crossover(1.0, h, nu)
        assert (row.regime == "plateau") == (2 * nu / h - 1.0 > 0)
        if row.c0x:  # at c0x both limits give the same step
            ts = time_step(row.c0x, 1.0, h, nu)
            assert ts.dt_cfl == pytest.approx(ts.dt_visc, rel=1e-12)


def test_markdown_csv_and_json_carry_the_same_cells(fake_studies):
    rows = engine_table(fake_studies, (0.01, 0.02), (None, 0.05))
    md = table_markdown(rows).splitlines()
    parsed = list(csv.reader(io.StringIO(table_csv(rows))))
    assert len(md) - 2 == len(parsed) - 1 == sum(len(r.cells) for r in rows)
    doc = json.loads(json.dumps(table_json(rows), allow_nan=False))
    assert len(doc["scenes"]) == len(rows) and "cost_vs_10U" in doc["definitions"]


def test_the_command(capsys, tmp_path):
    assert cli.main(["table", "--engine", "--csv"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0].split(",")
    assert header[:3] == ["scene", "regime", "c0x/U"] and len(out.splitlines()) > 10
    for args in (["table", "--engine", "--metric", "p50"], ["table", "--csv"], ["table", "--engine", "--csv", "--json"],
                 ["table", "--engine", "--tune-dir", str(tmp_path / "none")]):
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert err.startswith("c0tool: error: ") and err.count("\n") == 1


def test_a_split_feasible_set_is_said_beside_the_smallest():
    """monaghan N = 16, Re = 1 meets 0.5 % at 0.051-0.090 U, fails up to 0.37 U and meets it
    again: the smallest feasible c0 alone would read as one range. The failing span is the
    committed runs' own, and no other committed cell has one unless its runs show it."""
    studies = load_studies()
    rows = engine_table(studies, (0.005, 0.01), (None,))
    (row,) = [r for r in rows if r.kernel == "monaghan" and r.N == 16 and r.re == 1.0]
    split, whole = row.cells
    study = next(s for s in studies if s.source in row.sources)
    failing = [r.c0 for r in study.results if not r.passes(0.005, None)]
    assert split.failed_between == (min(c for c in failing if c > split.smallest_c0_over_U),
                                    max(c for c in failing if c < split.cheapest_c0_over_U))
    assert whole.failed_between is None
    assert "(runs at 0.103 to 0.367 failed)" in table_markdown([row])
    for r in rows:
        for c in r.cells:
            if c.failed_between:
                lo, hi = c.failed_between
                assert c.smallest_c0_over_U < lo <= hi < c.cheapest_c0_over_U


def test_the_lessons_set_a_wcsph_scene_beside_its_summation_scene(tmp_path):
    """A scene run with PySPH's WCSPHScheme is a lesson beside the same scene with the paper's
    summation density: both cheapest c0 and velocity errors, each from its own row."""
    from c0tool.study.lessons import regime_lessons

    for scheme in ("summation", "wcsph"):
        tune(TuneCase(kernel="monaghan", N=10, re=10.0, eps_tols=(0.01,), scheme=scheme), engine=FakeEngine(),
             out_dir=tmp_path)
    rows = engine_table(load_studies(tmp_path), (0.01,), (None, 0.01))
    lessons = regime_lessons(rows, eps=0.01)
    (w,) = lessons["scheme"]
    by_scheme = {r.scheme: next(c for c in r.cells if c.u_err_tol is None) for r in rows}
    assert w["scheme"] == "wcsph" and "wcsph" in w["scene"] and "wcsph" not in w["base"]
    assert w["cheapest"] == by_scheme["wcsph"].cheapest_c0_over_U
    assert w["base_cheapest"] == by_scheme["summation"].cheapest_c0_over_U
    assert not lessons["alpha"] and not lessons["jitter"]
    assert lessons["regimes"]["plateau"]["scenes"] + lessons["regimes"]["acoustic"]["scenes"] == 1  # summation only


def test_a_wcsph_scene_is_a_lesson_beside_its_summation_scene_with_its_blown_up_runs():
    """wendland-c2 N10 Re100 with WCSPHScheme: no c0 met 1 % in it or in its summation scene (whose
    lattice alone compresses 2.96 %), and two of its runs blew up (PySPH's neighbour search gave
    up on them). The lesson says both, read from the committed runs."""
    from c0tool.study.calibration import TUNE_DIR
    from c0tool.study.lessons import regime_lessons

    studies = load_studies(TUNE_DIR)
    (st,) = [s for s in studies if s.source.endswith("wendland-c2_wcsph_N10_re100_a0.1_k1_j0_mrho0.json")]
    rows = engine_table(studies, (0.01,), (None,))
    (w,) = [w for w in regime_lessons(rows, eps=0.01, studies=studies)["scheme"]
            if w["scene"] == "wendland-c2, N 10, Re 100 (wcsph)"]
    assert w["base"] == "wendland-c2, N 10, Re 100" and w["base_cheapest"] is None and w["cheapest"] is None
    assert w["unstable"] == sorted(r.c0 for r in st.results if not r.stable) and len(w["unstable"]) == 2


def test_a_velocity_column_keeps_the_compaction_columns_c0_where_it_meets_both():
    """Equally cheap runs on a plateau: a column with a velocity tolerance names the same c0 as the
    compaction-only column wherever that c0 meets both (it used to name another c0 of the same
    cost, read as '10 U misses a 1 % velocity error' when 10 U had 0.957 %)."""
    from c0tool.study.calibration import TUNE_DIR

    rows = engine_table(load_studies(TUNE_DIR), (0.01,), (None, 0.01, 0.02, 0.05))
    checked = 0
    for row in rows:
        alone = next(c for c in row.cells if c.u_err_tol is None)
        if not alone.feasible or alone.u_err_at is None or alone.seeds != 1:
            continue
        for c in row.cells:
            if c.u_err_tol is not None and alone.u_err_at <= c.u_err_tol:
                assert c.cheapest_c0_over_U == alone.cheapest_c0_over_U, (row.label, c.u_err_tol)
                checked += 1
    assert checked >= 10
    (re1,) = [r for r in rows if r.label == "monaghan, N 10, Re 1"]
    assert [c.cheapest_c0_over_U for c in re1.cells] == [10.0] * 4  # 0.957 % meets 1 %


def test_the_disordered_starts_scatter_at_the_top_of_their_scans_is_the_files():
    from c0tool.study.calibration import TUNE_DIR
    from c0tool.study.lessons import TOP_OF_SCAN, regime_lessons

    studies = load_studies(TUNE_DIR)
    L = regime_lessons(engine_table(studies, (0.01,), (None, 0.01)), 0.01, 0.01, None, studies)
    assert L["jitter"]
    for j in L["jitter"]:
        kernel = j["base"].split(",")[0]  # "monaghan, N 16, Re 10"
        seeds = [s for s in studies if s.case.get("jitter") == j["jitter"] and s.case["kernel"] == kernel]
        eps, steady = [], True
        for s in seeds:
            runs = sorted((r for r in s.runs if r["stable"] and not r.get("stopped_early")), key=lambda r: r["params"]["c0"])
            top = runs[-1]["params"]["c0"]
            e = [r["eps_max"] for r in runs if r["params"]["c0"] >= top / TOP_OF_SCAN * (1 - 1e-9)]
            eps += e
            steady = steady and e == sorted(e, reverse=True)
        assert j["top"]["eps"] == [min(eps), max(eps)] and j["top"]["steady"] == steady


def test_the_runs_that_failed_above_the_cheapest_are_said():
    """At alpha = 0.02 the feasible c0 are two bands (morris N10 Re100 meets 1 % at 0.035-0.066 U,
    fails from 0.15 to 10 U, meets it again from 14.1 U): a cheapest alone reads as a floor.
    The failing span is the committed runs' own; a cell without failures above has none."""
    from c0tool.study.table import failures_above

    studies = load_studies()
    rows = engine_table(studies, (0.01,), (None,))
    (row,) = [r for r in rows if r.kernel == "morris" and r.N == 10 and r.re == 100.0 and r.alpha == 0.02]
    (cell,) = row.cells
    study = next(s for s in studies if s.source in row.sources)
    runs = sorted(study.results, key=lambda r: r.c0)
    above = [r for r in runs if r.c0 > cell.cheapest_c0_over_U]
    failing = [r.c0 for r in above if not r.passes(0.01, None)]
    assert failing and cell.failed_above == (min(failing), max(failing))
    f = failures_above(study, cell.cheapest_c0_over_U, 0.01)
    assert f["count"] == len(failing) and f["band_top"] < min(failing) < max(failing) < f["again_from"]
    # the band's top and the next band's start are passing runs with no run between them and the failures
    assert [r.c0 for r in runs if f["band_top"] < r.c0 < f["again_from"]] == failing
    assert all(r.passes(0.01, None) for r in runs if r.c0 in (f["band_top"], f["again_from"]))
    assert f"(runs at {min(failing):.3g} to {max(failing):.3g} above it failed)" in table_markdown([row])
    # a lattice scene at alpha = 0.1 whose compaction falls with c0 above its cheapest has none
    (plain,) = [r for r in engine_table(studies, (0.01,), (None,)) if r.scene == "monaghan_summation_N16_re10_a0.1_k1_j0_mrho0"]
    assert plain.cells[0].failed_above is None
    assert failures_above(next(s for s in studies if s.source in plain.sources), plain.cells[0].cheapest_c0_over_U,
                          0.01) is None


def test_failures_above_several_seeds_merge_what_each_seed_shows():
    """failed_above over seeds (solve --jitter's) is each seed's failures_above merged: the spans'
    hull, the counts summed, the lowest band top, the highest again_from with its own run's
    velocity error; one study gives its own (solve's lattice answer)."""
    from c0tool.study.table import failed_above_all, failures_above

    seeds = [s for s in load_studies() if "_j0.02s" in s.source and s.case["kernel"] == "monaghan"]
    assert len(seeds) == 3
    c0 = min(r.c0 for r in seeds[1].results if r.passes(0.02, None) and r.c0 > 5)  # seed 2's own cheapest, 9.35 U
    each = [f for s in seeds if (f := failures_above(s, c0, 0.02)) is not None]
    merged = failed_above_all(seeds, c0, 0.02)
    assert len(each) >= 2 and merged["count"] == sum(f["count"] for f in each)
    assert merged["c0_over_U"] == [min(f["failed"][0] for f in each), max(f["failed"][1] for f in each)]
    assert merged["band_top"] == min(f["band_top"] for f in each)
    assert merged["again_from"] == max(f["again_from"] for f in each)
    (s, run) = next((s, r) for s in seeds for r in s.results if r.c0 == merged["again_from"]
                    and failures_above(s, c0, 0.02) and failures_above(s, c0, 0.02)["again_from"] == r.c0)
    assert merged["again_u_err"] == pytest.approx(run.u_err_l2)
    one = failed_above_all([seeds[1]], c0, 0.02)
    f = failures_above(seeds[1], c0, 0.02)
    assert one["c0_over_U"] == list(f["failed"]) and one["count"] == f["count"] and one["again_from"] == f["again_from"]


def test_a_metric_the_runs_did_not_record_is_not_measured_not_infeasible():
    """eps_p99 was added to the runs after the first scenes were committed: their p99 cells said
    'none feasible' (feasible false) where max met the tolerance at 0.318 %. A cell whose runs
    recorded the metric in none is not measured (feasible null); in some, it says in how many."""
    import math

    studies = load_studies()
    rows = {r.scene: r for r in engine_table(studies, (0.01,), (None,), metric="p99")}
    seen = {"none": 0, "some": 0}
    for s in studies:
        done = [r for r in s.results if r.complete]
        have = sum(math.isfinite(r.eps_p99) for r in done)
        row = next((r for name, r in rows.items() if name == s.source.rsplit("/", 1)[-1].removesuffix(".json")), None)
        if row is None or len(row.sources) > 1 or have == len(done):
            continue
        cell = row.cells[0]
        assert cell.recorded == (have, len(done))
        if have == 0:
            seen["none"] += 1
            assert cell.feasible is None
            assert "not measured (p99 not recorded in its runs)" in table_csv([row])
        else:
            seen["some"] += 1
            assert f"(p99 recorded in {have} of its {len(done)} runs)" in table_csv([row])
    assert seen["none"] and seen["some"]  # both kinds are committed
    # max is recorded in every run: no mark
    assert all(c.recorded is None for r in engine_table(studies, (0.01,), (None,)) for c in r.cells)


def test_engine_table_options_select_or_are_refused(run_cli):
    """--kernels morris, --k 1.3, --alpha 0.02 ... all printed the whole engine table (exit 0), as if
    they had selected it: --kernels now selects its rows, and an option of the paper's table alone
    is refused, naming it (exit 2, nothing on stdout)."""
    import json as _json

    code, out, _ = run_cli("table", "--engine", "--json")
    every = {r["kernel"] for r in _json.loads(out)["scenes"]}
    assert {"monaghan", "morris"} <= every
    code, out, _ = run_cli("table", "--engine", "--json", "--kernels", "morris")
    assert code == 0 and {r["kernel"] for r in _json.loads(out)["scenes"]} == {"morris"}
    for args, opt in ((("--k", "1.3"), "--k"), (("--alpha", "0.02"), "--alpha"), (("--layers", "10"), "--layers"),
                      (("--p", "0.01"), "--p"), (("--laplacian", "morris"), "--laplacian")):
        code, out, err = run_cli("table", "--engine", *args)
        assert code == 2 and out == "" and err.startswith(f"c0tool: error: {opt} does not go with --engine"), args
    code, out, err = run_cli("table", "--engine", "--kernels", "foo")
    assert code == 2 and out == "" and "--kernels" in err


def test_a_scene_whose_tune_has_not_finished_is_named_as_left_out(run_cli, tmp_path):
    """The engine table holds finished tunes only, and left the two unfinished scenes of the study out
    without a word: a note on stderr names them (stdout stays the table); none where all finished."""
    import shutil

    from c0tool.study.calibration import TUNE_DIR

    folder = tmp_path / "tune"
    folder.mkdir()
    name = "morris_summation_N16_re10_a0.1_k1_j0_mrho0.json"
    for f in ("monaghan_summation_N16_re10_a0.1_k1_j0_mrho0.json", name):
        shutil.copy(TUNE_DIR / f, folder / f)
    code, out, err = run_cli("table", "--engine", "--tune-dir", str(folder))
    assert code == 0 and "not finished" not in err and "morris_summation_N16_re10" in out
    doc = json.loads((folder / name).read_text())
    doc.pop("summary")
    (folder / name).write_text(json.dumps(doc))
    code, out, err = run_cli("table", "--engine", "--tune-dir", str(folder))
    assert code == 0 and "morris_summation_N16_re10" not in out
    assert "note: 1 scene(s) whose tune has not finished are not in the table" in err and name in err
    code, out, err = run_cli("table", "--engine", "--tune-dir", str(folder), "--kernels", "monaghan")
    assert "not finished" not in err
    code, out, err = run_cli("-q", "table", "--engine", "--tune-dir", str(folder))
    assert err == ""
