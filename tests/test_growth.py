"""The compaction at a recommended c0 that had not settled in its window (c0tool.study.growth)."""

from __future__ import annotations

import json

import pytest

from c0tool.study.calibration import TUNE_DIR, load_studies
from c0tool.study.growth import growth

NAME = "morris_summation_N24_re10_a0.1_k1_j0_mrho0.json"


def _scan():
    return next(s for s in load_studies() if s.source.endswith(NAME))


def test_a_rise_that_one_more_period_carries_past_the_tolerance_is_found_from_the_files():
    """Independently of the module: the committed runs' per-period maxima, the rule carried one
    period further, and the runs whose last period jumped more than threefold."""
    scan = _scan()
    doc = json.loads((TUNE_DIR / NAME).read_text(encoding="utf-8"))
    full = [r for r in doc["runs"] if r["stopped_early"] is None and r["stable"]]
    for eps in (0.005, 0.01, 0.02):
        cheapest = next(v for v in doc["summary"]["by_tolerance"] if v["eps_tol"] == eps)["cheapest"]["c0_over_U"]
        run = next(r for r in full if r["params"]["c0"] == pytest.approx(cheapest, rel=1e-12))
        p = run["eps_max_by_period"]
        nxt = p[-1] + (p[-1] - p[-2])
        got = growth(cheapest, eps, [scan])
        if nxt <= eps and p[-1] <= 3 * max(p[:-1]):
            assert got is None
            continue
        assert got["jumped"] == (p[-1] > 3 * max(p[:-1]))
        assert got["peaks"] == pytest.approx(p) and got["next"] == pytest.approx(nxt)
        jumps = [r for r in full if r["eps_max_by_period"][-1] > 3 * max(r["eps_max_by_period"][:-1])]
        assert got["jumps"]["count"] == len(jumps) > 0
        assert got["jumps"]["c0_over_U"] == pytest.approx([min(r["params"]["c0"] for r in jumps),
                                                           max(r["params"]["c0"] for r in jumps)])
    # a tolerance the rise does not reach within a period: no warning
    assert growth(scan.summary["by_tolerance"][-1]["cheapest"]["c0_over_U"], 0.5, [scan]) is None


def test_solve_warns_where_the_window_had_not_settled(run_cli):
    args = ["solve", "--kernel", "morris", "--eps", "0.01", "--layers", "24", "--re", "10"]
    rec = json.loads(run_cli(*args, "--json")[1])["recommendation"]
    # (6.83 U: the 0.0109 U run at the bottom of the scan met 1 % alone, its next above failing, and
    # is not the answer; at 6.83 U the last period jumped)
    assert rec["growth"] is not None and (rec["growth"]["next"] > 0.01 or rec["growth"]["jumped"])
    text = " ".join(run_cli(*args, env={"COLUMNS": "1000"})[1].split())
    peaks = ", ".join(f"{100 * p:.3g} %" for p in rec["growth"]["peaks"])
    assert f"had not settled in the window it met eps0 over: its max per period was {peaks}" in text
    # a scene whose compaction settled at its answer gets no such warning
    rec = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.005", "--layers", "16", "--re", "10",
                             "--json")[1])["recommendation"]
    assert rec["growth"] is None
