"""Runs above the committed scans of a disordered start: monaghan, N 16, Re 10, 1 % of d, seeds 1
to 3, at 25 and 35.4 U (the scans stopped at 17.7 U, where every seed just met 1 %).

Each run has the parameters of its seed's own committed run at the top of the scan, with c0
replaced and no early stop; its key is the run tune would make there. Needs PySPH (the
``[verify]`` extra); resumable (a run already written is kept); about 20 min on 2 cores.

    python benchmarks/disordered_top.py            # writes reports/verify/disordered_top/
"""

import json
from pathlib import Path

from c0tool.engine.pysph_run import run
from c0tool.engine.spec import RunParams

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "verify" / "disordered_top"
SEEDS = (1, 2, 3)
C0S = (25.0, 35.36)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for c0 in C0S:
        for s in SEEDS:
            f = OUT / f"s{s}_c0_{c0:g}.json"
            if f.exists():
                continue
            doc = json.loads((ROOT / "reports" / "tune" /
                              f"monaghan_summation_N16_re10_a0.1_k1_j0.01s{s}_mrho0.json").read_text())
            top = max(doc["runs"], key=lambda r: r["params"]["c0"])
            p = RunParams.from_dict(top["params"]).replace(c0=c0, stop_eps=None, stop_u_err=None)
            res = run(p)
            f.write_text(json.dumps({
                "seed": s, "c0": c0, "key": p.key(), "params": p.to_dict(), "stable": res.stable,
                "eps_max": res.eps_max, "eps_p99": res.eps_p99, "u_err_l2": res.u_err_l2,
                "wall_time_s": res.wall_time_s, "steps": res.steps,
                "top_run": {"c0": top["params"]["c0"], "eps_max": top["eps_max"]}}, indent=1))
            print(f"seed {s}, c0 = {c0:g} U: max eps {100 * res.eps_max:.3g} %, velocity error "
                  f"{100 * res.u_err_l2:.3g} %, {res.wall_time_s:.0f} s", flush=True)


if __name__ == "__main__":
    main()
