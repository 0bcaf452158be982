"""``c0tool plot``: one figure of the core's functions."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.errors import InputError
from .common import (
    JsonOpt,
    KernelExprOpt,
    KernelUse,
    LayersOpt,
    PlotKind,
    Steps,
    SupportOpt,
    emit_json,
    finite,
    interactive,
    kernel_from_options,
    output_path,
    settings,
    wants_json,
)


def plot_cmd(
    ctx: typer.Context,
    kind: PlotKind = typer.Option(PlotKind.EPS, "--kind", help="eps: eps_rho(t, n) over T (15-19, Figure 4); pressure: P_i/(rho0 c0^2) by (13); kappa-eps0, kappa-alpha: c0/U from (34)."),
    kernel: Optional[list[str]] = typer.Option(None, "--kernel", help="Built-in kernel (eps, pressure: one; kappa-*: any number, default all)."),
    kernel_expr: Optional[str] = KernelExprOpt,
    support: Optional[float] = SupportOpt,
    layer: Optional[list[int]] = typer.Option(None, "--layer", help="Layer n to draw (several: --layer 0 10; default n = 0 and n = N - R)."),
    layers: int = LayersOpt,
    k: float = typer.Option(1.0, "--k", help="Smoothing ratio k = h/d (eps and pressure)."),
    alpha: float = typer.Option(0.1, "--alpha", min=0.0, help="alpha for kappa-eps0."),
    eps: Optional[float] = typer.Option(None, "--eps", help="eps0 for kappa-alpha (default: each kernel's eps_rho(T/2))."),
    out: str = typer.Option(..., "-o", "--out", help="Figure file, .png or .svg."),
    as_json: bool = JsonOpt,
):
    """Draw a figure: eps_rho(t, n) over one period T = d N^2/U (15-19) like the paper's
    Figure 4 (curves per layer, exact mean dotted, t = 0 and T/2 marked); the pressure
    pulsation P_i/(rho0 c0^2) of the cut-off EOS (13); or kappa = c0/U from (34) against
    eps0 or alpha with the 10 U rule (4).

    Example:

    ```
    c0tool plot --kind eps --kernel morris -o eps.png
    ```
    """
    from ..core.kernels import builtin_names
    from ..report import plots

    as_json = wants_json(ctx, as_json)
    kind = kind.value
    path = output_path(out, "-o", plots.FORMATS)
    finite(k, "--k", positive=True)
    finite(alpha, "--alpha")
    if eps is not None:
        from ..core.solve import check_eps0

        check_eps0(eps)
    names = kernel or []
    if kind in ("eps", "pressure"):
        if len(names) > 1:
            raise InputError(f"--kind {kind} draws one kernel; got --kernel {len(names)} times")
        K = kernel_from_options(names[0] if names else None, kernel_expr, support)
        with KernelUse(kernel_expr):
            ns = layer or plots.default_layers(K, layers, k)
            for n in ns:
                if not 0 <= n <= layers:
                    raise InputError(f"--layer must satisfy 0 <= n <= N = {layers}, got {n}")
            make = plots.eps_figure if kind == "eps" else plots.pressure_figure
            with Steps(interactive(ctx, as_json), 1, f"plot {kind}") as bar:
                bar.step(f"{kind}: {K.name}")
                fig = make(K, ns, layers, k)
        what = {"kernel": K.name, "layers_drawn": ns}
    else:
        if kernel_expr is not None or support is not None:
            raise InputError(f"--kind {kind} draws built-in kernels; --kernel-expr is for eps and pressure")
        if layer:
            raise InputError(f"--layer goes with --kind eps or pressure, not {kind}")
        Ks = [kernel_from_options(n, None, None) for n in (names or builtin_names(solvable=True))]
        with Steps(interactive(ctx, as_json), len(Ks), f"plot {kind}") as bar:
            if kind == "kappa-eps0":
                fig = plots.kappa_eps0_figure(Ks, layers, alpha, progress=bar.advance)
            else:
                fig = plots.kappa_alpha_figure(Ks, layers, eps, progress=bar.advance)
        what = {"kernels": [K.name for K in Ks]}
    try:
        plots.save(fig, path)
    except OSError as exc:
        raise InputError(f"-o {out}: cannot write the figure ({exc.strerror or exc})") from None
    if as_json:
        emit_json({"kind": kind, "file": str(path), "layers": layers, **what})
    elif not settings(ctx).quiet:
        sys.stdout.write(f"{path}\n")
