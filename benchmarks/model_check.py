"""The model between scenes against scenes it was not fitted on (issue 19).

    python benchmarks/model_check.py --write 2   # before round 2's scenes run: freeze its predictions
    python benchmarks/model_check.py             # after: measured against predicted, with the stated error

Each round's predictions, the fit they came from and its leave-one-scene-out error are
written to reports/model_check.json before that round's scenes of reports/tune/plan.toml
run (the fit is on the scenes committed then; a later round's fit has more). This script
then reads their results files (when finished) and prints, per round, scene and
tolerance, the measured cheapest c0, the predicted one and whether the measured value lies
within the stated error factor (or the model refused).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from c0tool.core.channel import viscosity
from c0tool.study.calibration import load_studies
from c0tool.study.model import answer, model_summary, out_of_sample

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "model_check.json"
#: per round, scenes of the plan not fitted on when the round was frozen. Round 1: two
#: placed inside the model's domain; round 2: the next ideal scenes of the plan, as they
#: came (at N = 16 and Re = 1 or 100 the model was not fitted: it should refuse); round 3:
#: the next one inside the fit
CHECK = {1: [("morris", 12, 10.0), ("monaghan", 13, 10.0)],
         2: [("morris", 10, 1.0), ("monaghan", 16, 100.0), ("morris", 16, 100.0), ("monaghan", 16, 1.0),
             ("morris", 16, 1.0)],
         # round 3, after monaghan N = 16, Re = 100 widened the acoustic regime's span to N = 10..16:
         # morris there is now inside it (frozen while its scene was running, before any of it was committed)
         3: [("morris", 16, 100.0)],
         # round 4, after monaghan N = 16, Re = 1 widened the plateau's span to Re_h = 0.0722: morris
         # there is now inside it (frozen while its scene was running, before any of it was committed)
         4: [("morris", 16, 1.0)],
         # round 5, after monaghan N = 24, Re = 10 widened the plateau's span to N = 24: the N = 24 scenes
         # of the plan still to run (frozen before any of them was committed; the fit holds no k = 1.3 scene)
         5: [("morris", 24, 10.0), ("monaghan", 24, 100.0), ("morris", 24, 100.0), ("monaghan", 24, 1.0),
             ("morris", 24, 1.0)],
         # round 6, after monaghan N = 24, Re = 100 widened the acoustic regime's span to N = 24: morris
         # there is now inside it. Frozen before its scene finished; its first 14 runs (scan to 3.31 U, all
         # stopped early or blown up; the 14.1 U criterion run met 1 %) were committed for the resume, and the
         # fit reads finished scenes only. The other scenes still to run, to record that they are refused
         6: [("morris", 24, 100.0), ("wendland-c2", 24, 100.0), ("monaghan", 24, 1.0), ("morris", 24, 1.0),
             ("wendland-c2", 24, 1.0)]}
TOLS = (0.005, 0.01, 0.02)


def _rounds(doc) -> dict:
    """The frozen rounds by number (the first file held round 1 alone, unnumbered)."""
    if "rounds" not in doc:
        return {1: doc}
    return {int(k): v for k, v in doc["rounds"].items()}


def predictions(round_: int) -> dict:
    rows = []
    for kernel, N, re in CHECK[round_]:
        for eps in TOLS:
            sol = dict(kernel=kernel, layers=N, U=1.0, k=1.0, d=1.0, nu=viscosity(re, N), alpha=0.1, eps0=eps,
                       mass="rho0")
            a = answer(sol)
            rows.append({"kernel": kernel, "N": N, "re": re, "eps": eps, **a})
    return {"fitted_on": sorted({s.source for s in load_studies()}), "predictions": rows}


def check(frozen: dict) -> list[dict]:
    return out_of_sample(frozen, load_studies())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", type=int, metavar="ROUND", choices=sorted(CHECK),
                    help="freeze this round's predictions (before its scenes run; a frozen round is kept)")
    args = ap.parse_args()
    rounds = _rounds(json.loads(OUT.read_text())) if OUT.exists() else {}
    if args.write:
        if args.write in rounds:
            raise SystemExit(f"round {args.write} is frozen already in {OUT}")
        rounds[args.write] = predictions(args.write)
        OUT.write_text(json.dumps({"rounds": {str(k): rounds[k] for k in sorted(rounds)}}, indent=1) + "\n")
        print(f"wrote round {args.write} to {OUT}")
        return
    m = model_summary()
    g = ", ".join(f"{v:.3g} for {k}" for k, v in sorted(m["g"].items()))
    free = "" if m["beta_free"] is None else f" (at its bound beta >= 0; unbounded, {m['beta_free']:.3g})"
    print(f"the fit on the committed study now: {m['formula']}; f = {m['f']:.3g}, beta = {m['beta']:.3g}{free}, "
          f"g_kernel = {g}; {m['scenes']} scenes; leave-one-scene-out error of the cheapest: "
          + "; ".join(f"{name} x{r['worst_factor']:.3g} (median x{r['median_factor']:.3g}, {r['scenes']} scenes)"
                      if r["worst_factor"] else f"{name}: too few scenes ({r['scenes']})"
                      for name, r in m["by_regime"].items()))
    met = [r for n in sorted(rounds) for r in check({"rounds": {str(n): rounds[n]}}) if r["c0_to_use_met"] is not None]
    for n in sorted(rounds):
        print(f"round {n} (fitted on {len(rounds[n]['fitted_on'])} scenes):")
        for r in check({"rounds": {str(n): rounds[n]}}):
            _print(r)
    print(f"the c0 to use (the cheapest that each predicted c0_up times its stated error implies) met the measured tolerance in "
          f"{sum(r['c0_to_use_met'] for r in met)} of {len(met)}; the prediction itself in "
          f"{sum(r['prediction_met'] for r in met)}")


def _print(r: dict) -> None:
    pred = f"{r['c0_over_U']:.4g} U (error up to x{r['model_error']:.3g})" if r["applies"] else f"refused: {r['reason']}"
    meas = "not measured yet" if r["measured"] is None else f"{r['measured']:.4g} U"
    if r["measured"] is not None and r["compared"] != r["measured"]:
        meas += (f" (compared as {r['compared']:.4g} U, the cheapest its measured c0_up implies: on the plateau "
                 "nothing below c0x costs less, and a band below c0_up is not the model's)")
    up = "" if r["c0_up_factor"] is None else (f"; c0_up predicted {r['c0_up']:.4g} U, measured "
                                               f"{r['c0_up_measured']:.4g} U (x{r['c0_up_factor']:.3g})")
    use = "" if r["c0_to_use"] is None else (f"; c0 to use {r['c0_to_use']:.4g} U met: {r['c0_to_use_met']}")
    print(f"{r['kernel']} N = {r['N']} Re = {r['re']:g} eps = {r['eps']:g}: predicted {pred}; measured {meas}; "
          f"within: {r['within_stated_error']}{up}{use}")


if __name__ == "__main__":
    main()
