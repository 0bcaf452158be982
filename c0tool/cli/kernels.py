"""``c0tool kernels``: the built-in kernels, their formulas and normalisation checks."""

from __future__ import annotations

import typer

from .common import JsonOpt, emit_json, wants_json


def kernels_cmd(ctx: typer.Context, as_json: bool = JsonOpt):
    """List the kernels: name, support R, normalised formula W = sigma/h^2 f(q) (paper eqs. 22-24)
    and the check that W integrates to 1 over the plane.

    Example:

    ```
    c0tool kernels --json
    ```
    """
    from ..core.kernels import builtin_names, builtin_spec, get_kernel

    as_json = wants_json(ctx, as_json)
    rows = []
    for name in builtin_names():
        spec = builtin_spec(name)
        if not spec.available:
            rows.append({"name": name, "R": float(spec.support), "available": False,
                         "formula": None, "normalisation_error": None,
                         "title": spec.title, "reference": spec.reference, "note": spec.unavailable_reason})
            continue
        K = get_kernel(name)
        rows.append({"name": name, "R": K.R, "available": True, "formula": K.formula(),
                     "normalisation_error": K.normalisation_error(),
                     "title": spec.title, "reference": spec.reference, "note": ""})
    if as_json:
        emit_json({"kernels": rows})
        return
    from ..report.render import print_kernels

    print_kernels(rows)
