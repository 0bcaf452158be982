"""c0tool tune: the scan-and-refine search, its verdicts, its results file and its command.

Every test but the last runs on the fake engine (:mod:`c0tool.engine.fake`), an analytic
response with a non-monotone band, so the search is checked against crossings known in
closed form and needs no PySPH.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from c0tool import cli
from c0tool.engine import tune as tune_module
from c0tool.engine.fake import FakeEngine
from c0tool.engine.tune import ENGINE_ENV, TuneCase, brackets, tune

ROOT = Path(__file__).resolve().parents[1]

#: a response with a wide passing band at 1 % (about 0.06 .. 0.3 U), a compressing band
#: near 0.5 U and a fall beyond: three crossings of 1 %, one of 0.2 %
BAND = ((0.03, 0.035), (0.08, 0.005), (0.2, 0.005), (0.5, 0.2), (2.0, 0.05), (6.0, 0.005), (10.0, 0.0016))


def analytic_crossings(table, tol):
    """Where the fake's log-log interpolation of ``table`` crosses ``tol`` (and beyond its end)."""
    xs, ys = np.log([c for c, _ in table]), np.log([e for _, e in table])
    out = []
    for i in range(len(xs) - 1):
        a, b = ys[i] - math.log(tol), ys[i + 1] - math.log(tol)
        if a * b < 0:
            out.append(math.exp(xs[i] + (xs[i + 1] - xs[i]) * a / (a - b)))
    if ys[-1] > math.log(tol):  # beyond the table the fake falls as c0^-2
        out.append(math.exp(xs[-1] + (ys[-1] - math.log(tol)) / 2.0))
    return out


def comparable(doc):
    """A --json document without what legitimately differs between runs of it: timings, the
    command, and what this session made or reused (a resumed tune reuses every run)."""
    doc = json.loads(json.dumps(doc))
    for key in ("tune_wall_time_s", "command", "time_to_answer_s", "runs_made", "runs_reused", "steps_simulated"):
        doc.pop(key)
    for r in doc["runs"]:
        r.pop("wall_time_s")
    return doc


def test_scan_and_refinement_find_every_crossing_of_a_non_monotone_response():
    case = TuneCase("monaghan", eps_tols=(0.01, 0.002), N=16, re=100.0, find="map")
    res = tune(case, engine=FakeEngine(table=BAND))
    runs = res.runs
    for v in res.verdicts:
        expected = analytic_crossings(BAND, v.eps_tol)
        found = [(a.c0, b.c0) for a, b, pa, pb in zip(runs, runs[1:], v.feasible, v.feasible[1:]) if pa != pb]
        assert len(found) == len(expected), (v.eps_tol, found, expected)
        for (lo, hi), c in zip(found, expected):
            assert lo <= c <= hi and hi / lo <= 1.05, (v.eps_tol, lo, c, hi)
    assert not brackets(runs, case)  # nothing is left to refine
    ranges = res.headline.ranges  # 1 %: the low band and the high end
    c1, c2, c3 = analytic_crossings(BAND, 0.01)
    assert len(ranges) == 2
    assert c1 <= ranges[0][0] <= c1 * 1.05 and c2 / 1.05 <= ranges[0][1] <= c2
    assert c3 <= ranges[1][0] <= c3 * 1.05 and ranges[1][1] == pytest.approx(runs[-1].c0)
    assert res.headline.cheapest.c0 == pytest.approx(ranges[0][0])  # CFL-bound: the lowest passing c0


def test_the_scan_reaches_below_the_papers_c0_and_above_every_rule():
    case = TuneCase("monaghan", eps_tols=(0.01,), re=10.0, find="map", criteria="all")
    res = tune(case, engine=FakeEngine())
    crit = res.headline.criteria
    c0s = [r.c0 for r in res.runs]
    assert min(c0s) < crit["paper"].c0 and max(c0s) > max(10.0, crit["rule_10U"].c0, crit["morris1997"].c0)
    for c in crit.values():  # every criterion is a measured run of the same set
        assert c.run is not None and c.run.c0 == c.c0
    assert crit["rule_10U"].c0 == pytest.approx(10.0)


