"""The model between scenes: fitted in the scenes' dimensionless variables, its error
measured by leaving one scene out, and a refusal wherever it was not fitted."""

from __future__ import annotations

import math

import pytest

from c0tool.core.channel import viscosity
from c0tool.study.calibration import load_studies
from c0tool.study.model import Point, applies, cheapest, fit, leave_one_out, out_of_sample, points, regime


def _synthetic(f=0.02, beta=1.2, g=0.5, morris_g=None):
    """Points that lie exactly on the model's formula, from several N, Re_h and eps (with
    ``morris_g``, two more acoustic scenes of morris, whose acoustic constant is its own)."""
    out = []
    scenes = [("monaghan", 10, 1.15, g), ("monaghan", 16, 0.72, g), ("monaghan", 24, 0.48, g),
              ("monaghan", 10, 11.5, g), ("monaghan", 16, 7.2, g)]
    if morris_g is not None:
        scenes += [("morris", 10, 11.5, morris_g), ("morris", 24, 4.8, morris_g)]
    for i, (kernel, N, Re_h, gk) in enumerate(scenes):
        for eps in (0.005, 0.01, 0.02):
            kin = 0.002
            sliding = f * (2 / N) * (eps - kin) ** -beta
            c0 = max(sliding, gk / math.sqrt(eps - kin)) if Re_h > 2 else sliding
            out.append(Point(f"scene{i}", kernel, N, Re_h, eps, kin, c0))
    return out


def test_the_fit_recovers_the_constants_of_points_on_the_formula():
    m = fit(_synthetic())
    assert m.f == pytest.approx(0.02, rel=1e-6) and m.beta == pytest.approx(1.2, rel=1e-6)
    assert m.g_of("monaghan") == pytest.approx(0.5, rel=1e-6)
    loo = leave_one_out(_synthetic())
    assert loo["c0_up_worst_factor"] == pytest.approx(1.0, abs=1e-6)
    assert loo["by_regime"]["acoustic"]["scenes"] == 2 and loo["by_regime"]["acoustic"]["worst_factor"] < 1 + 1e-6


def test_each_kernel_has_its_own_acoustic_constant():
    """One g for every kernel put morris's acoustic scenes below their measured c0_up and
    monaghan's above: each kernel's constant is fitted on its own acoustic scenes, and a kernel
    with none gets no acoustic prediction (the model refuses it there)."""
    pts = _synthetic(morris_g=0.8)
    m = fit(pts)
    assert m.g_of("monaghan") == pytest.approx(0.5, rel=1e-6) and m.g_of("morris") == pytest.approx(0.8, rel=1e-6)
    assert m.predict(16, 7.2, 0.01, 0.002, "morris") == pytest.approx(0.8 / math.sqrt(0.008), rel=1e-6)
    assert leave_one_out(pts)["by_regime"]["acoustic"]["worst_factor"] < 1 + 1e-6
    assert m.g_of("wendland-c2") is None and m.predict(16, 7.2, 0.01, 0.002, "wendland-c2") is None
    # the plateau's sliding term is shared: a kernel's plateau scenes predict without an acoustic one
    assert m.predict(16, 0.72, 0.01, 0.002, "wendland-c2") == pytest.approx(0.02 * (2 / 16) * 0.008 ** -1.2, rel=1e-6)
    # left out, a morris scene is predicted from the other morris scene alone
    rows = [r for r in leave_one_out(pts)["points"] if r["source"] == "scene5"]
    assert len(rows) == 3 and max(r["factor"] for r in rows) < 1 + 1e-6


def test_a_regime_with_one_scene_has_no_stated_error():
    pts = [p for p in _synthetic() if p.source != "scene4"]  # one acoustic scene left
    assert leave_one_out(pts)["by_regime"]["acoustic"]["worst_factor"] is None


def test_the_cheapest_follows_the_time_step_rule():
    assert regime(1.15) == "plateau" and regime(11.5) == "acoustic"
    assert cheapest(0.1, 1.0) == pytest.approx(1.0)        # c0x = 2/Re_h - 1 = 1: nothing below costs less
    assert cheapest(3.0, 1.0) == 3.0 and cheapest(0.1, 11.5) == 0.1


def test_on_the_committed_study_only_ideal_default_scenes_are_points():
    studies = load_studies()
    pts = points(studies)
    assert pts and all("_a0.1_k1_j0_mrho0" in p.source and "summation" in p.source for p in pts)
    assert all(p.eps > p.eps_kin for p in pts)
    loo = leave_one_out(pts)
    plateau = loo["by_regime"]["plateau"]
    assert plateau["scenes"] >= 2 and plateau["worst_factor"] >= plateau["median_factor"] >= 1.0


