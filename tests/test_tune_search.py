"""c0tool tune, issue 18: the goals, the plateau, the stop rules, the accounting, signals.

Library tests run on the fake engine (:mod:`c0tool.engine.fake`), whose response is
known in closed form; the command-line tests run ``c0tool tune`` in this process or,
for signals, in a subprocess. The committed study replayed is in ``test_replay.py``.
"""

from __future__ import annotations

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
from c0tool.engine.search import plateau_end
from c0tool.engine.spec import RunParams
from c0tool.engine.tune import ENGINE_ENV, TuneCase, session_wall_time, tune

ROOT = Path(__file__).resolve().parents[1]

#: passes 1 % between about 0.06 and 0.3 U and above about 5 U, with a compressing band between
BAND = ((0.03, 0.035), (0.08, 0.005), (0.2, 0.005), (0.5, 0.2), (2.0, 0.05), (6.0, 0.005), (10.0, 0.0016))


def crossings(table, tol):
    """Where the fake's log-log interpolation of ``table`` crosses ``tol``."""
    xs, ys = np.log([c for c, _ in table]), np.log([e for _, e in table])
    out = []
    for i in range(len(xs) - 1):
        a, b = ys[i] - math.log(tol), ys[i + 1] - math.log(tol)
        if a * b < 0:
            out.append(math.exp(xs[i] + (xs[i + 1] - xs[i]) * a / (a - b)))
    return out


class Counting:
    """An engine that counts its calls (and keeps their c0) around another."""

    def __init__(self, engine):
        self.engine, self.c0s = engine, []

    def __call__(self, params, **kw):
        self.c0s.append(params.c0)
        return self.engine(params, **kw)


# ------------------------------------------------------------------------------ the plateau
def test_the_plateau_ends_where_the_two_limits_of_the_time_step_meet():
    from c0tool.core.timestep import time_step

    for N, re in ((16, 10.0), (10, 10.0), (16, 1.0)):
        nu = N * math.sqrt(3) / 2 / re
        c0x = plateau_end(1.0, nu)
        ts = time_step(c0x, 1.0, 1.0, nu)
        assert ts.dt_cfl == pytest.approx(ts.dt_visc, rel=1e-12)
        assert time_step(0.5 * c0x, 1.0, 1.0, nu).dt == pytest.approx(ts.dt, rel=1e-12)  # same cost below
    assert plateau_end(1.0, 16 * math.sqrt(3) / 2 / 10) == pytest.approx(1.7713, abs=1e-4)
    assert plateau_end(1.0, 10 * math.sqrt(3) / 2 / 10) == pytest.approx(0.7321, abs=1e-4)
    assert plateau_end(1.0, 10 * math.sqrt(3) / 2 / 100) is None  # Re = 100: the CFL limit always binds


def test_cheapest_on_a_plateau_is_c0x_from_one_search_run_when_c0x_meets_the_tolerance():
    # passes 1 % from 0.5 U on: c0x = 1.77 U (N = 16, Re = 10) meets it
    fake = Counting(FakeEngine(table=((0.01, 0.05), (0.5, 0.009), (30.0, 0.001))))
    case = TuneCase("monaghan", eps_tols=(0.01,), re=10.0)
    answers = []
    res = tune(case, engine=fake, on_answer=answers.append)
    head = res.headline
    assert head.cheapest.c0 == pytest.approx(case.c0x) and head.cheapest.dt_limit in ("viscous", "cfl")
    assert fake.c0s[0] == pytest.approx(case.c0x)  # c0x first
    assert sorted(fake.c0s) == pytest.approx(sorted([case.c0x, 10.0]))  # and the 10 U rule, nothing else
    assert len(answers) == 1 and not answers[0].complete and answers[0].headline.cheapest.c0 == head.cheapest.c0
    assert answers[0].headline.criteria["rule_10U"].run is None  # answered before the criterion ran
    assert head.criteria["rule_10U"].feasible and head.criteria["paper"].feasible is None  # not run
    doc = res.to_json()
    assert doc["find"] == "cheapest" and doc["c0x"] == pytest.approx(case.c0x) and doc["runs_made"] == 2
    assert doc["time_to_answer_s"] is not None and doc["time_to_answer_s"] <= doc["tune_wall_time_s"] + 1e-9


