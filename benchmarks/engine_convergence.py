"""Convergence of the engine's measurement: window length, scheme, width, jittered start.

Runs, one PySPH process, one run after the other (N = 16, k = 1, alpha = 0.1):

* window: monaghan, Re = 10, c0 = 0.0816 U over 10 periods, for the summation scheme
  (as is, with dt / 2, and without the EOS cut-off) and for wcsph; eps_max_by_period
  gives the max over the first 1, 3 and 10 periods;
* width: monaghan, Re = 100, c0 = 4.39 U, one period, 5, 10 and 20 columns;
* jitter: monaghan, Re = 10, c0 = 0.0816 U, 3 periods, 10 columns, jitter 0, 0.02, 0.03 d;
* jitter-c0: the same at c0 = 1 U and 10 U, jitter 0 and 0.02 d;
* restart: monaghan, Re = 10, c0 = 0.1 U over one period, from the lattice and (7) with the
  full settling time, and restarted from the settled state of the c0 = 0.0816 U run with
  the acoustic settling only (what a study over c0 can save); restart-high: the same at
  c0 = 10 U from the settled state of c0 = 5 U.

Usage: PYTHONPATH=. python benchmarks/engine_convergence.py OUT.json [GROUP ...]
(GROUP: window, width, jitter, jitter-c0, restart, restart-high; default all). Each finished run is written to OUT.json
at once (atomically), and a rerun skips the runs already there. docs/engine-convergence.md
quotes the numbers.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from c0tool.engine.pysph_run import physics, run, shared_build
from c0tool.engine.spec import RunParams
from c0tool.core.fileio import atomic_write_text

BASE = RunParams(kernel="monaghan", c0=0.0816, N=16, re=10.0, alpha=0.1, k=1.0)

GROUPS = {
    "window": [
        ("summation", BASE.replace(window_periods=10.0)),
        ("summation dt/2", BASE.replace(window_periods=10.0, dt_scale=0.5)),
        ("summation no cut-off", BASE.replace(window_periods=10.0, cutoff=False)),
        ("wcsph", BASE.replace(window_periods=10.0, scheme="wcsph")),
    ],
    "width": [(f"{n} columns", BASE.replace(c0=4.39, re=100.0, ncols=n)) for n in (5, 10, 20)],
    "restart": [("fresh c0 0.1", BASE.replace(c0=0.1)), ("from 0.0816", BASE.replace(c0=0.0816)),
                ("restart c0 0.1", BASE.replace(c0=0.1))],
    "restart-high": [("fresh c0 10", BASE.replace(c0=10.0)), ("from c0 5", BASE.replace(c0=5.0)),
                     ("restart c0 10", BASE.replace(c0=10.0)),
                     ("restart c0 10 full settling", BASE.replace(c0=10.0, t_settle=physics(BASE.replace(c0=10.0)).t_settle))],
    "jitter-c0": [(f"c0 {c:g} jitter {j:g}", BASE.replace(c0=c, window_periods=3.0, ncols=10, jitter=j, seed=1))
                  for c in (1.0, 10.0) for j in (0.0, 0.02)],
    "jitter": [(f"jitter {j:g}", BASE.replace(window_periods=3.0, ncols=10, jitter=j, seed=1))
               for j in (0.0, 0.02, 0.03)],
}


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    groups = argv[1:] or list(GROUPS)
    done = json.loads(out.read_text()) if out.exists() else {}
    state = None
    with shared_build(str(Path(tempfile.gettempdir()) / "c0tool-engine-convergence")) as bd:
        for g in groups:
            for label, prm in GROUPS[g]:
                key = f"{g}: {label}"
                if key in done:
                    continue
                if label.startswith("from"):  # the state the restart starts from
                    res, state = run(prm, build_dir=bd, return_state=True)
                elif label.startswith("restart"):
                    if state is None:
                        raise SystemExit(f"{key}: run its group from the start (the state comes from its 'from' run)")
                    res = run(prm, build_dir=bd, initial_state=state)
                else:
                    res = run(prm, build_dir=bd)
                rec = res.to_dict()
                rec["details"] = {k: rec["details"][k] for k in ("t_eps_max", "density_check",
                                                                 "wall_max_displacement", "ncols")}
                done[key] = rec
                atomic_write_text(out, json.dumps(done, indent=1) + "\n")
                byp = res.eps_max_by_period
                cum = [max(byp[: i + 1]) for i in range(len(byp))]
                print(f"{key}: eps_max {res.eps_max:.5f} rest {res.eps_max_rest:.5f} "
                      f"cum-by-period {[round(c, 5) for c in cum]} u_err {res.u_err_l2:.4f} "
                      f"Q {res.flow_rate_ratio:.4f} steps {res.steps} dt {res.dt:.4g} {res.dt_limit} "
                      f"t_max {res.details['t_eps_max']:.1f} window {res.t_settle:.1f}..{res.t_end:.1f} "
                      f"stable {res.stable} {res.wall_time_s:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