@pytest.mark.parametrize("change, reason", [
    (dict(scheme="wcsph"), "ideal set-up"), (dict(jitter=0.02), "ideal set-up"), (dict(alpha=0.02), "alpha"),
    (dict(k=1.3), "k = 1"), (dict(kernel="wendland-c2"), "no committed scene"), (dict(N=40), "outside the fitted N"),
    (dict(Re_h=500.0), "outside the fitted"), (dict(eps=0.001), "not above the lattice"),
    (dict(eps=0.003), "outside the fitted tolerances"),
])
def test_the_model_refuses_what_it_was_not_fitted_on(change, reason):
    m = fit(_synthetic())
    scene = dict(kernel="monaghan", N=12, Re_h=1.0, alpha=0.1, k=1.0, scheme="summation", jitter=0.0, mass="rho0",
                 eps=0.01, eps_kin=0.002)
    assert applies(m, **scene) is None
    assert reason in applies(m, **{**scene, **change})


def test_solve_answers_between_scenes_with_the_model_and_says_so(run_cli):
    """Inside the fitted domain and regime solve gives the model's c0 with its measured LOO
    error; a committed scene gets its own verdict; another regime gets neither."""
    import json

    def ask(*args):
        doc = json.loads(run_cli("solve", "--kernel", "morris", "--eps", "0.01", *args, "--json")[1])
        return doc["recommendation"], doc["engine"]

    pts = points(load_studies())
    worst = leave_one_out(pts)["by_regime"]["plateau"]["worst_factor"]
    rec, eng = ask("--layers", "14", "--re", "10")  # no committed scene at N = 14 (nor in the plan)
    assert rec["basis"] == "model" and eng["source"] == "model" and rec["eps_max"] is None
    assert rec["model_error"] == pytest.approx(worst) and eng["model_error"] == pytest.approx(worst)
    assert "predicted, not measured" in rec["source"] and rec["tune_command"].startswith("c0tool tune")
    rec, eng = ask("--layers", "16", "--re", "10")
    assert rec["basis"] == "measured" and eng["source"] == "committed" and eng["scene_distance"] == 0.0
    rec, eng = ask("--layers", "16", "--re", "100")  # acoustic, at an N no acoustic scene has: no model
    fitted = fit(pts)
    acoustic_N = {p.N for p in pts if regime(p.Re_h) == "acoustic"}
    if 16 not in acoustic_N:
        # the rule (a nearest committed case's c0 at most quoted beside it); never the model
        assert rec["basis"] == "rule" and eng["source"] == "none" and rec["model_error"] is None
        assert "acoustic regime's fitted N" in applies(fitted, kernel="morris", N=16, Re_h=7.22, alpha=0.1, k=1.0,
                                                       scheme="summation", jitter=0.0, mass="rho0", eps=0.01,
                                                       eps_kin=0.0001)


def test_the_reports_model_paragraph_is_the_fit_and_the_frozen_check():
    """The committed report states the model's leave-one-scene-out error and the out-of-sample
    tally as the committed files give them, and the tally adds up."""
    import json
    import statistics
    from pathlib import Path

    from c0tool.study.model import model_summary, out_of_sample

    root = Path(__file__).resolve().parents[1]
    tune = root / "reports" / "tune"
    text = " ".join((root / "reports" / "report.md").read_text(encoding="utf-8").split())
    m = model_summary(tune)
    checks = out_of_sample(json.loads((root / "reports" / "model_check.json").read_text()), load_studies(tune))
    pl, ac = m["by_regime"]["plateau"], m["by_regime"]["acoustic"]
    assert f"fitted on the {m['scenes']} committed ideal scenes" in text
    assert (f"within x{pl['worst_factor']:.3g} (median x{pl['median_factor']:.3g}) on the viscous plateau "
            f"({pl['scenes']} scenes)") in text
    if ac["worst_factor"]:
        assert f"within x{ac['worst_factor']:.3g} (median x{ac['median_factor']:.3g}) in the acoustic regime" in text
    within = sum(c["within_stated_error"] is True for c in checks)
    outside = sum(c["within_stated_error"] is False for c in checks)
    refused = sum(not c["applies"] for c in checks)
    pending = sum(c["applies"] and c["measured"] is None for c in checks)
    assert within + outside + refused + pending == len(checks) > 0
    # the c0 to use (the cheapest that c0_up times the stated error implies) against the measured
    # scene, and how many 'within' are c0x against c0x (recomputed here from the frozen rounds)
    from c0tool.core.timestep import crossover_over_U
    from c0tool.study.model import cheapest

    met = [c for c in checks if c["applies"] and c["measured"] is not None]
    used = [cheapest(c["c0_up"] * c["model_error"], c0_re_h(c)) >= c["compared"] * (1 - 1e-9) for c in met]
    assert (f"met the measured scene's tolerance in {sum(used)} of {len(met)}") in text
    flat = [c for c in met if c["within_stated_error"] and (x := crossover_over_U(c0_re_h(c))) is not None
            and math.isclose(cheapest(c["c0_over_U"], c0_re_h(c)), x, rel_tol=1e-9)
            and math.isclose(c["compared"], x, rel_tol=1e-9)]
    assert f"once measured ({len(flat)} of them on the plateau with both the prediction and the measurement at c0x" in text
    assert (f"of {len(checks)} predictions (scene and tolerance) frozen in `reports/model_check.json`") in text
    ups = [c["c0_up_factor"] for c in checks if c["applies"] and c["c0_up_factor"]]
    assert (f"was off the measured one by x{statistics.median(ups):.3g} (median; worst x{max(ups):.3g}) over the "
            f"{len(ups)} predictions where both exist") in text
    assert (f"c0_up itself, the lower end of the feasible range that reaches the top of the scan, it predicted within "
            f"x{m['c0_up_worst_factor']:.3g} (median x{m['c0_up_median_factor']:.3g})") in text
    assert f"{within} were within the stated error once measured (" in text
    assert ("lies below c0x; compared as the leave-one-out compares: with the "
            "cheapest c0 the measured c0_up implies, so that on the plateau a c0 below c0x counts as c0x, which costs the "
            f"same step, and a band below c0_up, which the model cannot see, is not what it is judged on), {outside} "
            "outside it") in text
    assert f"{refused} refused (outside the fit)" in text
    # every prediction a measured scene contradicted is named, with both numbers and the stated error
    for c in checks:
        if c["within_stated_error"] is False:
            assert c["factor"] > c["model_error"]
            assert (f"{c['kernel']}, N = {c['N']}, Re = {c['re']:g}, round {c['round']}: predicted") in text
            assert (f"{c['c0_over_U']:.3g} U at {100 * c['eps']:.3g} %, measured {c['compared']:.3g} U "
                    f"(x{c['factor']:.3g})") in text
    # a refusal names why; a prediction inside the fit states its error
    assert all(c["reason"] for c in checks if not c["applies"])
    assert all(c["model_error"] >= 1 for c in checks if c["applies"])


