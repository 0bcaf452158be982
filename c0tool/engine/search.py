"""Which runs a tune needs: the goals, the viscous plateau, the scan and the refinement.

Pure functions of the runs known so far (no engine, no files, no clock). The search is
written as a deterministic program that asks an :class:`Oracle` for the run at each c0
it needs; :func:`plan` replays it from the start every time a run finishes. A request
the oracle cannot answer yet is *needed*; the replay goes on with every branch that does
not depend on it, so everything that can run now is listed at once, and a bracket is
refined as soon as both of its ends are known. Because the program reads nothing but
the answers to its own requests (and the runs of an earlier session, given up front),
the runs it uses are the same however many workers run them and in whatever order they
finish; runs made ahead of need that it then did not ask for are not among them.

Goals (``find``):

``cheapest``
    Where a viscous plateau exists (c0x = 2 nu/h - U > 0: below c0x the viscous limit
    0.125 h^2/nu binds and every c0 costs the same step), run c0x first. A tolerance c0x
    meets is answered there: nothing below it is cheaper. For the tolerances it fails,
    and everywhere when there is no plateau, cost rises with c0: go up the scan (the
    grid and the criteria's c0) in order of cost until each open tolerance has a
    passing point, then refine the bracket below each one's first. It can miss a
    passing band narrower than the scan step below that point, and, on a plateau, a c0
    below c0x that meets a tolerance c0x fails (on the committed plateaus eps and the
    velocity error are lowest at the top end, but not monotone at the bottom).
``smallest``
    The cheapest, and on a plateau the scan from c0x downwards until each tolerance c0x
    meets has failed once, that bracket refined: the lower end of the feasible range
    that holds c0x (the comparison with the paper's c0). Where there is no plateau the
    cheapest already is the lowest passing c0 of the scan. It misses a feasible band
    below a failing scan point (none on the committed plateaus) and one narrower than
    the scan step.
``map``
    The search of earlier versions: the grid, c0x and the criteria's c0, then every
    pass/fail crossing bisected. It misses a band narrower than the scan step.

Refinement closes a bracket to hi/lo <= 1 + ``rel_tol``. ``map`` bisects in log c0 (so
it repeats the committed study's runs exactly); the other goals alternate a secant step
(the crossing that log-log interpolation of the joint margin predicts) with bisection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

from .spec import RunResult

__all__ = ["GOALS", "SAME_C0", "plateau_end", "margin", "passes", "SearchSpec", "Request", "Oracle",
           "Plan", "plan", "distinct", "secant_points", "geometric_mid"]

#: the goals of ``c0tool tune --find``
GOALS = ("cheapest", "smallest", "map")
#: c0 values closer than this (relative) are one run
SAME_C0 = 1e-9


def plateau_end(h: float, nu: float, U: float = 1.0) -> Optional[float]:
    """c0x, the top of the viscous plateau (:func:`c0tool.core.timestep.viscous_crossover`,
    the one place the rule lives; this argument order is the search's).

    >>> round(plateau_end(1.0, 16 * 3 ** 0.5 / 2 / 10), 4)   # N = 16, Re = 10
    1.7713
    >>> plateau_end(1.0, 0.0866) is None                      # N = 10, Re = 100
    True
    """
    from ..core.timestep import viscous_crossover

    return viscous_crossover(U, h, nu)


def margin(r: RunResult, eps_tol: float, u_err_tol: Optional[float], reference: str = "rho0",
           metric: str = "max") -> float:
    """The joint margin max(eps/eps_tol, u_err/u_err_tol): <= 1 passes (inf if unstable)."""
    if not r.stable or r.truncated:
        return math.inf
    eps = r.compaction(reference, metric)
    m = eps / eps_tol if math.isfinite(eps) else math.inf
    if u_err_tol is not None:
        m = max(m, r.u_err_l2 / u_err_tol if math.isfinite(r.u_err_l2) else math.inf)
    return m


def passes(r: RunResult, eps_tol: float, u_err_tol: Optional[float], reference: str = "rho0",
           metric: str = "max") -> bool:
    """The pass rule of a run, :meth:`c0tool.engine.spec.RunResult.passes`."""
    return r.passes(eps_tol, u_err_tol, reference=reference, metric=metric)


@dataclass(frozen=True)
class SearchSpec:
    """What the search needs of a case: its tolerances, its grid and its plateau.

    ``grid`` is the ascending log-spaced scan, ``c0x`` the plateau's top clamped into the
    grid's range (None: no plateau inside it), ``extra`` the c0 values that ``map`` adds
    to its first round (the criteria's).
    """

    eps_tols: tuple
    u_err_tol: Optional[float]
    reference: str
    grid: tuple
    c0x: Optional[float]
    rel_tol: float
    goal: str = "cheapest"
    extra: tuple = ()
    refine: str = "secant"  # how cheapest and smallest refine a bracket: secant or bisect
    metric: str = "max"  # the compaction a tolerance bounds (c0tool.engine.spec.METRICS)

    def ok(self, r: RunResult, eps_tol: float) -> bool:
        return passes(r, eps_tol, self.u_err_tol, self.reference, self.metric)

    def margin(self, r: RunResult, eps_tol: float) -> float:
        return margin(r, eps_tol, self.u_err_tol, self.reference, self.metric)


@dataclass(frozen=True)
class Request:
    """One run the search asks for: its c0, and (``warm_from``) the c0 of the run whose
    final state it may start from (only used with ``--warm-start``)."""

    c0: float
    warm_from: Optional[float] = None


class Oracle:
    """Answers the search's requests from what is known; records what is not.

    ``lookup(request)`` returns the run or None; ``priors`` are the c0 of the runs of
    this case that an earlier session left (usable, like any answer, but asked for only
    where they fall inside a bracket being refined).
    """

    def __init__(self, lookup: Callable[[Request], Optional[RunResult]], priors: Sequence[float] = ()):
        self._lookup = lookup
        self.priors = sorted(float(c) for c in priors)
        self.used: dict[float, RunResult] = {}
        self.needed: list[Request] = []
        self.ahead: list[Request] = []

    def get(self, c0: float, warm_from: Optional[float] = None) -> Optional[RunResult]:
        req = Request(float(c0), warm_from)
        res = self._lookup(req)
        if res is None:
            if all(abs(q.c0 / req.c0 - 1) > SAME_C0 for q in self.needed):
                self.needed.append(req)
            return None
        self.used[req.c0] = res
        return res

    def get_all(self, c0s: Sequence[float], warm_from: Callable[[float], Optional[float]] = lambda c: None):
        """Every run of an atomic round, or None (the missing ones are needed)."""
        got = [self.get(c, warm_from(c)) for c in c0s]
        return None if any(g is None for g in got) else got

    def inside(self, lo: float, hi: float) -> list[float]:
        return [c for c in self.priors if lo * (1 + SAME_C0) < c < hi * (1 - SAME_C0)]


@dataclass
class Plan:
    """The replay's outcome: the runs it used, those it needs now, those worth running
    ahead (a spare worker may take them), and whether the search is complete."""

    used: dict
    needed: list
    ahead: list = field(default_factory=list)
    rounds: int = 0
    criteria: dict = field(default_factory=dict)  # c0 -> run of the criteria (filled by the caller)

    @property
    def done(self) -> bool:
        return not self.needed


def distinct(values) -> list[float]:
    """Sorted, with values closer than :data:`SAME_C0` merged."""
    out: list[float] = []
    for v in sorted(float(x) for x in values):
        if not out or v > out[-1] * (1.0 + SAME_C0):
            out.append(v)
    return out


def plan(spec: SearchSpec, oracle: Oracle, warm_start: bool = False) -> Plan:
    """Replay the search of ``spec.goal`` against ``oracle`` (see the module docstring)."""
    rounds = [0]
    if spec.goal in ("cheapest", "smallest"):
        _cheapest(spec, oracle, warm_start, rounds)
        if spec.goal == "smallest" and spec.c0x is not None:
            _descend(spec, oracle, warm_start, rounds)
    else:
        base = distinct(list(spec.grid) + ([spec.c0x] if spec.c0x else [])
                        + (list(spec.extra) if spec.goal == "map" else []))
        got = [oracle.get(c) for c in base]
        mode = "all" if spec.goal == "map" else "lower"
        for (a, ra), (b, rb) in zip(zip(base, got), zip(base[1:], got[1:])):
            if ra is not None and rb is not None:
                _refine(spec, oracle, a, b, spec.eps_tols, mode, warm_start, rounds)
    return Plan(used=dict(oracle.used), needed=list(oracle.needed), ahead=list(oracle.ahead),
                rounds=1 + rounds[0])


def _cheapest(spec: SearchSpec, oracle: Oracle, warm_start: bool, rounds: list) -> None:
    """Plateau top first; then the cost-ordered scan above it for the open tolerances."""
    chain = distinct(list(spec.grid) + list(spec.extra))
    open_tols = list(spec.eps_tols)
    if spec.c0x is not None:
        top = oracle.get(spec.c0x)
        chain = [spec.c0x] + [g for g in chain if g > spec.c0x * (1 + spec.rel_tol)]
        if top is None:
            oracle.ahead.extend(Request(g) for g in chain[1:2])
            return
        open_tols = [e for e in spec.eps_tols if not spec.ok(top, e)]
    first: dict[float, tuple] = {}  # tolerance -> (predecessor c0 or None, first passing c0)
    prev = None
    for i, c in enumerate(chain):
        if len(first) == len(open_tols):
            break
        r = oracle.get(c)
        if r is None:  # the frontier: the points after it are worth running ahead
            oracle.ahead.extend(Request(g) for g in chain[i + 1:i + 3])
            break
        for e in open_tols:
            if e not in first and spec.ok(r, e):
                first[e] = (prev, c)
        prev = c
    brackets: dict[tuple, list] = {}
    for e, (lo, hi) in first.items():
        if lo is not None:
            brackets.setdefault((lo, hi), []).append(e)
    for (lo, hi), tols in sorted(brackets.items()):
        _refine(spec, oracle, lo, hi, tuple(tols), "lowest", warm_start, rounds)


def _descend(spec: SearchSpec, oracle: Oracle, warm_start: bool, rounds: list) -> None:
    """``smallest`` on a plateau: from c0x down the scan, until each tolerance c0x meets has
    failed once; then refine each such fail -> pass bracket. The lower end of the feasible
    range that holds c0x; a passing band below a failing point is not looked for."""
    top = oracle.used.get(spec.c0x)
    if top is None:
        return
    below = [g for g in distinct(list(spec.grid) + list(spec.extra)) if g * (1 + spec.rel_tol) < spec.c0x][::-1]
    open_tols = [e for e in spec.eps_tols if spec.ok(top, e)]
    brackets: dict[tuple, list] = {}
    prev = spec.c0x
    for i, c in enumerate(below):
        if not open_tols:
            break
        r = oracle.get(c)
        if r is None:
            oracle.ahead.extend(Request(g) for g in below[i + 1:i + 3])
            return
        for e in [e for e in open_tols if not spec.ok(r, e)]:
            brackets.setdefault((c, prev), []).append(e)
            open_tols.remove(e)
        prev = c
    for (lo, hi), tols in sorted(brackets.items()):
        _refine(spec, oracle, lo, hi, tuple(tols), "lower", warm_start, rounds)


def _refine(spec: SearchSpec, oracle: Oracle, a: float, b: float, tols: tuple, mode: str,
            warm_start: bool, rounds: list) -> None:
    """Refine the interval [a, b] (both ends known) in atomic rounds until every bracket of
    ``mode`` inside it is within ``rel_tol``.

    ``all``: every pass/fail change, bisected; ``lower``: every fail -> pass change;
    ``lowest``: for each tolerance the bracket below its lowest passing point. Runs of an
    earlier session inside [a, b] join at the start.
    """
    pts = {a: oracle.used[a], b: oracle.used[b]}
    for c in oracle.inside(a, b):
        r = oracle.get(c)
        if r is not None:
            pts[c] = r
    depth = 0
    while True:
        todo = _open_brackets(spec, pts, tols, mode)
        if not todo:
            return
        planned = [(lo, hi, ts, _points(spec, pts[lo], pts[hi], ts, mode, depth)) for lo, hi, ts in todo]
        new = distinct(c for *_, cs in planned for c in cs)
        src = (lambda c: min(pts, key=lambda p: (abs(math.log(p / c)), p))) if warm_start else (lambda c: None)
        got = oracle.get_all(new, src)
        depth += 1
        rounds[0] = max(rounds[0], depth)
        if got is None:
            oracle.ahead.extend(_likely_next(spec, pts, planned, tols, mode, depth))
            return
        pts.update(zip(new, got))


def _likely_next(spec: SearchSpec, pts: dict, planned: list, tols, mode: str, depth: int) -> list:
    """Runs worth starting ahead, while a bisection round runs: the next bisection point on
    the side where log-log interpolation of the margin puts the crossing. A spare worker
    takes it; when the prediction holds, two rounds run at once. Secant rounds are not
    predicted (their point depends on the margin the round measures)."""
    out = []
    for lo, hi, ts, cs in planned:
        if len(cs) != 1 or not _bisects(spec, pts[lo], pts[hi], mode, depth):
            continue
        m = cs[0]
        e = ts[0]
        ma, mb = spec.margin(pts[lo], e), spec.margin(pts[hi], e)
        if not (math.isfinite(ma) and math.isfinite(mb) and ma > 0 and mb > 0):
            continue
        w = math.log(m / lo) / math.log(hi / lo)
        passes_m = math.exp((1 - w) * math.log(ma) + w * math.log(mb)) <= 1.0
        lo_ok = spec.ok(pts[lo], e)
        x, y = (lo, m) if passes_m != lo_ok else (m, hi)
        if y > x * (1 + spec.rel_tol):
            out.append(Request(geometric_mid(x, y)))
    return out


def _bisects(spec: SearchSpec, lo: RunResult, hi: RunResult, mode: str, depth: int) -> bool:
    """Whether the round after ``depth`` bisects this bracket (so its point can be foreseen)."""
    return (mode == "all" or spec.refine == "bisect" or depth % 2 == 1
            or lo.stopped_early is not None or hi.stopped_early is not None)


def _points(spec: SearchSpec, lo: RunResult, hi: RunResult, tols, mode: str, depth: int) -> list[float]:
    """The next runs inside one bracket: ``map`` bisects (the committed study's runs);
    the other goals use :func:`secant_points`. Measured on the committed study replayed
    (``benchmarks/tune_search.py``), the secant point needed about as many runs as
    bisection and less modelled wall time; a guided pair either side of the predicted
    crossing needed more runs where eps is not monotone."""
    if mode == "all" or spec.refine == "bisect":
        return [geometric_mid(lo.c0, hi.c0)]
    return secant_points(spec, lo, hi, tols, depth)


def _open_brackets(spec: SearchSpec, pts: dict, tols: tuple, mode: str) -> list:
    xs = sorted(pts)
    out = []
    for x, y in zip(xs, xs[1:]):
        if y <= x * (1.0 + spec.rel_tol):
            continue
        rx, ry = pts[x], pts[y]
        if mode == "all":
            flips = [e for e in tols if spec.ok(rx, e) != spec.ok(ry, e)]
        elif mode == "lower":
            flips = [e for e in tols if not spec.ok(rx, e) and spec.ok(ry, e)]
        else:  # lowest: y is the lowest passing point of tolerance e
            flips = [e for e in tols if not spec.ok(rx, e) and spec.ok(ry, e)
                     and min(c for c in xs if spec.ok(pts[c], e)) == y]
        if flips:
            out.append((x, y, tuple(flips)))
    return out


def geometric_mid(lo: float, hi: float) -> float:
    """sqrt(lo hi): the bisection point in log c0."""
    return math.sqrt(lo * hi)


def secant_points(spec: SearchSpec, lo: RunResult, hi: RunResult, tols: Sequence[float], depth: int) -> list[float]:
    """One c0 per tolerance: where log-log interpolation of the margin predicts the crossing,
    kept a factor sqrt(1 + rel_tol) inside the bracket; every other round the bisection
    point instead, so that a poor prediction cannot stall the bracket."""
    if depth % 2 == 1 or lo.stopped_early is not None or hi.stopped_early is not None:
        # a run stopped early knows only that its eps passed the threshold: no value to
        # interpolate (with it, the secant put its point next to the stopped run)
        return [geometric_mid(lo.c0, hi.c0)]
    a, b = math.log(lo.c0), math.log(hi.c0)
    half = 0.5 * math.log1p(spec.rel_tol)
    out = []
    for e in tols:
        ma, mb = spec.margin(lo, e), spec.margin(hi, e)
        if not (math.isfinite(ma) and math.isfinite(mb) and ma > 0 and mb > 0) or ma == mb or b - a <= 4 * half:
            out.append(geometric_mid(lo.c0, hi.c0))
            continue
        x = a + (b - a) * math.log(ma) / (math.log(ma) - math.log(mb))
        out.append(math.exp(min(max(x, a + half), b - half)))
    return distinct(out)