def test_cheapest_searches_above_c0x_only_for_the_tolerances_c0x_fails():
    # eps falls through 1 % at 2.05 U: c0x = 1.77 U (1.12 %) meets 2 % but not 1 %
    table = ((0.01, 0.05), (0.5, 0.03), (5.0, 0.005), (30.0, 0.001))
    case = TuneCase("monaghan", eps_tols=(0.02, 0.01), re=10.0)
    fake = Counting(FakeEngine(table=table))
    res = tune(case, engine=fake)
    two, one = res.verdicts
    assert two.cheapest.c0 == pytest.approx(case.c0x)
    cross = crossings(table, 0.01)[0]
    assert cross <= one.cheapest.c0 <= cross * 1.05
    assert min(fake.c0s) == pytest.approx(case.c0x)  # nothing below the plateau's top was run
    full = tune(TuneCase("monaghan", eps_tols=(0.02, 0.01), re=10.0, find="map"), engine=FakeEngine(table=table))
    assert len(res.runs) < len(full.runs) / 2
    # the map finds the same cost: on the plateau every c0 costs what c0x costs
    assert tune_module.steps_per_time(case, full.verdicts[0].cheapest) == pytest.approx(
        tune_module.steps_per_time(case, two.cheapest))


def test_without_a_plateau_cheapest_scans_up_in_cost_and_stops_at_the_first_pass():
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0, criteria="none")
    assert case.c0x is None
    fake = Counting(FakeEngine(table=BAND))
    res = tune(case, engine=fake)
    lo, hi = crossings(BAND, 0.01)[:2]
    assert lo <= res.headline.cheapest.c0 <= lo * 1.05  # the low band, found from below
    assert max(fake.c0s) < hi  # nothing above the band's first passing scan point was needed
    mapped = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0, find="map", criteria="none"),
                  engine=FakeEngine(table=BAND))
    assert mapped.headline.cheapest.c0 == pytest.approx(res.headline.cheapest.c0, rel=0.05)
    assert len(fake.c0s) < len(mapped.runs)


def test_smallest_descends_from_c0x_to_the_lower_end_of_its_feasible_range():
    table = ((0.01, 0.05), (0.05, 0.02), (0.2, 0.01), (30.0, 0.001))  # 1 % from 0.2 U on
    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=10.0, find="smallest"), engine=FakeEngine(table=table))
    v = res.headline
    assert v.cheapest.c0 == pytest.approx(TuneCase("monaghan", re=10.0).c0x)
    low = min(lo for lo, _ in v.ranges)
    assert 0.2 <= low <= 0.2 * 1.05
    cheap = tune(TuneCase("monaghan", eps_tols=(0.01,), re=10.0), engine=FakeEngine(table=table))
    assert min(lo for lo, _ in cheap.headline.ranges) == pytest.approx(cheap.headline.cheapest.c0)  # not mapped


def test_the_three_goals_agree_on_the_cheapest_cost():
    for re, table in ((100.0, BAND), (10.0, ((0.01, 0.05), (0.5, 0.03), (5.0, 0.005), (30.0, 0.001)))):
        costs = []
        for find in ("cheapest", "smallest", "map"):
            case = TuneCase("monaghan", eps_tols=(0.01,), re=re, find=find)
            res = tune(case, engine=FakeEngine(table=table))
            costs.append(tune_module.steps_per_time(case, res.headline.cheapest))
        assert costs == pytest.approx([costs[0]] * 3, rel=0.05), (re, costs)