def test_unstable_runs_fail_and_the_edge_of_stability_is_refined():
    fake = FakeEngine(table=((0.01, 0.001), (100.0, 0.001)), unstable_below=0.5)
    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0, criteria="all"), engine=fake)
    doc = res.to_json()
    unstable = [r for r in doc["runs"] if not r["stable"]]
    assert unstable and all(not r["feasible"] and r["c0"] < 0.5 for r in unstable)
    lo = doc["feasible_ranges"][0][0]
    assert 0.5 <= lo <= 0.5 * 1.05
    assert not doc["criteria"]["paper"]["feasible"]  # the paper's c0 is far below 0.5 U here


def test_cheapest_when_the_viscous_limit_binds_is_the_smallest_error_among_equal_costs():
    # Re = 1: dt_visc = 0.125 h^2 / nu binds for every c0 below about 27 U, so all c0 cost the same
    fake = FakeEngine(table=((0.01, 0.05), (1.0, 0.009), (30.0, 0.0001)))
    case = TuneCase("monaghan", eps_tols=(0.01,), re=1.0, find="map", criteria="all")
    res = tune(case, engine=fake)
    v = res.headline
    passing = [r for r, ok in zip(res.runs, v.feasible) if ok]
    viscous = [r for r in passing if r.dt_limit == "viscous"]
    assert len(viscous) > 1 and len(v.same_cost) == len(viscous)
    assert v.cheapest.dt_limit == "viscous"
    assert v.cheapest.eps_max == min(r.eps_max for r in viscous)  # not the lowest c0
    assert v.cheapest.c0 > min(r.c0 for r in viscous)
    for name in ("rule_10U", "morris1997"):  # 10 U and Morris also sit under the viscous limit
        assert v.criteria[name].steps_vs_cheapest == pytest.approx(1.0)

    # an engine shortens dt so that whole steps end the run: its own 1/dt differs from run to
    # run by parts in 10^4, which must not break the tie (the cost is the rule's 1/dt)
    def shortened(params, **kw):
        res = fake(params, **kw)
        return dataclasses.replace(res, dt=res.dt * (1 - 1e-4 * (params.c0 % 1)),
                                   steps_per_time=res.steps_per_time * (1 + 1e-4 * (params.c0 % 1)))

    assert tune(case, engine=shortened).headline.cheapest.c0 == v.cheapest.c0


def test_nothing_feasible_gives_no_cheapest_and_the_closest_run():
    fake = FakeEngine(table=((0.01, 0.5), (100.0, 0.05)))
    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=10.0), engine=fake)
    doc = res.to_json()
    assert doc["cheapest"] is None and doc["feasible_ranges"] == []
    assert all(c["steps_vs_cheapest"] is None and not c["feasible"] for c in doc["criteria"].values())
    closest = doc["by_tolerance"][0]["closest"]
    assert closest["eps_max"] == min(r["eps_max"] for r in doc["runs"])


def test_velocity_tolerance_narrows_the_feasible_set():
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0, find="map")
    loose = tune(case, engine=FakeEngine(table=BAND)).headline.ranges
    tight = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0, u_err_tol=0.05, find="map"),
                 engine=FakeEngine(table=BAND)).to_json()
    assert len(loose) == 2 and len(tight["feasible_ranges"]) == 1  # u err = 0.01 + 0.026 c0 cuts the top
    assert all(r["u_err_l2"] <= 0.05 for r in tight["runs"] if r["feasible"])


#: the contract's keys (README); the second set was added by issue 18 and kept apart so that
#: a key of the first can never silently go
RUN_KEYS = {"c0", "c0_over_U", "eps_max", "compaction_mean", "u_err_l2", "flow_rate_ratio", "steps", "dt",
            "dt_limit", "stable", "feasible", "wall_time_s"} | {"stopped_early", "interpolated"} | {"eps_p99"}
TOP_KEYS = {"kernel", "layers", "re", "nu", "p", "alpha", "k", "eps_tol", "u_err_tol", "runs", "feasible_ranges",
            "cheapest", "criteria", "window_periods", "width_columns", "t_settle", "runs_used",
            "tune_wall_time_s", "command", "versions", "scheme", "by_tolerance"} | {
            "find", "metric", "c0x", "lattice_floor", "criteria_run", "time_to_answer_s", "runs_made", "runs_reused",
            "steps_simulated", "complete"} | {"recommendation"}  # issue 17: the answer as solve states it


