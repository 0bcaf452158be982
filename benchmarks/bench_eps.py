"""Benchmark: eps_rho over 10^4 times for the Morris kernel, as a ratio to one numpy
evaluation of the kernel over the same number of points (both in this process, so the
ratio does not depend on how busy the machine is). Target (issue 6): ratio <= 20.

    python benchmarks/bench_eps.py [--points 10000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import json

from c0tool.study.bench import eps_throughput
from c0tool.core.kernels import get_kernel


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--layer", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    result = eps_throughput(get_kernel("morris"), points=args.points, n=args.layer, repeat=args.repeat)
    t_kernel, t_eps, t_direct = result["kernel_eval_s"], result["eps_rho_s"], result["eps_rho_direct_s"]
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"morris, layer {args.layer} of 20, k = 1, {args.points} times (best of {args.repeat})")
        print(f"  one kernel evaluation over {args.points} points: {t_kernel * 1e3:8.3f} ms  (baseline 1.0)")
        print(f"  eps_rho, row interpolants:            {t_eps * 1e3:8.3f} ms  ratio {t_eps / t_kernel:6.1f}  (target <= 20)")
        print(f"  eps_rho, direct neighbour sums:       {t_direct * 1e3:8.3f} ms  ratio {t_direct / t_kernel:6.1f}")
        print(f"  max |fast - direct| = {result['max_abs_difference_fast_vs_direct']:.1e}")


if __name__ == "__main__":
    main()