# ------------------------------------------------------------------------------ velocity error
def test_the_velocity_error_is_a_co_equal_tolerance_and_breaks_ties_on_the_plateau():
    # u err = 0.01 + 0.026 c0 (FakeEngine): 5 % at 1.54 U, so 1.77 U = c0x fails it and nothing passes above
    case = TuneCase("monaghan", eps_tols=(0.01,), re=10.0, u_err_tol=0.05, find="map")
    res = tune(case, engine=FakeEngine(table=((0.01, 0.009), (30.0, 0.001))))
    v = res.headline
    assert all(r.u_err_l2 <= 0.05 for r, ok in zip(res.runs, v.feasible) if ok)
    assert v.cheapest.u_err_l2 <= 0.05 and v.cheapest.c0 < case.c0x
    # every passing run on the plateau costs the same: the smallest joint margin wins
    margin = lambda r: max(r.eps_max / 0.01, r.u_err_l2 / 0.05)  # noqa: E731
    tied = [r for r, ok in zip(res.runs, v.feasible) if ok and r.c0 in v.same_cost]
    assert len(tied) > 1 and margin(v.cheapest) == min(margin(r) for r in tied)


# ------------------------------------------------------------------------------ the lattice's own compaction
def test_a_tolerance_below_the_lattices_own_compaction_is_searched_and_marked():
    """The paper's lattice cannot meet such a tolerance, but the engine's particles relax from the
    lattice (tests/test_floor.py: committed runs compressed as little as half of it), so tune runs it
    like any other; it used to answer it 'infeasible by the lattice alone' without a run."""
    floor = tune_module.lattice_floor(TuneCase("wendland-c2", re=10.0))
    assert floor == pytest.approx(0.02955, abs=5e-5)  # what solve prints as eps_kinematic
    assert tune_module.lattice_floor(TuneCase("wendland-c2", re=10.0, mass="lattice")) < 0.001
    assert tune_module.lattice_floor(TuneCase("wendland-c2", re=10.0, jitter=0.02)) is None
    # a fake engine whose compaction falls below the floor at large c0: the tolerance below it is met
    fake = Counting(FakeEngine(table=((0.01, 0.05), (30.0, 0.005))))
    res = tune(TuneCase("wendland-c2", eps_tols=(0.01, 0.04), re=10.0), engine=fake)
    below, above = res.verdicts
    assert below.below_floor and not above.below_floor and fake.c0s
    assert below.cheapest is not None and below.cheapest.eps_max <= 0.01
    assert res.to_json()["by_tolerance"][0]["below_lattice_floor"] is True


def test_a_scene_too_large_for_the_memory_is_refused_before_any_run(tmp_path, capsys, monkeypatch):
    from c0tool.engine import pysph_run

    class Stub:  # the PySPH engine's memory estimate, without running anything
        memory_estimate = staticmethod(pysph_run.memory_estimate)

        def __call__(self, params, **kw):
            raise AssertionError("ran a run")

    monkeypatch.delenv(ENGINE_ENV, raising=False)
    monkeypatch.setattr(tune_module, "pysph_available", lambda: True)
    monkeypatch.setattr(tune_module, "default_engine", lambda: Stub())
    t0 = time.perf_counter()
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--layers", "100000", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--layers 100000" in err and "memory" in err and "TB" in err
    assert time.perf_counter() - t0 < 5 and not (tmp_path / "o").exists()
    assert pysph_run.memory_estimate(RunParams(kernel="monaghan", c0=1.0, N=16)) < 1e9  # a normal scene fits


# ------------------------------------------------------------------------------ early stop
def test_failing_search_runs_stop_early_and_are_reused_only_where_decided(tmp_path):
    grid = dict(c0_min=0.01, c0_max=12.0)  # the same scan for both tolerances below
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0, **grid)
    res = tune(case, engine=FakeEngine(table=BAND), out_dir=tmp_path)
    stopped = [r for r in res.runs if r.stopped_early]
    assert stopped and all(not case.passes(r, 0.01) and r.eps_max > 0.01 for r in stopped)
    for r in stopped:  # the same run in full, for comparison
        whole = FakeEngine(table=BAND)(case.params(r.c0))
        assert whole.stopped_early is None and r.stopped_early["t"] < whole.t_end and r.steps < whole.steps
    assert all(r["stopped_early"] is None or r["stopped_early"]["reason"] == "eps" for r in res.to_json()["runs"])
    # again at 1 %: every stopped run is decided (it failed 1 %), nothing is run again
    same = Counting(FakeEngine(table=BAND))
    tune(case, engine=same, out_dir=tmp_path)
    assert same.c0s == []
    # at 30 %: the bottom of the scan stopped at 3.5 % is not decided for 30 %, so it is run in full
    again = Counting(FakeEngine(table=BAND))
    loose = tune(TuneCase("monaghan", eps_tols=(0.3,), re=100.0, **grid), engine=again, out_dir=tmp_path)
    bottom = min(stopped, key=lambda r: r.c0)
    assert any(math.isclose(c, bottom.c0) for c in again.c0s)
    assert loose.headline.cheapest.c0 == pytest.approx(bottom.c0) and loose.headline.cheapest.stopped_early is None


