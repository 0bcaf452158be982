"""How far the density falls below rho0 at a recommended c0, which its tolerance does not bound.

The tolerance eps0 bounds the compaction max(rho/rho0 - 1), the paper's one-sided measure.
Every run also records the lowest rho/rho0 - 1 of the interior particles over its window
(``eps_min``) and the largest |rho/rho0 - 1| (``compaction_max``, what ``--metric abs``
bounds). With the cut-off EOS (13), p = 0 below rho0, no pressure resists an expansion, and
in the committed study the density at a recommended c0 fell further below rho0 than eps0
above it in most Re = 100 and disordered scenes (monaghan N = 16, Re = 100 at 1 %: 6.81 U,
max 0.87 %, min -9.65 %). This module finds that, from the runs at the recommended c0, and
what the same scans give when |rho/rho0 - 1| is bounded too. Pure, apart from reading the
committed studies it is given.
"""

from __future__ import annotations

import math
from typing import Optional

from .calibration import Study
from .table import cell_at, every_seed

__all__ = ["rarefaction"]


def rarefaction(c0_over_U: float, eps_tol: float, scans: list[Study],
                u_err_tol: Optional[float] = None) -> Optional[dict]:
    """The rarefaction at ``c0_over_U`` in the committed ``scans`` (one scan, or the seeds of a
    disordered start), where it exceeds ``eps_tol``; else None.

    Parameters
    ----------
    c0_over_U : float
        The recommended c0, in units of U: a c0 each scan ran.
    eps_tol : float
        The compaction tolerance that c0 met (max(rho/rho0 - 1) <= eps_tol).
    scans : list of Study
        The committed scans the c0 was measured in.
    u_err_tol : float, optional
        A velocity tolerance the bounded-abs run must meet too (a given ``--u-err``).

    Returns
    -------
    dict or None
        ``eps_min`` (the lowest rho/rho0 - 1 over the scans' runs at that c0, < -eps_tol),
        ``scan_top`` (the largest c0 the scans ran, U), and ``abs``: the cheapest c0 of the
        scans whose max |rho/rho0 - 1| met eps_tol (in every seed), as ``c0_over_U``,
        ``eps`` (that max |eps|, the largest over the seeds) and ``u_err_l2``, or None.

    Examples
    --------
    >>> rarefaction(1.0, 0.01, []) is None
    True
    """
    runs = [r for r in (s.result_at(c0_over_U) for s in scans) if r is not None]
    if not runs or len(runs) != len(scans):
        return None
    low = min(r.eps_min for r in runs)
    if not (math.isfinite(low) and -low > eps_tol):
        return None
    found = None
    if len(scans) == 1:
        cell = cell_at(scans[0], eps_tol, u_err_tol, "abs")
        if cell["feasible"]:
            found = {"c0_over_U": cell["c0"], "eps": cell["eps"], "u_err_l2": cell["u_err"]}
    elif (both := every_seed(scans, eps_tol, u_err_tol, "abs")) is not None:
        c0, at = both
        found = {"c0_over_U": c0, "eps": max(r.compaction_max for r in at), "u_err_l2": max(r.u_err_l2 for r in at)}
    return {"eps_min": low, "scan_top": max(r.c0 for s in scans for r in s.results), "abs": found}