def test_json_contract_has_exactly_the_issue_keys(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.02", "--eps", "0.01", "--re", "100",
                     "--out", str(tmp_path), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""  # off a terminal: no progress bar, nothing on stderr
    doc = json.loads(out)
    assert set(doc) == TOP_KEYS
    assert doc["kernel"] == "monaghan" and doc["scheme"] == "summation" and doc["layers"] == 16
    assert doc["re"] == 100.0 and doc["eps_tol"] == 0.02 and doc["u_err_tol"] is None
    assert doc["runs_used"] == len(doc["runs"]) > 12
    for r in doc["runs"]:
        assert set(r) == RUN_KEYS and r["dt_limit"] in ("cfl", "viscous")
    assert set(doc["cheapest"]) == {"c0", "c0_over_U", "steps", "eps_max", "u_err_l2"}
    assert set(doc["criteria"]) == {"paper", "rule_10U", "morris1997"}
    for c in doc["criteria"].values():
        assert set(c) == {"c0_over_U", "feasible", "steps_vs_cheapest", "measured"}
    assert all(len(r) == 2 and r[0] <= r[1] for r in doc["feasible_ranges"])
    assert set(doc["versions"]) == {"c0tool", "pysph", "numpy", "python"}
    assert doc["command"].startswith("c0tool tune --kernel monaghan --eps 0.02 --eps 0.01")
    assert [v["eps_tol"] for v in doc["by_tolerance"]] == [0.02, 0.01]
    first = doc["by_tolerance"][0]
    assert first["feasible_ranges"] == doc["feasible_ranges"] and first["cheapest"] == doc["cheapest"]
    assert first["feasible"] == [r["feasible"] for r in doc["runs"]]
    for v in doc["by_tolerance"]:
        assert set(v) == {"eps_tol", "feasible", "feasible_ranges", "cheapest", "same_cost_c0_over_U",
                          "closest", "criteria", "below_lattice_floor"}
    # the results file holds the same summary, every run with its key, the command and all parameters
    saved = json.loads((tmp_path / "monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.json").read_text())
    assert saved["format"] == "c0tool-tune/1" and saved["summary"] == doc
    assert saved["case"]["eps_tols"] == [0.02, 0.01] and saved["command"] == doc["command"]
    assert len(saved["runs"]) == len(doc["runs"]) and all("key" in r for r in saved["runs"])
    assert (tmp_path / "monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.png").stat().st_size > 10_000


def test_a_rerun_resumes_from_the_results_file_without_running_anything(tmp_path):
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0)
    first = tune(case, engine=FakeEngine(table=BAND), out_dir=tmp_path)

    def refuse(params, **kw):
        raise AssertionError(f"ran {params.c0} again")

    again = tune(case, engine=refuse, out_dir=tmp_path)
    assert again.runs_new == 0 and comparable(again.to_json()) == comparable(first.to_json())


def _tune_cmd(out: Path) -> list[str]:
    return [sys.executable, "-m", "c0tool", "tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100",
            "--out", str(out), "--json"]


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_killed_mid_scan_and_rerun_gives_the_same_result(tmp_path):
    # a SIGKILLed tune cannot remove its temporary build folder: keep it under tmp_path
    env = {**os.environ, ENGINE_ENV: "fake", "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp_path)}
    results = tmp_path / "killed" / "monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.json"
    proc = subprocess.Popen(_tune_cmd(tmp_path / "killed"), env={**env, "C0TOOL_FAKE_DELAY": "0.25"},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    done = 0
    while time.monotonic() < deadline and done < 5:
        time.sleep(0.05)
        if results.exists():
            done = len(json.loads(results.read_text())["runs"])  # atomic: never half a file
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert done >= 5, done
    before = json.loads(results.read_text())
    assert "summary" not in before  # it was killed before the end
    resumed = subprocess.run(_tune_cmd(tmp_path / "killed"), env=env, capture_output=True, text=True, check=True)
    fresh = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0), engine=FakeEngine(delay=0.0))
    assert comparable(json.loads(resumed.stdout)) == comparable(fresh.to_json())
    after = {r["key"]: r for r in json.loads(results.read_text())["runs"]}
    for r in before["runs"]:  # the runs done before the kill were kept, not run again (delay 0.25 s)
        assert after[r["key"]]["wall_time_s"] == pytest.approx(0.25)
    assert sum(r["wall_time_s"] == 0.0 for r in after.values()) == len(after) - len(before["runs"])