def test_map_and_the_criteria_run_their_whole_window():
    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0, find="map", criteria="all"),
               engine=FakeEngine(table=BAND))
    assert not any(r.stopped_early for r in res.runs)


# ------------------------------------------------------------------------------ scheduling
def comparable(doc):
    """A --json document without timings, the command and what this session made or reused."""
    doc = json.loads(json.dumps(doc))
    for key in ("tune_wall_time_s", "command", "time_to_answer_s", "runs_made", "runs_reused", "steps_simulated"):
        doc.pop(key)
    for r in doc["runs"]:
        r.pop("wall_time_s")
    return doc


@pytest.mark.parametrize("find", ["cheapest", "smallest", "map"])
def test_the_runs_used_do_not_depend_on_the_jobs_nor_the_order_runs_finish(find):
    case = TuneCase("monaghan", eps_tols=(0.02, 0.01), re=100.0, find=find)
    one = tune(case, engine=FakeEngine(table=BAND))
    two = tune(case, engine=_DelayedEngine(), jobs=2)
    assert comparable(two.to_json()) == comparable(one.to_json())
    assert two.runs_new >= len(two.runs)  # runs made ahead of need are counted, not used


class _DelayedEngine:
    """Picklable for the workers: sleeps a time that depends on c0, then answers as the fake."""

    def __call__(self, params, **kw):
        time.sleep(0.002 + 0.03 * ((params.c0 * 7919) % 1.0))
        return FakeEngine(table=BAND)(params, **kw)


def test_progress_counts_runs_as_they_finish():
    calls = []
    res = tune(TuneCase("monaghan", eps_tols=(0.01,), re=100.0), engine=FakeEngine(table=BAND),
               progress=lambda done, planned, text: calls.append((done, planned)))
    dones = [d for d, _ in calls]
    assert dones == sorted(dones) and dones[-1] == len(res.runs)
    assert all(d <= p for d, p in calls)
    assert len(set(dones)) >= len(res.runs)  # one step per finished run (from 0)


def test_the_progress_bar_shows_the_runs_done():
    from c0tool.cli.tune import _GrowingSteps

    bar = _GrowingSteps(True, 1, "tune")
    bar.update(6, 14, "x")
    task = bar._bar.tasks[0]
    assert task.completed == 6 and task.total == 14


# ------------------------------------------------------------------------------ accounting
def test_the_wall_time_is_never_below_the_runs_time_over_the_jobs(tmp_path):
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0)
    res = tune(case, engine=FakeEngine(table=BAND, delay=0.02), out_dir=tmp_path, jobs=2)
    saved = json.loads((tmp_path / f"{case.name()}.json").read_text())
    assert res.tune_wall_time_s >= saved["runs_wall_time_s"] / 2 - 1e-9
    s = saved["sessions"][-1]
    assert s["jobs"] == 2 and s["runs_wall_time_s"] == pytest.approx(saved["runs_wall_time_s"])
    # the committed morris N = 10 file: a first session of 122 s whose runs took 362 s on 2 jobs;
    # its summary, rewritten by the study's resumed tune, now accounts for them
    committed = json.loads((ROOT / "reports/tune/morris_summation_N10_re10_a0.1_k1_j0_mrho0.json").read_text())
    total = session_wall_time(committed["sessions"], committed["runs_wall_time_s"])
    assert total >= committed["runs_wall_time_s"] / 2
    assert committed["summary"]["tune_wall_time_s"] >= committed["runs_wall_time_s"] / 2 - 1e-9


