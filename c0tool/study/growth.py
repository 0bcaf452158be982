"""Whether the compaction at a recommended c0 had settled in the window it was measured over.

A verdict holds for the simulated time it was measured over (three periods by default; see
docs/engine-convergence.md). Every run records the max of rho/rho0 - 1 over the interior
particles in each period (``eps_max_by_period``). Where the last period's max, carried one
more period at its last rise, passes the tolerance, a longer simulation at that c0 may fail
it: the committed morris N = 24, Re = 10 scan met 1 % at 0.0109 U at 0.792, 0.887 and 0.98 %
per period, and every run from 6.6 to 14.1 U compressed 0.014 to 0.024 % in the first two
periods and 0.18 to 1.96 % in the third. This module finds that in the runs at a c0. Pure,
apart from reading the committed studies it is given.
"""

from __future__ import annotations

import math
from typing import Optional

from .calibration import Study

__all__ = ["growth"]


def growth(c0_over_U: float, eps_tol: float, scans: list[Study]) -> Optional[dict]:
    """The per-period compaction at ``c0_over_U`` where, carried one period further at its last
    rise, it passes ``eps_tol``, or where its last period jumped more than threefold, in one of ``scans`` (one scan, or the seeds of a disordered
    start); else None.

    Returns ``peaks`` (the max of rho/rho0 - 1 in each period of the run where the next period
    comes closest to the tolerance, or passes it most), ``next`` (that run's last max plus its
    last rise), ``jumped`` (its last period more than three times the earlier ones), ``seeds`` (how many scans' runs rise so) and ``jumps``, the runs of those scans
    that went to the end and whose last period compressed more than three times the earlier
    periods' max: ``count``, ``c0_over_U`` and ``before``/``after`` [lowest, highest].

    >>> growth(1.0, 0.01, []) is None
    True
    """
    rising = []
    for s in scans:
        run = s.result_at(c0_over_U)
        peaks = _peaks(run)
        if len(peaks) > 1 and ((nxt := peaks[-1] + (peaks[-1] - peaks[-2])) > eps_tol or _jumped(peaks)):
            rising.append((nxt, peaks))
    if not rising:
        return None
    nxt, peaks = max(rising)
    jumps = [(r.c0, max(p[:-1]), p[-1]) for s in scans for r in s.results if r.complete
             and len(p := _peaks(r)) > 1 and _jumped(p)]
    return {"peaks": peaks, "next": nxt, "jumped": _jumped(peaks), "seeds": len(rising),
            "jumps": None if not jumps else {
                "count": len(jumps), "c0_over_U": [min(j[0] for j in jumps), max(j[0] for j in jumps)],
                "before": [min(j[1] for j in jumps), max(j[1] for j in jumps)],
                "after": [min(j[2] for j in jumps), max(j[2] for j in jumps)]}}


def _jumped(peaks: list[float]) -> bool:
    """The last period compressed more than three times the earlier periods' max."""
    return len(peaks) > 1 and peaks[-1] > 3 * max(peaks[:-1])


def _peaks(run) -> list[float]:
    """The finite per-period maxima of a run that went to the end (none for another)."""
    if run is None or not run.complete:
        return []
    return [float(x) for x in (run.eps_max_by_period or ()) if x is not None and math.isfinite(x)]
