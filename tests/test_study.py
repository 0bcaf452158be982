"""c0tool study: a plan of scenes tuned in turn, resumable, the same on every runner
(the fake engine; it measures nothing)."""

from __future__ import annotations

import json

import pytest

from c0tool import cli
from c0tool.core.errors import InputError
from c0tool.engine.spec import RunResult
from c0tool.engine.tune import ENGINE_ENV
from c0tool.study.plan import PLAN_FORMAT, committed_plan_path, load_plan

#: the criteria are the committed study's, all: the paper's c0 of the wendland-c2 scene is a point
#: of its scan, which a spare worker once ran in full before the search asked for it, moving the
#: 2 % crossing within rel_tol with the order runs finished; a criterion's point is now run in full
#: whoever asks first (test_tune.py), and this test holds the jobs to the same answers
PLAN = f'''format = "{PLAN_FORMAT}"
eps = [0.01, 0.02]
u_err = [0.05]
find = "smallest"
criteria = "all"
[[scene]]
kernel = "monaghan"
layers = 10
re = 100
[[scene]]
kernel = "morris"
layers = 10
re = 100
[[scene]]
kernel = "monaghan"
layers = 8
re = 10
alpha = 0.05
[[scene]]
kernel = "wendland-c2"
layers = 8
nu = 0.5
'''


@pytest.fixture
def plan_file(tmp_path):
    path = tmp_path / "plan.toml"
    path.write_text(PLAN)
    return path