def test_two_jobs_give_the_same_result_as_one():
    case = TuneCase("monaghan", eps_tols=(0.02, 0.01), re=100.0)
    one = tune(case, engine=FakeEngine(table=BAND))
    two = tune(case, engine=FakeEngine(table=BAND), jobs=2)
    assert comparable(two.to_json()) == comparable(one.to_json())


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_dask_local_cluster_gives_the_same_result():
    distributed = pytest.importorskip("distributed")
    case = TuneCase("monaghan", eps_tols=(0.02, 0.01), re=100.0)
    local = tune(case, engine=FakeEngine(table=BAND))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = tune(case, engine=FakeEngine(table=BAND), scheduler=cluster.scheduler_address)
    assert comparable(remote.to_json()) == comparable(local.to_json())


def test_warm_start_runs_the_refinement_from_neighbouring_states_and_resumes_them(tmp_path):
    case = TuneCase("monaghan", eps_tols=(0.02, 0.01), re=100.0, find="map")
    cold = tune(case, engine=FakeEngine(table=BAND))
    warm = tune(case, engine=FakeEngine(table=BAND), warm_start=True, out_dir=tmp_path)
    assert warm.headline.ranges == cold.headline.ranges  # the fake does not depend on its start
    starts = [r.details.get("start") for r in warm.runs]
    assert sum(s is None for s in starts) >= case.points  # the scan starts on the lattice
    assert sum(s is not None for s in starts) > 0  # the refinement from neighbouring states
    by_c0 = {r.c0: r for r in warm.runs}
    for r, st in zip(warm.runs, starts):
        if st is None:
            continue
        assert st["from_c0"] in by_c0 and st["from_c0"] != r.c0
        assert r.steps < [c for c in cold.runs if c.c0 == r.c0][0].steps  # settling from a settled state
    saved = json.loads((tmp_path / f"{case.name()}.json").read_text())
    warm_keys = [rec["key"] for rec in saved["runs"] if "+" in rec["key"]]
    assert len(warm_keys) == sum(s is not None for s in starts)
    assert len(list((tmp_path / f"{case.name()}.states").glob("*.npz"))) == len(saved["runs"])

    def refuse(params, **kw):
        raise AssertionError(f"ran {params.c0} again")

    again = tune(case, engine=refuse, warm_start=True, out_dir=tmp_path)
    assert again.runs_new == 0 and comparable(again.to_json()) == comparable(warm.to_json())
    two = tune(case, engine=FakeEngine(table=BAND), warm_start=True, jobs=2)
    assert comparable(two.to_json()) == comparable(warm.to_json())


