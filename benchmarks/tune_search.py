"""What the new search costs against today's scan, on the committed study (issue 18).

For every committed scene in reports/tune (format c0tool-tune/1, with a summary) and
every goal, it replays the search on the replay engine (c0tool.engine.replay: the
committed runs, interpolated in log c0 where a c0 was not run) and prints

* the runs the answer rests on and the runs made, the steps simulated;
* the modelled wall time with 2 workers: each run takes the committed run's own wall
  time (its compile removed: the new search compiles once, before the workers start,
  modelled as the scene's shortest committed compile); for today's scan the rounds of
  the old search, its first run alone (it compiled), then FIFO on 2 workers with a
  barrier after each round;
* the modelled time to the answer;
* whether each tolerance's answer agrees with the committed one (see
  :func:`c0tool.engine.replay.agrees`).

Today's scan is also given as measured (the wall time of the results file's first
session, the one that ran it; later sessions regenerated the file) and as its runs and
steps.
The second table is the issue's target commands (one tolerance, 1 %).

    PYTHONPATH=. python benchmarks/tune_search.py [--jobs 2]

Nothing here is a new measurement of SPH; every number comes from the committed runs.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from c0tool.engine.replay import ReplayEngine, agrees  # noqa: E402
from c0tool.engine.runner import SimulatedRunner  # noqa: E402
from c0tool.engine.tune import (TuneCase, brackets, criteria_c0, lattice_floor, scan_points,  # noqa: E402
                                tune)
from c0tool.engine.search import distinct  # noqa: E402
from c0tool.engine.spec import RunResult  # noqa: E402

FOLDER = ROOT / "reports" / "tune"
FIELDS = ("kernel", "scheme", "N", "re", "nu", "alpha", "k", "jitter", "seed", "mass", "reference", "points",
          "rel_tol", "c0_min", "c0_max", "window_periods", "ncols", "t_settle", "max_steps", "u_err_tol")
GOALS = (("cheapest", "10U"), ("smallest", "10U"), ("map", "all"))


def old_rounds(case: TuneCase, engine) -> list[list]:
    """Today's search, round by round: the grid and every criterion's c0, then the
    geometric mean of every bracket, until each is within rel_tol (its runs, by round)."""
    crit = {e: criteria_c0(case, e) for e in case.eps_tols}
    c0s = distinct(list(scan_points(case, crit)) + [c for v in crit.values() for c in v.values() if c])
    used, rounds = {}, []
    while c0s and len(rounds) < 40:
        runs = [engine(case.params(c)) for c in c0s if c not in used]
        used.update((r.c0, r) for r in runs)
        rounds.append(runs)
        c0s = distinct(math.sqrt(a * b) for a, b in brackets(list(used.values()), case))
    return rounds


def old_wall(rounds: list[list], jobs: int, compile_s: float) -> float:
    """The old scheduling: the first run alone (it compiles), then each round FIFO on
    ``jobs`` workers, and no round starts before the last one ended."""
    t = compile_s
    for i, runs in enumerate(rounds):
        runs = list(runs)
        if i == 0 and runs:
            t += runs.pop(0).wall_time_s
        free = [t] * jobs
        for r in runs:
            start = heapq.heappop(free)
            heapq.heappush(free, start + r.wall_time_s)
        t = max(free) if runs else t
    return t


def committed(path: Path):
    doc = json.loads(path.read_text())
    runs = sorted((RunResult.from_dict(r) for r in doc["runs"] if "+" not in r["key"]), key=lambda r: r.c0)
    return doc, {k: doc["case"][k] for k in FIELDS}, runs


def row(name, goal, res, runs, doc, eps_tols, jobs) -> str:
    ok = [agrees(res.case, runs, v) for v in res.verdicts]
    cheap = ", ".join("-" if v.cheapest is None else f"{v.cheapest.c0:.4g}" for v in res.verdicts)
    return (f"{name:44s} {goal:9s} {len(res.runs):4d} {res.runs_new:4d} {res.steps_simulated:9d} "
            f"{res.time_to_answer_s:7.0f} {res.tune_wall_time_s:7.0f}  {cheap:28s} {'yes' if all(ok) else 'NO'}")


def scene(path: Path, engine, jobs: int, eps_tols=None) -> list[str]:
    doc, fields, runs = committed(path)
    fields["eps_tols"] = tuple(eps_tols or doc["case"]["eps_tols"])
    base = TuneCase(**fields)
    name = path.stem.replace("_summation", "").replace("_k1", "")[:44]
    floor = lattice_floor(base)
    # the compile: the shortest committed run that compiled (a longer one also waited, e.g. on
    # another scene's build in the same folder: wendland-c2 with the lattice mass, 110 s)
    compile_s = min((r.compile_time_s for r in runs if math.isfinite(r.compile_time_s) and r.compile_time_s > 1),
                    default=0.0)
    today = TuneCase(**fields, find="map", criteria="all")
    rounds = old_rounds(today, engine)
    n_old = sum(len(r) for r in rounds)
    steps_old = sum(r.steps for rr in rounds for r in rr)
    # today's scan as measured: the file's first session (later ones regenerated it), if timed
    first = (doc.get("sessions") or [{}])[0].get("wall_time_s") if eps_tols is None else None
    measured = "" if eps_tols is not None else (
        f"measured {first:.0f} s" if isinstance(first, (int, float)) else "first session not timed")
    out = [f"{name:44s} {'today':9s} {n_old:4d} {n_old:4d} {steps_old:9d} {'':>7s} "
           f"{old_wall(rounds, jobs, compile_s):7.0f}  {measured}"]
    if floor is not None and all(e <= floor for e in base.eps_tols):
        return out + [f"{name:44s} {'all':9s}    0    0         0       0       0  infeasible by the lattice "
                      f"alone ({100 * floor:.3g} %): refused before any run; committed: nothing feasible"]
    for goal, crit in GOALS:
        case = TuneCase(**fields, find=goal, criteria=crit)
        res = tune(case, engine=engine, runner=SimulatedRunner(engine, jobs=jobs, compile_s=compile_s))
        out.append(row(name, goal, res, runs, doc, eps_tols, jobs))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    engine = ReplayEngine(FOLDER)
    head = (f"{'scene':44s} {'goal':9s} {'used':>4s} {'made':>4s} {'steps':>9s} {'answer':>7s} {'wall':>7s}  "
            f"{'cheapest c0/U per tolerance':28s} agrees")
    files = [p for p in sorted(FOLDER.glob("*.json")) if "summary" in json.loads(p.read_text())]
    print(f"The committed study replayed, its own tolerances, --jobs {args.jobs}; times in modelled seconds")
    print(head)
    for p in files:
        print("\n".join(scene(p, engine, args.jobs)))
    print(f"\nThe issue's target commands (--eps 0.01 alone), replayed, --jobs {args.jobs}")
    print(head)
    for stem in ("morris_summation_N16_re10_a0.1_k1_j0_mrho0", "monaghan_summation_N10_re100_a0.1_k1_j0_mrho0",
                 "monaghan_summation_N10_re100_a0.02_k1_j0_mrho0"):
        print("\n".join(scene(FOLDER / f"{stem}.json", engine, args.jobs, eps_tols=(0.01,))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
