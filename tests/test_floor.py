"""The lattice's own compaction bounds the paper's lattice, not the engine: its particles relax
from the lattice, and committed runs compressed less than it. So tune searches a tolerance
below it like any other, and solve answers from what the engine measured, with a warning
quoting the committed runs (c0tool/study/floor.py). Read from the committed results files."""

from __future__ import annotations

import json

import pytest

from c0tool.engine.tune import TuneCase, lattice_floor
from c0tool.study.calibration import TUNE_DIR
from c0tool.study.floor import below_floor


def _runs(name: str) -> list[dict]:
    return json.loads((TUNE_DIR / name).read_text())["runs"]


def _complete(r: dict) -> bool:
    return r["stable"] and not r["truncated"] and not r.get("stopped_early")


def test_committed_runs_compressed_less_than_their_lattice():
    """monaghan at h/d = 1.3, N = 10, Re = 100: the lattice alone compresses 0.588 %, a run 0.293 %."""
    name = "monaghan_summation_N10_re100_a0.1_k1.3_j0_mrho0.json"
    floor = lattice_floor(TuneCase(kernel="monaghan", N=10, re=100.0, k=1.3))
    least = min(r["eps_max"] for r in _runs(name) if _complete(r))
    assert least < 0.6 * floor
    got = below_floor("monaghan", 1.3, "rho0")
    # this test's own reading is one scene; the module's is the least over every scene, so no larger
    assert got["least"]["ratio"] <= least / floor + 1e-12 and got["below"] >= 1
    assert got["same"]["scenes"] >= 2 and got["same"]["eps_max"] <= least


def test_the_least_over_a_kernel_counts_a_stopped_run_at_its_running_max():
    """wendland-c2 with the mass of (11) at k = 1: most runs were stopped early on the running max
    (a lower bound on their own), and none went far below its lattice's 2.955 %."""
    got = below_floor("wendland-c2", 1.0, "rho0")["same"]
    eps = [r["eps_max"] for f in TUNE_DIR.glob("wendland-c2_summation_*_a0.1_k1_j0_mrho0.json")
           for r in _runs(f.name) if r["stable"] and not r["truncated"]]
    floor = lattice_floor(TuneCase(kernel="wendland-c2", N=16, re=10.0))
    assert got["scenes"] >= 2 and got["eps_max"] == pytest.approx(min(eps)) and got["floor"] == pytest.approx(floor)
    assert got["ratio"] == pytest.approx(min(eps) / floor)


def test_tune_searches_a_tolerance_below_the_lattice_floor(tmp_path, capsys, monkeypatch):
    """It used to refuse every such tolerance before any run, naming --mass lattice."""
    from c0tool import cli
    from c0tool.engine.tune import ENGINE_ENV

    monkeypatch.setenv(ENGINE_ENV, "fake")
    code = cli.main(["tune", "--kernel", "wendland-c2", "--eps", "0.01", "--re", "10", "--layers", "10",
                     "--out", str(tmp_path), "--json"])
    doc = json.loads(capsys.readouterr().out)
    (v,) = doc["by_tolerance"]
    assert code == 0 and doc["lattice_floor"] > 0.01 and v["below_lattice_floor"] is True
    assert doc["runs_used"] > 0


def test_solve_answers_the_measured_c0_below_the_lattice_floor(run_cli):
    """monaghan N 16, Re 10 at h/d = 1.3: the lattice alone compresses 0.588 %, and the engine met
    0.5 % at 14.1 U. solve used to say no c0 can meet it and print that run beneath."""
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.005", "--layers", "16", "--re", "10",
                             "--k", "1.3", "--json")[1])
    rec = sol["recommendation"]
    assert sol["eps_kinematic"] > 0.005 and rec["basis"] == "measured" and rec["eps_max"] <= 0.005
    met = [r["params"]["c0"] for r in _runs("monaghan_summation_N16_re10_a0.1_k1.3_j0_mrho0.json")
           if _complete(r) and r["eps_max"] <= 0.005]
    assert rec["c0_over_U"] == pytest.approx(min(met))
    (w,) = [w for w in rec["warnings"] if "at or below the lattice's own compaction" in w]
    least = below_floor("monaghan", 1.3, "rho0")["least"]
    assert f"the least {least['ratio']:.3g} times it" in w


def test_solve_gives_the_engine_verdict_where_the_lattice_compresses_more(run_cli):
    """wendland-c2 N 16, Re 10 at 1 %: the committed scan met it nowhere; the answer says so, and
    the warning names the lattice mass, with which the engine measured it."""
    sol = json.loads(run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--json")[1])
    rec = sol["recommendation"]
    assert rec["basis"] == "measured" and rec["c0"] is None and sol["eps_kinematic"] > 0.01
    (w,) = [w for w in rec["warnings"] if "at or below the lattice's own compaction" in w]
    assert "--mass lattice" in w and "wendland-c2_summation_N16_re10_a0.1_k1_j0_mlattice.json" in w


def test_a_tolerance_above_the_committed_ones_with_no_answer_gives_the_tune_command(run_cli):
    """wendland-c2 N 16, Re 10 at eps0 = 2.96 %: the scan's runs were stopped early past 2 %, the
    largest committed tolerance, so none was judged at 2.96 %; the answer says so and gives the
    command (it used to say only 'no c0 met 0.02: loosen the tolerance')."""
    rec = json.loads(run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.0296", "--layers", "16", "--re", "10",
                             "--json")[1])["recommendation"]
    stopped = [r for r in _runs("wendland-c2_summation_N16_re10_a0.1_k1_j0_mrho0.json") if r.get("stopped_early")]
    assert rec["c0"] is None and rec["eps_tol"] == 0.02 and stopped
    assert "stopped early once past 0.02" in rec["reason"] and "--eps 0.0296" in rec["tune_command"]


def test_a_tolerance_no_committed_run_relaxed_to_says_so(run_cli):
    """wendland-c4 at N 16, Re 10, 1 %: the engine runs no wendland-c4, the rule's 10 U is given, and
    its lattice alone compresses 3.05 %. The study's best relaxation below a lattice, applied here,
    still misses 1 %: the warning says so (and does not where it would not, at 2 %)."""
    from c0tool.study.floor import floor_words

    got = below_floor("wendland-c4", 1.0, "rho0")["least"]
    floor = lattice_floor(TuneCase(kernel="wendland-c4", N=16, re=10.0))
    assert got["ratio"] * floor > 0.01 and got["ratio"] * floor < 0.03  # the premise
    rec = json.loads(run_cli("solve", "--kernel", "wendland-c4", "--eps", "0.01", "--layers", "16", "--re", "10",
                             "--json")[1])["recommendation"]
    (w,) = [w for w in rec["warnings"] if "at or below the lattice's own compaction" in w]
    assert f"which here would leave {100 * got['ratio'] * floor:.3g} %, above eps0" in w
    assert "which here would leave" not in floor_words(0.03, floor, "wendland-c4", 1.0, "the mass of (11)", "rho0")
