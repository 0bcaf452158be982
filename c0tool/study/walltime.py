"""What a ``c0tool tune`` of a scene is expected to take, from the committed study's own timings.

A tune's wall time depends on the kernel as much as on N and Re: on this machine's 2 cores
the committed plain tunes (lattice start, summation density, alpha = 0.1, h = d) at N = 16,
Re = 10 took 269 s (wendland-c2), 393 s (monaghan) and 919 s (morris), and at Re = 1, whose
viscous limit multiplies the steps of a run, 4 to 5 times that (564, 2147, 3795 s). The
median of the tunes at the same N and Re, the estimate this module replaced, ignored the
kernel and, where no tune at that N and Re was committed, fell back on the other Re of that N:
over the plain tunes, each left out in turn, it was off by x1.86 (median; worst x7.2).

So where this kernel has no tune at this N and Re, the estimate is a fit of
``log t = a_kernel + b_N + c_Re`` (one level per committed kernel, N and Re) over the plain
tunes: the kernel's, N's and Re's effects measured where they were measured, combined
where they were not. Each plain tune left out in turn, it was off by x1.39 (median; worst
x2.44) when it was written, over 22 tunes (two had a level no other tune shared). The fit
states its own leave-one-out error, recomputed from the files.

    >>> from c0tool.study.calibration import load_studies
    >>> got = expected_tune_time(12, re=100.0, kernel="morris", studies=load_studies())
    >>> got["basis"], got["fit_error"]["worst"] < 3   # morris at N = 12 was tuned at Re = 10 only
    ('fit', True)
"""

from __future__ import annotations

import math
import statistics
from typing import Optional

__all__ = ["expected_tune_time"]


def _plain(s) -> bool:
    """The plan's plain set-up: the fit's levels are kernel, N and Re only."""
    m = s.summary
    return s.ideal and math.isclose(m.get("alpha", 0.0), 0.1) and math.isclose(m.get("k", 0.0), 1.0)


def _timed(studies) -> list[tuple]:
    out = []
    for s in studies:
        t = s.summary.get("tune_wall_time_s")
        if isinstance(t, (int, float)) and t > 0:
            out.append((s.summary["kernel"], s.summary["layers"], round(s.re, 9), float(t), _plain(s)))
    return out


class _Fit:
    """Least squares of log t on one-hot kernel, N and Re levels (the first of each absorbed
    by the intercept)."""

    def __init__(self, rows: list[tuple]):
        import numpy as np

        self.levels = [sorted({r[i] for r in rows}) for i in range(3)]
        self.X = np.array([self._x(*r[:3]) for r in rows], float)
        self.y = np.log([r[3] for r in rows])
        self.coef, _, self.rank, _ = np.linalg.lstsq(self.X, self.y, rcond=None) if rows else (None, 0, 0, 0)

    def _x(self, kernel, N, re) -> list[float]:
        return [1.0] + [float(v == lv) for v, lvs in zip((kernel, N, re), self.levels) for lv in lvs[1:]]

    @property
    def full(self) -> bool:
        return bool(len(self.y)) and self.rank == self.X.shape[1]

    def covers(self, kernel, N, re) -> bool:
        return self.full and all(v in lvs for v, lvs in zip((kernel, N, re), self.levels))

    def predict(self, kernel, N, re) -> float:
        import numpy as np

        return float(math.exp(np.array(self._x(kernel, N, re)) @ self.coef))

    def loo(self) -> Optional[dict]:
        """The factor by which each plain tune's time is off when the fit leaves it out (only
        where the rest still has its every level and full rank)."""
        import numpy as np

        errs = []
        for i in range(len(self.y)):
            keep = np.arange(len(self.y)) != i
            X = self.X[keep]
            coef, _, rank, _ = np.linalg.lstsq(X, self.y[keep], rcond=None)
            if rank < X.shape[1] or not X[:, self.X[i] > 0].any(axis=0).all():
                continue
            errs.append(math.exp(abs(float(self.X[i] @ coef) - self.y[i])))
        if not errs:
            return None
        return {"median": statistics.median(errs), "worst": max(errs), "tunes": len(errs)}


def expected_tune_time(N: int, folder=None, re: float | None = None, studies: list | None = None,
                       kernel: str | None = None) -> dict | None:
    """What a ``c0tool tune`` of this scene is expected to take on this machine (seconds,
    ``median_s``), with ``basis`` and ``words`` saying where it comes from:

    - ``kernel``: the median of this kernel's committed tunes at this N and Re;
    - ``fit``: the kernel, N and Re fit over the plain tunes (module docstring), with its
      leave-one-out error ``fit_error`` (median, worst, tunes);
    - ``N_re``, ``N``, ``every``: the median of the committed tunes at this N and Re, else at
      this N, else at every N (no kernel given, or a level the fit lacks).

    Also ``scenes`` (the tunes it rests on), ``same_N``, ``same_re`` and the committed tunes'
    ``N_range``; None where no committed tune is timed."""
    from .calibration import load_studies

    times = _timed(load_studies(folder) if studies is None else studies)
    if not times:
        return None
    same_n = [x for x in times if x[1] == N]
    same_re = [x for x in same_n if re is not None and math.isclose(x[2], re, rel_tol=1e-9)]
    mine = [x for x in same_re if kernel is not None and x[0] == kernel]
    out = {"same_N": bool(same_n), "same_re": bool(same_re), "fit_error": None,
           "N_range": [min(x[1] for x in times), max(x[1] for x in times)]}

    def median(pool, basis, words):
        n = len(pool)
        return {**out, "median_s": statistics.median(x[3] for x in pool), "scenes": n, "basis": basis,
                "words": f"the median wall time of the {n} committed tune{'s' if n != 1 else ''} {words}"}

    if mine:
        return median(mine, "kernel", f"of {kernel} at this N and Re")
    fit = _Fit([x for x in times if x[4]]) if kernel is not None and re is not None else None
    if fit is not None and fit.covers(kernel, N, round(re, 9)):
        err = fit.loo()
        return {**out, "median_s": fit.predict(kernel, N, round(re, 9)), "scenes": len(fit.y), "basis": "fit",
                "fit_error": err,
                "words": (f"a fit of log(wall time) on kernel, N and Re over the {len(fit.y)} committed plain tunes"
                          + (f", off by x{err['median']:.2g} (median; worst x{err['worst']:.2g}) on a tune it "
                             "leaves out" if err else ""))}
    if same_re:
        return median(same_re, "N_re", "at this N and Re")
    if same_n:
        return median(same_n, "N", "at this N")
    return median(times, "every", "at every N")