# ---------------------------------------------------------------------------- the command line
@pytest.mark.parametrize("argv, option", [
    (["--kernel", "monaghan", "--eps", "5"], "--eps"),
    (["--kernel", "monaghan"], "--eps"),
    (["--kernel", "nope", "--eps", "0.01"], "--kernel"),
    (["--eps", "0.01"], "--kernel"),
    (["--kernel", "monaghan", "--eps", "0.01", "--re", "10", "--nu", "1"], "--nu"),
    (["--kernel", "monaghan", "--eps", "0.01", "--scheme", "isph"], "--scheme"),
    (["--kernel", "monaghan", "--eps", "0.01", "--layers", "1"], "--layers"),
    (["--kernel", "monaghan", "--eps", "0.01", "--jobs", "0"], "--jobs"),
    (["--kernel", "monaghan", "--eps", "0.01", "--points", "2"], "--points"),
    (["--kernel", "monaghan", "--eps", "0.01", "--u-err", "-1"], "--u-err"),
    (["--kernel", "monaghan", "--eps", "0.01", "--mass", "heavy"], "--mass"),
    (["--kernel", "monaghan", "--eps", "0.01", "--reference", "x"], "--reference"),
    (["--kernel", "monaghan", "--eps", "0.01", "--c0-min", "5", "--c0-max", "1"], "--c0-min"),
])
def test_bad_input_is_one_line_naming_the_option_exit_2_before_pysph(argv, option, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv(ENGINE_ENV, raising=False)
    monkeypatch.setattr(tune_module, "pysph_available", lambda: pytest.fail("checked PySPH before the options"))
    code = cli.main(["tune", *argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and option in err, err
    assert not (tmp_path / "out").exists()


def test_without_pysph_tune_exits_2_with_the_install_line(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv(ENGINE_ENV, raising=False)
    monkeypatch.setattr(tune_module, "pysph_available", lambda: False)
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "pip install '.[verify]'" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_the_table_names_every_run_and_the_verdicts(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert "cheapest c0 =" in out and "10 U rule: c0 = 10 U, feasible" in out and "paper (34)" in out
    assert "made now, 0 from the results file" in out and "answer (cheapest) after" in out
    assert out.rstrip().endswith(".png")


# ---------------------------------------------------------------------------- the real engine
@pytest.mark.slow
def test_a_real_pysph_tune_at_small_N(tmp_path):
    if not tune_module.pysph_available():
        pytest.skip("PySPH is not installed")
    case = TuneCase("monaghan", eps_tols=(0.02,), N=6, re=10.0, points=4)
    res = tune(case, out_dir=tmp_path)
    doc = res.to_json()
    assert all(r["stable"] for r in doc["runs"])
    assert not brackets(res.runs, case)
    assert doc["criteria"]["rule_10U"]["feasible"]  # 0.2-0.3 % at 10 U in every verify run so far
    assert doc["cheapest"] is not None and doc["cheapest"]["c0_over_U"] <= 10.0


# ---------------------------------------------------------------------------- the figure
def test_the_figure_marks_everything_and_its_legend_covers_no_data(tmp_path):
    from c0tool.report import plots

    fake = FakeEngine(table=BAND, unstable_below=0.01)
    doc = tune(TuneCase("monaghan", eps_tols=(0.01, 0.005), re=100.0, u_err_tol=0.2), engine=fake).to_json()
    fig = plots.tune_figure(doc)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    for want in ("tolerance 0.01", "tolerance 0.005", "velocity tolerance 0.2", "cheapest feasible",
                 "paper (34)", "10 U rule", "Morris 1997", "unstable or truncated", "cost: steps per unit time"):
        assert any(want in t for t in labels), (want, labels)
    legend_box = fig.legends[0].get_window_extent(renderer)
    for a in fig.axes:  # the legend sits wholly below every axes (and its tick labels)
        assert legend_box.y1 <= a.get_tightbbox(renderer).y0 + 1
    assert ax.get_xscale() == "log" and fig.axes[1].get_yscale() == "log"
    path = plots.save(fig, tmp_path / "tune.png")
    assert path.stat().st_size > 10_000


def test_quiet_prints_only_the_cheapest_c0(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    code = cli.main(["-q", "tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    doc = json.loads(next(tmp_path.glob("*.json")).read_text())["summary"]
    assert out == f"{doc['cheapest']['c0']:.6g}\n"


def test_a_resumed_tune_costs_the_sum_of_its_sessions(tmp_path, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    case = TuneCase(kernel="monaghan", eps_tols=(0.01,), re=100.0)
    first = tune(case, out_dir=tmp_path)
    again = tune(case, out_dir=tmp_path)  # nothing new to run
    doc = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert [s["new_runs"] for s in doc["sessions"]] == [first.runs_new, 0] and again.runs_new == 0
    assert again.tune_wall_time_s == pytest.approx(sum(s["wall_time_s"] for s in doc["sessions"]))
    assert again.tune_wall_time_s >= first.tune_wall_time_s
    assert doc["runs_wall_time_s"] == pytest.approx(sum(r["wall_time_s"] for r in doc["runs"]))


def test_the_json_states_the_answer_as_solve_does(tmp_path):
    """recommendation {c0_over_U, source, mach, eps_max, u_err_l2, steps_vs_10U} (issue 17):
    the cheapest feasible run, and its cost against 10 U the inverse of 10 U's against it."""
    from c0tool.engine.fake import FakeEngine

    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0), engine=FakeEngine(), out_dir=tmp_path)
    doc = res.to_json()
    rec, best, ten = doc["recommendation"], doc["cheapest"], doc["criteria"]["rule_10U"]
    assert set(rec) == {"c0_over_U", "source", "mach", "eps_max", "u_err_l2", "steps_vs_10U"}
    assert rec["c0_over_U"] == best["c0_over_U"] and rec["mach"] == pytest.approx(1 / best["c0_over_U"])
    assert rec["source"].startswith("this scene, measured") and rec["eps_max"] == best["eps_max"]
    assert rec["steps_vs_10U"] == pytest.approx(1 / ten["steps_vs_cheapest"], rel=1e-9)


def test_metric_picks_the_compaction_the_tolerance_bounds(tmp_path, capsys, monkeypatch):
    """--metric mean bounds the mean |rho/rho0 - 1| (the fake engine's is half its max): a
    smaller c0 meets it; its runs are not stopped on the running max; the table agrees."""
    from c0tool.engine.spec import RunResult
    from c0tool.study.calibration import load_studies
    from c0tool.study.table import engine_table

    monkeypatch.setenv(ENGINE_ENV, "fake")
    best = {}
    for metric in ("max", "mean"):
        out = tmp_path / metric
        code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100", "--metric", metric,
                         "--out", str(out), "--json"])
        doc = json.loads(capsys.readouterr().out)
        assert code == 0 and doc["metric"] == metric
        saved = json.loads(next(out.glob("*.json")).read_text())
        assert saved["case"]["metric"] == metric
        runs = sorted((RunResult.from_dict(r) for r in saved["runs"]), key=lambda r: r.c0)
        best[metric] = doc["cheapest"]["c0"]
        chosen = next(r for r in runs if r.c0 == best[metric])
        assert chosen.compaction(metric=metric) <= 0.01
        assert not any(r.passes(0.01, metric=metric) for r in runs if r.c0 < best[metric])  # acoustic: cost grows with c0
        if metric == "mean":
            assert chosen.compaction(metric="max") > 0.01  # its max is above the tolerance: the metric decided
            assert all((r.stopped_early or {}).get("reason") != "eps" for r in runs)
            assert "--metric mean" in doc["command"]
    assert best["mean"] < best["max"]
    rows = engine_table(load_studies(tmp_path / "mean"), (0.01,), (None,), "mean")
    assert rows[0].metric == "mean" and rows[0].cells[0].cheapest_c0_over_U == pytest.approx(best["mean"])


def test_metric_other_than_max_is_against_rho0(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--metric", "p99", "--reference", "rest",
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "--metric p99" in err and "--reference rest" in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_a_criterion_that_is_a_point_of_the_scan_is_read_the_same_whoever_ran_it_first(tmp_path):
    """With --criteria all and several workers, a criterion's c0 that is also a point of the scan
    was run either by the search (stopped early) or in full by a spare worker first, and the
    search read it two ways (bisecting beside a stopped run, interpolating beside a full one):
    wendland-c2, N = 8, nu = 0.5 located its 2 % crossing at 0.0605 or 0.0625 U. Here the criteria
    are run in full before the search starts (a results file holding them), as a spare worker may:
    the answer and the runs are those of a tune that ran them itself."""
    from c0tool.engine.tune import ResultsFile, criteria_c0

    case = TuneCase("wendland-c2", N=8, nu=0.5, eps_tols=(0.01, 0.02), find="smallest", criteria="all")
    engine = FakeEngine()
    alone = tune(case, engine=engine)
    store = ResultsFile(tmp_path / f"{case.name()}.json", case, "test")
    first = sorted({c for d in (criteria_c0(case, e) for e in case.eps_tols) for c in d.values() if c})
    for c0 in first:
        params = case.params(c0)  # no early stop: as the criterion runs
        store.add(params.key(), engine(params))
    store.write()
    ahead = tune(case, engine=engine, out_dir=tmp_path)
    assert [(v.eps_tol, v.ranges, v.cheapest.c0) for v in ahead.verdicts] == \
        [(v.eps_tol, v.ranges, v.cheapest.c0) for v in alone.verdicts]
    assert sorted(r.c0 for r in ahead.runs) == pytest.approx(sorted(r.c0 for r in alone.runs))
    # and the search's run at such a point is the full run the criterion needs
    at = [r for r in alone.runs if any(math.isclose(r.c0, c, rel_tol=1e-12) for c in first)]
    assert at and all(r.stopped_early is None and r.params.stop_eps is None for r in at)
