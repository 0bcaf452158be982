"""What a ``c0tool tune`` of a scene is expected to take, from the committed study's own timings.

A tune's wall time depends on the kernel as much as on N and Re: on this machine's 2 cores
the committed plain tunes (lattice start, summation density, mass rho0, alpha = 0.1, h = d)
at N = 16, Re = 10 took 269 s (wendland-c2), 393 s (monaghan) and 919 s (morris), and at
Re = 1, whose viscous limit multiplies the steps of a run, 2.1 to 5.5 times that (564, 2147,
3795 s). The median of the tunes at the same N and Re, the estimate this module replaced,
ignored the kernel and, where no tune at that N and Re was committed, fell back on the other
Re of that N, or on every N: over the plain tunes, each left out in turn, it was off by x1.86
(median; worst x7.2).

So the estimate is, first, the median of this kernel's committed tunes at this N and Re in
this very set-up; else a least-squares fit over the plain tunes of

    log t = a_kernel + p log N + q log Re + r (log Re)^2

(the Re terms: cost falls from Re = 1 to 10 and rises again to 100, the viscous limit binding
at one end and the acoustic at the other), for any N, and at the nearest committed Re outside
their range (the quadratic is not extrapolated; the words say so).
Each plain tune left out in turn, it was off by x1.30 (median; worst x2.51) over the 24 plain
tunes when it was written; the fit states its own leave-one-out error, recomputed from the
files. A variant (another scheme, alpha, h/d, mass, or a disordered start) not committed at
this N and Re gets the plain set-up's estimate, and says so with the range the committed
variants took against their plain twins' (0.70 to 2.4 times when this was written).

    >>> from c0tool.study.calibration import load_studies
    >>> got = expected_tune_time(20, re=30.0, kernel="morris", studies=load_studies())
    >>> got["basis"], got["fit_error"]["worst"] < 3   # no tune at N = 20 nor at Re = 30
    ('fit', True)
"""

from __future__ import annotations

import math
import statistics
from typing import Optional

__all__ = ["expected_tune_time", "PLAIN", "setup_key"]

#: the plan's plain set-up: (scheme, alpha, k, disordered start, mass)
PLAIN = ("summation", 0.1, 1.0, False, "rho0")


def setup_key(scheme: str = "summation", alpha: float = 0.1, k: float = 1.0, jitter=False, mass: str = "rho0") -> tuple:
    """A scene's set-up as :data:`PLAIN`'s fields, the one key the tunes' timings are grouped by
    (alpha and k rounded so that a value read from a file and one typed compare equal)."""
    return (scheme, round(float(alpha), 9), round(float(k), 9), bool(jitter), mass)


def _setup(s) -> tuple:
    m, c = s.summary, s.case
    return setup_key(c.get("scheme", "summation"), m.get("alpha", 0.0), m.get("k", 0.0), c.get("jitter"),
                     c.get("mass", "rho0"))


def _timed(studies) -> list[tuple]:
    """(kernel, N, Re, wall time, set-up) of every committed tune with a wall time."""
    out = []
    for s in studies:
        t = s.summary.get("tune_wall_time_s")
        if isinstance(t, (int, float)) and t > 0 and s.re > 0:
            out.append((s.summary["kernel"], s.summary["layers"], float(s.re), float(t), _setup(s)))
    return out


def _variant_ratios(times: list[tuple]) -> Optional[tuple[float, float]]:
    """(lowest, highest) wall time of a committed variant over its plain twin's (same kernel,
    N and Re), or None where no variant has a twin."""
    plain = {(k, n, round(r, 9)): t for k, n, r, t, s in times if s == PLAIN}
    got = [t / plain[(k, n, round(r, 9))] for k, n, r, t, s in times if s != PLAIN and (k, n, round(r, 9)) in plain]
    return (min(got), max(got)) if got else None


