"""The lattice's own compaction is no strict floor: the engine's particles relax from the
lattice. tune and solve refuse a tolerance only at or below FLOOR_SHARE times it, a share no
committed run went under (checked here against every committed results file)."""

from __future__ import annotations

import json

import pytest

from c0tool.engine.spec import FLOOR_SHARE, lattice_bounds, out_of_reach
from c0tool.study.calibration import TUNE_DIR


def _lattice_start_runs():
    """(file name, the summary's lattice floor, the complete runs' max compaction) per committed
    scene whose floor bounds its runs (summation density, lattice start, max metric)."""
    for f in sorted(TUNE_DIR.glob("*.json")):
        doc = json.loads(f.read_text())
        s, case = doc.get("summary"), doc.get("case") or {}
        if not s or s.get("lattice_floor") is None:
            continue
        assert lattice_bounds(case.get("scheme", "summation"), case.get("jitter", 0.0), case.get("metric", "max"))
        eps = [r["eps_max"] for r in doc["runs"] if r["stable"] and not r["truncated"] and not r.get("stopped_early")]
        yield f.name, s["lattice_floor"], eps


def test_no_committed_run_compressed_less_than_the_share_of_its_lattice_floor():
    seen = list(_lattice_start_runs())
    assert len(seen) >= 20
    for name, floor, eps in seen:
        assert all(e > FLOOR_SHARE * floor for e in eps), name
    # ... while some went below the floor itself, which is why it is a share and not the floor
    below = [name for name, floor, eps in seen if eps and min(eps) < floor]
    assert "monaghan_summation_N16_re10_a0.1_k1.3_j0_mrho0.json" in below


def test_out_of_reach_is_the_share():
    assert out_of_reach(0.8 * 0.01, 0.01) and not out_of_reach(0.81 * 0.01, 0.01)
    assert not out_of_reach(0.001, None) and not out_of_reach(0.001, float("nan"))


def test_solve_answers_the_measured_c0_below_the_lattice_floor(run_cli):
    """monaghan N 16, Re 10 at h/d = 1.3: the lattice alone compresses 0.588 %, and the engine met
    0.5 % at 14.1 U. solve used to say no c0 can meet it and print that run beneath."""
    sol = json.loads(run_cli("solve", "--kernel", "monaghan", "--eps", "0.005", "--layers", "16", "--re", "10",
                             "--k", "1.3", "--json")[1])
    rec = sol["recommendation"]
    assert sol["eps_kinematic"] > 0.005 and rec["basis"] == "measured" and rec["eps_max"] <= 0.005
    doc = json.loads((TUNE_DIR / "monaghan_summation_N16_re10_a0.1_k1.3_j0_mrho0.json").read_text())
    met = [r["params"]["c0"] for r in doc["runs"] if r["stable"] and not r.get("stopped_early") and r["eps_max"] <= 0.005]
    assert rec["c0_over_U"] == pytest.approx(min(met))
    assert any("at or below the lattice's own compaction" in w for w in rec["warnings"])


def test_solve_still_refuses_below_the_share(run_cli):
    sol = json.loads(run_cli("solve", "--kernel", "wendland-c2", "--eps", "0.02", "--layers", "16", "--re", "10",
                             "--json")[1])
    rec = sol["recommendation"]
    assert rec["basis"] == "none" and rec["c0"] is None and sol["eps_kinematic"] * FLOOR_SHARE >= 0.02
    assert f"{FLOOR_SHARE:g} times that" in rec["reason"]
