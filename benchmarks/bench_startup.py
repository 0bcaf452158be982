"""Benchmark (issue 6): start-up of `c0tool solve --kernel morris --eps 0.01 --json` as a
ratio to `python -c "import numpy"` (median of 10 subprocess runs each, interleaved, warm
cache; target <= 2), the wall time of a vectorised sweep of 10^5 (eps0, alpha, p d/U^2, N)
points (target < 0.5 s after start-up), and eps_rho over 10^4 times for Morris as a ratio
to one numpy evaluation of the kernel over as many points (target <= 20).

    python benchmarks/bench_startup.py [--runs 10] [--json]

Numbers for the log, not pass/fail. The cache is $C0TOOL_CACHE_DIR (or ~/.cache/c0tool);
the first solve run fills it and is not timed.
"""

from __future__ import annotations

import argparse
import json
import time

from c0tool.study import bench
from c0tool.core.kernels import get_kernel


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--kernel", default="morris", help="kernel of the sweep")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    st = bench.startup(runs=args.runs)
    K = get_kernel(args.kernel)
    sw = bench.sweep_throughput(K)
    # one sweep end to end in this process, sums (from the cache) and roots together
    from c0tool.core.compaction import layer_stats
    from c0tool.core.solve import sweep_kappa

    layer_stats.cache_clear()
    t0 = time.perf_counter()
    sweep_kappa(K, *bench.default_grid())
    one_sweep = time.perf_counter() - t0
    ep = bench.eps_throughput(get_kernel("morris"))
    result = {"startup": st, "sweep": dict(sw, one_sweep_wall_s=one_sweep), "eps_rho": ep}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"start-up, {st['command']} (warm cache, median of {st['runs']}):")
    print(f"  python -c 'import numpy': {st['import_numpy_s']:.3f} s   (baseline 1.0)")
    print(f"  c0tool solve --json:      {st['solve_json_s']:.3f} s   ratio {st['ratio']:.2f}, paired {st['ratio_paired_median']:.2f}  "
          f"(target <= {st['target_ratio']:g})")
    print(f"  the same with an eps0 not asked before: {st['new_question_s']:.3f} s   "
          f"paired {st['new_question_ratio_paired_median']:.2f}  (the engine's answer computed, not read back)")
    print(f"  (python -c 'import numpy, typer': {st['import_numpy_typer_s']:.3f} s, "
          f"ratio {st['import_numpy_typer_s'] / st['import_numpy_s']:.2f})")
    print(f"sweep of kappa, {args.kernel}, {sw['points']} points "
          f"({sw['grid']['eps0']} eps0 x {sw['grid']['alpha']} alpha x {sw['grid']['Pi']} p d/U^2 x {sw['grid']['N']} N):")
    print(f"  one sweep, sums from the disk cache + roots: {one_sweep:.4f} s  (target < 0.5 s)")
    print(f"  of which roots for all points: {sw['roots_s']:.4f} s ({sw['points_per_s']:.3g} points/s); "
          f"sums without any cache: {sw['sums_cold_s']:.3f} s")
    print(f"eps_rho over {ep['points']} times, morris: {ep['ratio_eps_to_kernel']:.1f} x one kernel evaluation "
          f"(target <= 20); direct sums {ep['ratio_direct_to_kernel']:.1f} x")


if __name__ == "__main__":
    main()
