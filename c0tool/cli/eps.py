"""``c0tool eps``: the compaction eps_rho(t, n) of one layer over a period."""

from __future__ import annotations

from typing import Optional

import typer

from ..core.errors import InputError
from .common import (
    JsonOpt,
    KernelExprOpt,
    KernelOpt,
    KernelUse,
    KOpt,
    LayersOpt,
    SupportOpt,
    emit_json,
    finite,
    kernel_from_options,
    wants_json,
)


def eps_cmd(
    ctx: typer.Context,
    kernel: Optional[str] = KernelOpt,
    kernel_expr: Optional[str] = KernelExprOpt,
    support: Optional[float] = SupportOpt,
    k: float = KOpt,
    layer: Optional[int] = typer.Option(None, "--layer", min=0, help="Layer n, 0 <= n <= N (default: the reference layer that solve and Table 2 use)."),
    layers: int = LayersOpt,
    as_json: bool = JsonOpt,
):
    """The compaction eps_rho(t, n) = rho_i/rho0 - 1 of a particle in layer n over one
    period T = d N^2 / U (paper eqs. 15-19): at t = 0 and T/2, exact mean, max and min
    with their times, and the fraction of the period with eps > 0 (pressure, eq. 13).

    Examples:

    ```
    c0tool eps --kernel morris --json
    c0tool eps --kernel-expr "(1-q)**4*(1+4*q)" --support 2 --layer 3
    ```
    """
    from ..core.compaction import Compaction
    from ..core.solve import default_layer

    as_json = wants_json(ctx, as_json)
    K = kernel_from_options(kernel, kernel_expr, support)
    finite(k, "--k", positive=True)
    with KernelUse(kernel_expr):
        if layer is None:
            n, layer_note = default_layer(K, layers, k)
        else:
            n, layer_note = layer, f"n = {layer}, the layer asked for"
        if not 0 <= n <= layers:
            raise InputError(f"--layer must satisfy 0 <= n <= N = {layers}, got {n}")
        st = Compaction(K, n, layers, k).stats()
    out = {
        "kernel": K.name, "R": K.R, "k": k, "layer": n, "layer_note": layer_note, "layers": layers,
        "eps_0": st.eps_0, "eps_half": st.eps_half, "eps_mean": st.eps_mean,
        "eps_max": st.eps_max, "t_max": st.t_max, "eps_min": st.eps_min, "t_min": st.t_min,
        "positive_fraction": st.positive_fraction,
    }
    if as_json:
        emit_json(out)
        return
    from ..report.render import print_eps

    print_eps(out)
