"""solve's answer for each committed scene it was not allowed to read (leave one scene out).

    python benchmarks/holdout_check.py             # print every answer and the record by basis
    python benchmarks/holdout_check.py --write     # and commit it: reports/tune/holdout.json
    python benchmarks/holdout_check.py --only NAME # the scenes whose file name holds NAME
    python benchmarks/holdout_check.py --write --jobs 2   # two scenes at once

For each finished lattice-start scene of reports/tune and each of its committed tolerances,
``c0tool solve --json`` is asked that scene's question (kernel, N, Re or nu, alpha, k,
scheme, mass, eps) with the tune folder holding every other results file. The c0 it gives is
judged against the held-out scene's own runs (c0tool.study.holdout.judge: met, failed,
between a run that met and one that failed, or above or below the scan), on the compaction
(solve is asked without --u-err, so for the compaction alone), and also against the
velocity error its warnings use by default (5 %). Where solve gives the rule beside a
nearest case's c0 (quoted as evidence), that c0 is judged too. Printed per basis (model,
rule, none): the verdicts, and the steps per unit time of the c0 given over those of the
scene's own cheapest run meeting the tolerance (the real time step: the smaller of the
acoustic and the viscous limit). ``--write`` commits the record that ``solve`` quotes.
About 12 minutes on this machine with one job (some 150 questions, each a fresh process).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from c0tool.core.fileio import atomic_write_text
from c0tool.study.holdout import HOLDOUT_FORMAT, HOLDOUT_NAME, VERDICTS, held_out_scenes, judge, study_stamp
from c0tool.study.table import scene_physics, steps_per_time

ROOT = Path(__file__).resolve().parents[1]
TUNE = ROOT / "reports" / "tune"


def own_cheapest(study, eps_tol, u_tol):
    """The c0/U of the scene's run meeting the tolerance that costs least in its time step."""
    h, nu = scene_physics(study)
    reference = study.case.get("reference", "rho0")
    good = [r for r in study.results if r.passes(eps_tol, u_tol, reference=reference)]
    return min(good, key=lambda r: (steps_per_time(r.c0, h, nu), r.c0)).c0 if good else None


def ask(folder, case, eps_tol):
    args = [sys.executable, "-m", "c0tool", "solve", "--kernel", case["kernel"], "--eps", repr(eps_tol),
            "--layers", str(case["N"]), "--alpha", repr(case["alpha"]), "--k", repr(case["k"]),
            "--scheme", case.get("scheme", "summation"), "--mass", case.get("mass", "rho0"), "--json"]
    args += ["--nu", repr(case["nu"])] if case.get("nu") is not None else ["--re", repr(case["re"])]
    env = {**os.environ, "C0TOOL_TUNE_DIR": str(folder), "C0TOOL_CACHE": "off"}
    p = subprocess.run(args, capture_output=True, text=True, env=env, cwd=ROOT)
    if p.returncode:
        raise SystemExit(f"solve failed ({p.returncode}) for {args}: {p.stderr.strip()}")
    return json.loads(p.stdout)["recommendation"]


def rows_for(study, every):
    """The rows of one held-out scene: the folder of every other results file, one question per tolerance."""
    name = Path(study.source).name
    with tempfile.TemporaryDirectory() as tmp:
        for other in every:
            if other.name != name:
                os.symlink(other, Path(tmp) / other.name)
        for v in study.summary["by_tolerance"]:
            eps_tol = v["eps_tol"]
            rec = ask(tmp, study.case, eps_tol)
            u_tol, kappa = rec.get("u_err_tol"), rec.get("c0_over_U")
            own = own_cheapest(study, eps_tol, None)
            h, nu = scene_physics(study)

            def cost_ratio(c0):  # steps per unit time of a c0 over those of the scene's own cheapest
                return None if c0 is None or own is None else steps_per_time(c0, h, nu) / steps_per_time(own, h, nu)

            near = rec.get("nearest") or {}
            borrowed = near.get("c0_over_U")  # a nearest case's c0, quoted beside the rule
            yield {"file": name, "eps_tol": eps_tol, "basis": rec.get("basis"), "c0_over_U": kappa,
                   "case_file": rec.get("file"), "distance": rec.get("scene_distance"), "own_cheapest": own,
                   "own_cheapest_both": own_cheapest(study, eps_tol, u_tol), "u_err_tol": u_tol,
                   "cost_ratio": cost_ratio(kappa),
                   "verdict": None if kappa is None else judge(study, kappa, eps_tol),
                   "verdict_both": None if kappa is None else judge(study, kappa, eps_tol, u_tol),
                   "borrowed_c0_over_U": borrowed, "borrowed_file": near.get("file"),
                   "borrowed_distance": near.get("scene_distance"),
                   "borrowed_verdict": None if borrowed is None else judge(study, borrowed, eps_tol),
                   "borrowed_cost_ratio": cost_ratio(borrowed)}