def test_out_of_sample_compares_as_the_leave_one_out_does():
    """A frozen prediction is judged on the cheapest c0 through the time-step rule, both sides:
    at monaghan N = 16, Re = 1 the search's answer (14.1 U, a tie on the plateau) lies below
    c0x = 26.7 U and costs the same step, so it counts as c0x; away from c0x the factor counts."""
    from c0tool.core.channel import viscosity

    studies = load_studies()
    Re_h = 1.0 / viscosity(1.0, 16)
    c0x = 2.0 / Re_h - 1.0
    base = dict(kernel="monaghan", N=16, re=1.0, eps=0.01, applies=True, model_error=1.2)
    preds = [dict(base, c0_over_U=c0x), dict(base, c0_over_U=1.19 * c0x), dict(base, c0_over_U=1.21 * c0x),
             dict(base, c0_over_U=0.5 * c0x)]
    got = out_of_sample({"rounds": {"1": {"predictions": preds}}}, studies)
    measured = got[0]["measured"]
    assert measured is not None and measured < 25.0 < c0x  # the premise: the answer lies below c0x
    assert all(g["compared"] == pytest.approx(c0x) == cheapest(measured, Re_h) for g in got)
    assert [g["within_stated_error"] for g in got] == [True, True, False, True]


def test_a_band_below_c0_up_is_not_what_a_prediction_is_judged_on():
    """morris N = 24, Re = 10 met 1 % at 0.0109 U (a band the model cannot see), failed from
    c0x = 3.16 U to 6.37 U, and met it again from 6.83 U. Judged on the table's cheapest, the
    prediction c0x would pass on cost alone (0.0109 U costs c0x's step) though 3.16 U failed;
    it is judged on the cheapest the measured c0_up implies, as the leave-one-out judges."""
    from c0tool.core.channel import viscosity
    from c0tool.study.model import points

    studies = load_studies()
    Re_h = 1.0 / viscosity(10.0, 24)
    c0x = 2.0 / Re_h - 1.0
    (up,) = [p.c0_up for p in points(studies) if p.kernel == "morris" and p.N == 24
             and math.isclose(p.Re_h, Re_h, rel_tol=1e-9) and p.eps == 0.01]
    scene = next(s for s in studies if s.source.endswith("morris_summation_N24_re10_a0.1_k1_j0_mrho0.json"))
    at_c0x = scene.result_at(c0x)
    assert up > c0x and at_c0x is not None and at_c0x.fails(0.01)  # the premise: c0x was run, and failed
    pred = dict(kernel="morris", N=24, re=10.0, eps=0.01, applies=True, model_error=1.5, c0_over_U=c0x)
    (got,) = out_of_sample({"rounds": {"1": {"predictions": [pred]}}}, studies)
    # the table's cheapest: not the band below (0.0109 U, the lowest run of the scan, met 1 % alone,
    # 0.0155 U failing above it), the cheapest run that did not, the start of the range above c0x
    assert got["measured"] == pytest.approx(up)
    assert got["compared"] == pytest.approx(up) and got["factor"] == pytest.approx(up / c0x)
    assert got["within_stated_error"] is False


def c0_re_h(c: dict) -> float:
    """Re_h of a frozen prediction's scene (U = d = 1)."""
    from c0tool.core.channel import cell_reynolds

    return cell_reynolds(viscosity(c["re"], c["N"]), c.get("k", 1.0))