# ------------------------------------------------------------------------------ the command line
@pytest.mark.parametrize("out", ["", "afile/sub", "afile"])
def test_a_bad_out_is_refused_before_any_engine_work(out, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    monkeypatch.setenv(ENGINE_ENV, "fake")
    monkeypatch.setattr(tune_module, "tune", lambda *a, **k: pytest.fail("started a tune"))
    code = cli.main(["tune", "--kernel", "monaghan", "--eps", "0.01", "--out", out])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--out" in err, err


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_help_shows_the_choices_and_examples_that_run(run_cli, tmp_path, monkeypatch):
    import shlex

    from c0tool.cli.tune import tune_cmd

    code, out, err = run_cli("tune", "--help", env={"COLUMNS": "100"})
    assert code == 0, err
    for choices in ("monaghan|morris|wendland-c2", "cheapest|smallest|map", "10U|all|none",
                    "summation|wcsph", "rho0|lattice", "rho0|rest"):
        assert f"<{choices}>" in out, choices
    assert "<bool>" not in out
    examples = [ln.strip() for ln in tune_cmd.__doc__.splitlines() if ln.strip().startswith("c0tool ")]
    assert len(examples) >= 3
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(ENGINE_ENV, "fake")
    for example in examples:
        assert example in out
        assert cli.main(shlex.split(example)[1:] + ["--out", str(tmp_path / "o")]) == 0, example


# ------------------------------------------------------------------------------ signals
def _descendants(pid: int) -> list[int]:
    psutil = pytest.importorskip("psutil")
    try:
        return [p.pid for p in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _alive(pids) -> list[int]:
    psutil = pytest.importorskip("psutil")
    out = []
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                out.append(pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _tune_argv(out: Path) -> list[str]:
    return [sys.executable, "-m", "c0tool", "tune", "--kernel", "monaghan", "--eps", "0.01", "--re", "100",
            "--jobs", "2", "--out", str(out)]


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_workers_keeps_the_runs_and_the_rerun_resumes(sig, code, tmp_path):
    pytest.importorskip("psutil")  # before the tune starts: a skip must not leave it running
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, ENGINE_ENV: "fake", "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp)}
    out = tmp_path / "out"
    results = out / "monaghan_summation_N16_re100_a0.1_k1_j0_mrho0.json"
    proc = subprocess.Popen(_tune_argv(out), env={**env, "C0TOOL_FAKE_DELAY": "0.3"},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline, done, children = time.monotonic() + 60, 0, []
        while time.monotonic() < deadline and done < 3:
            time.sleep(0.05)
            children = sorted(set(children) | set(_descendants(proc.pid)))
            if results.exists():
                done = len(json.loads(results.read_text())["runs"])
        assert done >= 3 and len(children) >= 2, (done, children)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=30)
    finally:  # a failed assert above must not leave the tune running past the test
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "interrupted by" in lines[0] and "runs kept" in lines[0], stderr
    assert "resume with: c0tool tune --kernel monaghan --eps 0.01" in lines[0]
    deadline = time.monotonic() + 10
    while _alive(children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(children)  # no worker (nor multiprocessing's helper) outlives the tune
    assert not list(tmp.glob("c0tool-pysph-*"))  # the temporary build folder is gone
    killed = json.loads(results.read_text())
    assert killed["sessions"][-1]["interrupted"] == signal.Signals(sig).name
    assert killed["sessions"][-1]["wall_time_s"] > 0
    kept = {r["key"] for r in killed["runs"]}
    # the rerun (no delay: its own runs take 0 s) completes without making a kept run again
    subprocess.run(_tune_argv(out) + ["--json"], env=env, capture_output=True, text=True, check=True, timeout=120)
    after = json.loads(results.read_text())
    assert all(r["wall_time_s"] == pytest.approx(0.3) for r in after["runs"] if r["key"] in kept)
    made = after["sessions"][-1]["new_runs"]
    assert made == len(after["runs"]) - len(kept)
    assert "summary" in after and after["summary"]["cheapest"] is not None


def test_a_run_stopped_early_is_stored_with_its_unreached_periods_as_null():
    res = FakeEngine(table=BAND)(TuneCase("monaghan", re=100.0).params(0.3, stop=True))
    res = res.__class__(**{**res.__dict__, "eps_max_by_period": (0.2, math.nan, math.nan)})
    text = json.dumps(res.to_dict(), allow_nan=False)  # the results file refuses NaN
    back = type(res).from_dict(json.loads(text))
    assert back.eps_max_by_period[0] == 0.2 and all(math.isnan(x) for x in back.eps_max_by_period[1:])
    assert back.stopped_early == res.stopped_early


@pytest.mark.slow  # compiles PySPH code (about 15 s)
def test_a_compile_leaves_the_process_its_stdout_and_stderr(tmp_path):
    pytest.importorskip("pysph")
    code = ("import os, sys\n"
            "from c0tool.engine import pysph_run\n"
            "from c0tool.engine.spec import RunParams\n"
            f"pysph_run.prepare(RunParams(kernel='monaghan', c0=1.0, N=6), {str(tmp_path / 'build')!r})\n"
            "print('out after'); sys.stdout.flush(); print('err after', file=sys.stderr); sys.stderr.flush()\n"
            "os.write(2, b'fd2 after\\n')\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "out after\n" and proc.stderr == "err after\nfd2 after\n", (proc.stdout, proc.stderr)


def test_solve_prints_an_engine_verdict_only_for_the_criteria_tune_ran(run_cli, tmp_path, monkeypatch):
    import c0tool.study.calibration as calibration

    tune(TuneCase("monaghan", eps_tols=(0.01,), N=16, re=10.0), engine=FakeEngine(), out_dir=tmp_path)  # 10 U only
    monkeypatch.setattr(calibration, "TUNE_DIR", tmp_path)
    monkeypatch.setenv("C0TOOL_TUNE_DIR", str(tmp_path))
    out = " ".join(run_cli("solve", "--kernel", "monaghan", "--eps", "0.01", "--layers", "16", "--re", "10")[1].split())
    assert "10 U rule = 10 U: meets 0.01 in the engine" in out
    # Morris 1997 is 10 U here: the 10 U run is its verdict too; the paper's c0 was not run: no verdict
    assert "Morris 1997 = 10 U: meets 0.01 in the engine" in out
    label = "with the engine's Laplacian morris, as tune computes it"
    after = out[out.index(label):]
    assert after[:after.index(" U: ") + 40].split(" U: ", 1)[1].startswith("not run by that tune"), after[:120]


class _SegfaultingEngine:
    """Picklable for the workers: answers as the fake, but a run at c0 above 1 U dies as PySPH's
    neighbour search did on particles that flew apart (the worker process gets SIGSEGV)."""

    def __call__(self, params, **kw):
        if params.c0 > 1.0:
            import os
            import signal

            os.kill(os.getpid(), signal.SIGSEGV)
        return FakeEngine(table=BAND)(params, **kw)


@pytest.mark.slow  # spawns two workers and lets one segfault (1 s): CI's slow step runs it
def test_a_worker_that_dies_mid_run_is_named_with_its_signal_and_run():
    """The pipe of a dead worker reads as closed before its exit is seen: that used to surface as
    EOFError, which the command line printed as 'c0tool: aborted'. It is a dead worker, said so."""
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0)
    with pytest.raises(RuntimeError, match=r"a tune worker died \(killed by SIGSEGV\) running c0 = [0-9.]+ U"):
        tune(case, engine=_SegfaultingEngine(), jobs=2)


class _DeadOnArrivalEngine:
    """Picklable for the workers: each worker exits as it starts (in ``preload``), before it reads
    a job, so the parent's send or receive meets a closed pipe."""

    def preload(self):
        import os

        os._exit(3)

    def __call__(self, params, **kw):
        return FakeEngine(table=BAND)(params, **kw)


def test_a_worker_that_dies_idle_is_named_too_not_a_silent_exit():
    """A reviewer found the send to a dead worker raised BrokenPipeError, which c0tool's main
    treats as a closed stdout (exit 0, nothing said): a study would have stopped silently."""
    case = TuneCase("monaghan", eps_tols=(0.01,), re=100.0)
    with pytest.raises(RuntimeError, match=r"a tune worker died \(exit code 3\) running c0 = [0-9.]+ U"):
        tune(case, engine=_DeadOnArrivalEngine(), jobs=2)