def _median(xs):
    q = sorted(x for x in xs if x is not None)
    return q[len(q) // 2] if q else None


def summarise(rows):
    by = {}
    for r in rows:
        b = by.setdefault(r["basis"], {"answers": 0, **{v: 0 for v in VERDICTS}, "none_right": 0, "none_wrong": 0,
                                       "both": {v: 0 for v in VERDICTS}, "cost_ratio": []})
        b["answers"] += 1
        if r["verdict"] is not None:
            b[r["verdict"]] += 1
            b["both"][r["verdict_both"]] += 1
        else:  # no c0 given: right where no run of the scene met the tolerance
            b["none_right" if r["own_cheapest"] is None else "none_wrong"] += 1
        if r["cost_ratio"] is not None:
            b["cost_ratio"].append(r["cost_ratio"])
    # where solve gave the rule beside a nearest case's c0: how each of the two fared on the same questions
    beside = [r for r in rows if r["basis"] == "rule" and r["borrowed_verdict"] is not None]
    if beside:
        by["rule"]["beside_borrowed"] = {
            "answers": len(beside), "farthest": max(r["borrowed_distance"] for r in beside),
            "rule_met": sum(r["verdict"] == "met" for r in beside),
            "borrowed_met": sum(r["borrowed_verdict"] == "met" for r in beside),
            "borrowed": {v: sum(r["borrowed_verdict"] == v for r in beside) for v in VERDICTS},
            "rule": {v: sum(r["verdict"] == v for r in beside) for v in VERDICTS},
            # steps per unit time over the scene's own cheapest, where it has one (median of each)
            "cost_ratio": {"rule": _median([r["cost_ratio"] for r in beside]),
                           "borrowed": _median([r["borrowed_cost_ratio"] for r in beside])}}
    for b in by.values():
        q = sorted(b.pop("cost_ratio"))
        b["cost_ratio"] = {"median": q[len(q) // 2], "min": q[0], "max": q[-1]} if q else None
    return by


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"commit the record: reports/tune/{HOLDOUT_NAME}")
    ap.add_argument("--only", help="substring of the results file names to hold out")
    ap.add_argument("--jobs", type=int, default=1, help="scenes held out at once (each question is a process)")
    a = ap.parse_args(argv)
    if a.write and a.only:
        raise SystemExit("--write records every scene: not with --only")
    every = [p for p in sorted(TUNE.glob("*.json")) if p.name != HOLDOUT_NAME]
    scenes = [s for s in held_out_scenes(TUNE) if not a.only or a.only in Path(s.source).name]
    rows = []
    # the scenes in parallel threads (each question is a subprocess), printed and kept in file order
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for got in pool.map(lambda study: list(rows_for(study, every)), scenes):
            for row in got:
                rows.append(row)
                kappa, own, cost = row["c0_over_U"], row["own_cheapest"], row["cost_ratio"]
                print(f"{row['file'][:-5]:55s} {row['eps_tol']:<6g} {row['basis']:8s} "
                      f"{'-' if kappa is None else f'{kappa:.3g}':>7s} own {'-' if own is None else f'{own:.3g}':>7s}"
                      f" cost {'-' if cost is None else f'{cost:.3g}':>6s}"
                      f"  {row['verdict'] or ('none: right' if own is None else 'none: one met')}"
                      f" / and u_err {row['u_err_tol']:g}: {row['verdict_both'] or '-'}"
                      + ("" if row["borrowed_verdict"] is None else
                         f" / nearest case's {row['borrowed_c0_over_U']:.3g}: {row['borrowed_verdict']}"), flush=True)
    by = summarise(rows)
    print("\nbasis    answers  compaction verdicts against the held-out scene's runs; with the velocity error too; "
          "steps of the c0 given / of the scene's own cheapest (median, range)")
    for basis, b in sorted(by.items()):
        counts = {v: b[v] for v in VERDICTS if b[v]}
        if b["none_right"] or b["none_wrong"]:
            counts.update(none_right=b["none_right"], none_wrong=b["none_wrong"])
        c = b["cost_ratio"]
        print(f"{basis:8s} {b['answers']:7d}  {counts}; {{{', '.join(f'{k}: {n}' for k, n in b['both'].items() if n)}}}; "
              + (f"median {c['median']:.3g}, {c['min']:.3g} to {c['max']:.3g}" if c else "-"))
        if (bb := b.get("beside_borrowed")) is not None:
            print(f"         beside a nearest case's c0 (within {bb['farthest']:.3g}), on the same {bb['answers']} "
                  f"questions: the rule's {bb['rule']}, the nearest case's {bb['borrowed']}; median cost {bb['cost_ratio']}")
    if a.write:
        doc = {"format": HOLDOUT_FORMAT, "command": "python benchmarks/holdout_check.py --write",
               "what": __doc__.split("\n\n")[1].replace("\n", " "), "study": study_stamp(TUNE),
               "by_basis": by, "rows": rows}
        atomic_write_text(TUNE / HOLDOUT_NAME, json.dumps(doc, indent=1) + "\n")
        print(f"wrote {TUNE / HOLDOUT_NAME}")


if __name__ == "__main__":
    main()
