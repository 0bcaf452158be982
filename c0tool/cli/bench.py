"""``c0tool bench``: the tool's own speed and accuracy."""

from __future__ import annotations

from typing import Optional

import typer

from .common import JsonOpt, Steps, emit_json, interactive, kernel_from_options, wants_json


def bench_cmd(
    ctx: typer.Context,
    kernels: Optional[list[str]] = typer.Option(None, "--kernels", help="Built-in kernels to measure (default: all available)."),
    startup: bool = typer.Option(True, "--startup/--no-startup", help="Also time the start-up of solve --json (subprocesses)."),
    as_json: bool = JsonOpt,
):
    """The tool's speed and accuracy: eps_max and eps_mean against a 30-digit reference as
    the sampling changes (time against error), one numeric solve and the symbolic assembly,
    a vectorised sweep of 10^5 (eps0, alpha, p d/U^2, N) points, eps_rho over 10^4 times and
    the start-up of solve --json. Times are also given as ratios to a baseline measured in
    the same run (one numpy kernel evaluation over 10^4 points; python -c "import numpy")."""
    from ..core.kernels import builtin_names
    from ..study import bench

    as_json = wants_json(ctx, as_json)
    names = kernels or builtin_names(solvable=True)
    for name in names:
        kernel_from_options(name, None, None, option="--kernels")  # unknown or unavailable: exit 2 naming the option
    with Steps(interactive(ctx, as_json), bench.run_steps(names, startup), "bench") as bar:
        result = bench.run(names, with_startup=startup, step=bar.step)
    if as_json:
        emit_json(result)
        return
    from ..report.render import print_bench

    print_bench(result)