class _Fit:
    """Least squares of log t on a one-hot kernel (the first absorbed by the intercept), log N,
    log Re and (log Re)^2."""

    def __init__(self, rows: list[tuple]):
        import numpy as np

        self.kernels = sorted({r[0] for r in rows})
        self.re_range = (min(r[2] for r in rows), max(r[2] for r in rows)) if rows else (math.nan, math.nan)
        self.X = np.array([self._x(*r[:3]) for r in rows], float)  # rows: at least one
        self.y = np.log([r[3] for r in rows])
        self.coef, _, self.rank, _ = np.linalg.lstsq(self.X, self.y, rcond=None)

    def _x(self, kernel, N, re) -> list[float]:
        lr = math.log(re)
        return [1.0] + [float(kernel == k) for k in self.kernels[1:]] + [math.log(N), lr, lr * lr]

    def covers(self, kernel) -> bool:
        """Full rank and a committed plain tune of this kernel."""
        return self.rank == self.X.shape[1] and kernel in self.kernels

    def clamped(self, re: float) -> float:
        """Re inside the committed range (a quadratic in log Re is not extrapolated)."""
        lo, hi = self.re_range
        return min(max(re, lo), hi)

    def predict(self, kernel, N, re) -> float:
        import numpy as np

        return float(math.exp(np.array(self._x(kernel, N, re)) @ self.coef))

    def loo(self) -> Optional[dict]:
        """The factor by which each plain tune's time is off when the fit leaves it out (only
        where the rest still has full rank and a tune of its kernel)."""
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
                       kernel: str | None = None, setup: tuple = PLAIN) -> dict | None:
    """What a ``c0tool tune`` of this scene is expected to take on this machine (seconds,
    ``median_s``), with ``basis`` and ``words`` saying where it comes from:

    - ``kernel``: the median of this kernel's committed tunes at this N and Re in this
      ``setup`` (:data:`PLAIN`'s fields: scheme, alpha, k, disordered start, mass);
    - ``fit``: the fit over the plain tunes (module docstring), with its leave-one-out error
      ``fit_error`` (median, worst, tunes), for the plain set-up (``plain_only`` where the
      scene is a variant);
    - ``N_re``, ``N``, ``every``: the median of the committed tunes at this N and Re, else at
      this N, else at every N (no kernel given, or one without a plain tune).

    Also ``scenes`` (the tunes it rests on), ``same_N``, ``same_re`` and the committed tunes'
    ``N_range``; None where no committed tune is timed."""
    from .calibration import load_studies

    times = _timed(load_studies(folder) if studies is None else studies)
    if not times:
        return None
    setup = setup_key(*setup)
    plain = setup == PLAIN
    same_n = [x for x in times if x[1] == N]
    same_re = [x for x in same_n if re is not None and math.isclose(x[2], re, rel_tol=1e-9)]
    mine = [x for x in same_re if kernel is not None and x[0] == kernel and x[4] == setup]
    out = {"same_N": bool(same_n), "same_re": bool(same_re), "fit_error": None, "plain_only": False,
           "N_range": [min(x[1] for x in times), max(x[1] for x in times)]}

    def median(pool, basis, words):
        n = len(pool)
        return {**out, "median_s": statistics.median(x[3] for x in pool), "scenes": n, "basis": basis,
                "words": f"the median wall time of the {n} committed tune{'s' if n != 1 else ''} {words}"}

    if mine:
        return median(mine, "kernel", f"of {kernel} at this N and Re" + ("" if plain else " in this set-up"))
    rows = [x for x in times if x[4] == PLAIN]
    fit = _Fit(rows) if rows and kernel is not None and re is not None and re > 0 else None
    if fit is not None and fit.covers(kernel):
        err, at = fit.loo(), fit.clamped(re)
        words = (f"a fit of log(wall time) on kernel, log N and log Re over the {len(fit.y)} committed plain tunes"
                 + ("" if math.isclose(at, re, rel_tol=1e-9) else
                    f", at Re = {at:g}, the nearest committed Re (its quadratic in log Re is not extrapolated)")
                 + (f", off by x{err['median']:.2g} (median; worst x{err['worst']:.2g}) on a tune it leaves out"
                    if err else "")
                 + ("" if plain else "; for the plain set-up" + (
                     "" if (v := _variant_ratios(times)) is None else
                     f": the committed variants took {v[0]:.2g} to {v[1]:.2g} times their plain twins'")))
        return {**out, "median_s": fit.predict(kernel, N, at), "scenes": len(fit.y), "basis": "fit",
                "fit_error": err, "plain_only": not plain, "words": words}
    if same_re:
        return median(same_re, "N_re", "at this N and Re")
    if same_n:
        return median(same_n, "N", "at this N")
    return median(times, "every", "at every N")