def _study(args, capsys):
    code = cli.main(["study", *args, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def _runs(folder) -> dict:
    """Every results file's runs, keyed by file and run key, as measured (times left out)."""
    out = {}
    for path in sorted(folder.glob("*.json")):
        doc = json.loads(path.read_text())
        for r in doc["runs"]:
            out[(path.name, r["key"])] = (r["params"]["c0"], r["eps_max"], r["u_err_l2"], r["steps"])
    return out


def _answers(folder) -> dict:
    """Every results file's answer per tolerance: the smallest and the cheapest feasible c0."""
    out = {}
    for path in sorted(folder.glob("*.json")):
        for t in json.loads(path.read_text())["summary"]["by_tolerance"]:
            ranges, cheapest = t["feasible_ranges"], t["cheapest"]
            out[(path.name, t["eps_tol"])] = (ranges[0][0] if ranges else None, cheapest and cheapest["c0"])
    return out


def _verdicts(folder, eps=(0.01, 0.02), u_err=0.05) -> dict:
    """Every results file's runs, keyed by file and run key: c0 and pass/fail per tolerance."""
    out = {}
    for path in sorted(folder.glob("*.json")):
        for r in json.loads(path.read_text())["runs"]:
            run = RunResult.from_dict(r)
            out[(path.name, r["key"])] = (run.c0, tuple(run.passes(e, u_err) for e in eps))
    return out


def test_the_committed_plan_reads_and_holds_every_planned_scene():
    plan = load_plan(committed_plan_path())
    assert plan.eps == (0.005, 0.01, 0.02) and plan.u_err == (0.01, 0.02, 0.05)
    kinds = {(s["kernel"], s["layers"], s["re"]) for s in plan.scenes if set(s) == {"kernel", "layers", "re"}}
    grid = {(K, N, re) for K in ("monaghan", "morris", "wendland-c2") for N in (10, 16, 24) for re in (1, 10, 100)}
    assert grid <= kinds  # the 27 ideal scenes of the grid
    seeds = [s for s in plan.scenes if s.get("jitter")]
    assert sorted((s["kernel"], s["jitter"]) for s in seeds).count(("monaghan", 0.005)) == 3
    assert {s["seed"] for s in seeds if s["kernel"] == "morris"} == {1, 2, 3}
    assert {s["kernel"] for s in plan.scenes if s.get("scheme") == "wcsph"} == {"monaghan", "morris", "wendland-c2"}
    assert {s["kernel"] for s in plan.scenes if s.get("alpha") == 0.02} == {"monaghan", "morris", "wendland-c2"}
    assert {s["kernel"] for s in plan.scenes if s.get("k") == 1.3} == {"monaghan", "wendland-c2"}
    assert [s["layers"] for s in plan.scenes][-9:] == [24] * 9  # N = 24 last


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_a_study_runs_every_scene_and_a_rerun_runs_nothing(plan_file, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    out = tmp_path / "study"
    first = _study([str(plan_file), "--out", str(out)], capsys)
    assert first["scenes_done"] == 4 and first["runs_new"] > 0
    # wendland-c2 with the mass of (11): the lattice alone compresses 2.96 %, above both
    # tolerances; tune used to refuse it, and now runs it (the engine's particles relax from the lattice)
    assert all(s["status"] == "done" and s["runs_new"] > 0 for s in first["scenes"])
    assert len(list(out.glob("*.json"))) == 4
    assert sorted(p.stem for p in out.glob("*.png")) == sorted(p.stem for p in out.glob("*.json"))  # each figure
    again = _study([str(plan_file), "--out", str(out)], capsys)
    assert again["runs_new"] == 0 and again["scenes_done"] == 4


@pytest.mark.slow  # two worker processes per scene: about 2 s
def test_two_processes_give_the_same_runs_as_one(plan_file, tmp_path, capsys, monkeypatch):
    # Two workers may run a c0 ahead of need (no early stop then) and so record more
    # runs, or more steps of a failing one; what must agree is the answer of every
    # scene and each shared run's verdict at every tolerance of the plan.
    monkeypatch.setenv(ENGINE_ENV, "fake")
    _study([str(plan_file), "--out", str(tmp_path / "one")], capsys)
    _study([str(plan_file), "--out", str(tmp_path / "two"), "--jobs", "2"], capsys)
    assert _answers(tmp_path / "one") == _answers(tmp_path / "two")
    v1, v2 = _verdicts(tmp_path / "one"), _verdicts(tmp_path / "two")
    assert set(v1) <= set(v2)
    assert {k: v2[k] for k in v1} == v1


@pytest.mark.slow  # a local Dask cluster: about 2 s; CI runs it with the dask extra
def test_a_dask_cluster_gives_the_same_runs(plan_file, tmp_path, capsys, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv(ENGINE_ENV, "fake")
    _study([str(plan_file), "--out", str(tmp_path / "one"), "--scenes", "1-2"], capsys)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        _study([str(plan_file), "--out", str(tmp_path / "dask"), "--scenes", "1-2", "--scheduler", c.scheduler_address],
               capsys)
    # as with two processes: the same answers, and the same verdicts of the runs both made
    assert _answers(tmp_path / "one") == _answers(tmp_path / "dask")
    v1, v2 = _verdicts(tmp_path / "one"), _verdicts(tmp_path / "dask")
    assert set(v1) <= set(v2) and {k: v2[k] for k in v1} == v1


@pytest.mark.parametrize("text, message", [
    ('format = "x"', "not a c0tool plan"),
    (f'format = "{PLAN_FORMAT}"\neps = [0.01]', r"no \[\[scene\]\]"),
    (f'format = "{PLAN_FORMAT}"\neps = [2]\n[[scene]]\nkernel = "monaghan"\nlayers = 8\nre = 10', "eps must be"),
    (f'format = "{PLAN_FORMAT}"\neps = [0.01]\n[[scene]]\nkernel = "monaghan"\nlayers = 8', "one of re and nu"),
    (f'format = "{PLAN_FORMAT}"\neps = [0.01]\n[[scene]]\nkernel = "monaghan"\nlayers = 8\nre = 1\nfoo = 1',
     "unknown keys foo"),
    ("not toml [", "not a valid plan file"),
])
def test_a_bad_plan_is_one_line_naming_the_file(tmp_path, text, message):
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        load_plan(path)


def test_bad_options_exit_2_before_any_run(plan_file, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENGINE_ENV, "fake")
    for args in (["--scenes", "9"], ["--scenes", "x"], ["--out", ""], ["--jobs", "2", "--scheduler", "tcp://x:1"]):
        assert cli.main(["study", str(plan_file), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("c0tool: error: ") and err.count("\n") == 1, err
    assert cli.main(["study", str(tmp_path / "none.toml")]) == 2
    assert "cannot read the plan" in capsys.readouterr().err
    assert not (tmp_path / "reports").exists()


@pytest.mark.slow  # 1.7-3.7 s: the default suite stays under a minute; CI runs it with -m slow
def test_sigterm_stops_the_study_with_143_and_a_rerun_resumes(plan_file, tmp_path):
    """A slow fake engine, SIGTERM mid-study: exit 143, one line with the resume command;
    the rerun keeps every finished run and makes no run twice."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "study"
    env = dict(os.environ, C0TOOL_TUNE_ENGINE="fake", C0TOOL_FAKE_DELAY="0.05")
    cmd = [sys.executable, "-m", "c0tool", "study", str(plan_file), "--out", str(out)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 30
    while time.time() < deadline and not list(out.glob("*.json")):
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert err.count("\n") == 1 and "resume with: c0tool study" in err
    kept = _runs(out)
    done = subprocess.run(cmd + ["--json"], env=dict(env, C0TOOL_FAKE_DELAY="0"), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    after = _runs(out)
    assert set(kept) <= set(after) and doc["runs_new"] == len(after) - len(kept)


@pytest.mark.slow  # every committed scene's search replayed from its file: about 4 s
def test_the_committed_study_resumes_without_a_run(tmp_path):
    """`c0tool study` on the committed plan replays each finished scene's search from its file: with
    this code no finished scene asks the engine for a run (a change of the search that did would
    rerun part of the study: holding the criteria back until the search was done would have)."""
    import shutil
    from pathlib import Path

    from c0tool.engine.runner import SimulatedRunner
    from c0tool.engine.tune import TuneCase, tune

    class Asked(Exception):
        pass

    def engine(params, *a, **k):
        raise Asked(params.c0)

    engine.prepare = None
    committed = Path(committed_plan_path()).parent
    for f in committed.glob("*.json"):
        shutil.copy(f, tmp_path / f.name)
    plan = load_plan(committed_plan_path())
    replayed = 0
    for i in range(len(plan.scenes)):
        case = TuneCase(**plan.case_arguments(i))
        path = tmp_path / f"{case.name()}.json"
        before = json.loads(path.read_text()) if path.exists() else {}
        if "summary" not in before:
            continue  # not run yet, or unfinished (its resume makes runs)
        jobs = max((int(s.get("jobs") or 1) for s in before["sessions"]), default=1)
        try:
            tune(case, engine=engine, out_dir=tmp_path, runner=SimulatedRunner(engine, jobs=jobs))
        except Asked as exc:
            pytest.fail(f"{case.name()}: the resume asks for a run at {exc.args[0]:.6g} U")
        replayed += 1
    assert replayed >= 59
