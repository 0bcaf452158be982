"""A replay engine: answers runs from committed tune results files instead of running PySPH.

:class:`ReplayEngine` has the engine's signature and knows every run of the results files
it was given (format ``c0tool-tune/1``). For a run it was asked:

* **exact hit**: a committed run of the same scene (every parameter but c0 and the
  early-stop fields) at the same c0: that run, as measured;
* **between two committed runs**: max eps (against rho0 and the rest lattice), the
  per-period maxima, the mean compaction, the velocity error and the flow rate are
  interpolated linearly in log c0 (in log of the value where both ends are positive),
  the cost (dt, steps) is the real rule's, and the wall time is the steps times the
  interpolated wall time per step of the two; ``details["replay"]["interpolated"]`` is
  True. A run is stable only if both neighbours are;
* **outside the committed range of c0**, or a scene not committed: :class:`InputError`
  (nothing is extrapolated).

It honours the early stop (``RunParams.stop_eps``): a run whose max eps exceeds the
threshold stops at the end of the first period whose maximum exceeds it (the committed
runs record the maximum per period, not its time: an upper bound on the steps), with
its steps and wall time cut to that time and, as the engine records it, a running max
just above the threshold. It does not model the velocity-error stop (the committed runs do not record
the velocity error along the window). Nothing here is a new measurement: it is what the
committed runs say, for benchmarks of the search (``benchmarks/tune_search.py``) and for
the tests that every goal gives the committed answer.

``C0TOOL_TUNE_ENGINE=replay:DIR`` selects it for ``c0tool tune`` (DIR: a folder of
results files, e.g. ``reports/tune``).
"""

from __future__ import annotations

import bisect
import dataclasses
import hashlib
import json
import math
from pathlib import Path
from typing import Iterable

from ..core.errors import InputError
from ..core.timestep import time_step
from .spec import STOP_FIELDS, RunParams, RunResult

__all__ = ["ReplayEngine", "scene_key", "committed_answer", "agrees", "SAME_C0"]

#: c0 values closer than this (relative) are the same run
SAME_C0 = 1e-9
#: the measured fields that are interpolated between neighbours
_INTERPOLATED = ("eps_max", "eps_max_rest", "eps_p99", "eps_min", "eps_mean", "compaction_max", "compaction_mean",
                 "u_err_l2", "u_err_max", "flow_rate_ratio", "flow_rate_drift")


def scene_key(params: RunParams) -> str:
    """The identity of a run's scene: every parameter but c0 and the early-stop fields."""
    data = {k: v for k, v in params.to_dict().items() if k not in STOP_FIELDS and k != "c0"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


class ReplayEngine:
    """The committed runs of ``sources`` (results files, or folders of them) as an engine."""

    def __init__(self, sources):
        if isinstance(sources, (str, Path)):
            sources = [sources]
        self.scenes: dict[str, list[RunResult]] = {}
        self.stopped: dict[str, list[RunResult]] = {}  # runs stopped early: answered at their own c0 only
        self.files: dict[str, str] = {}
        for path in self._files(sources):
            self._load(path)
        if not self.scenes:
            raise InputError(f"replay: no tune results files in {', '.join(map(str, sources))}")
        for runs in self.scenes.values():
            runs.sort(key=lambda r: r.c0)

    @staticmethod
    def _files(sources: Iterable) -> list[Path]:
        out = []
        for s in sources:
            p = Path(s)
            out.extend(sorted(p.glob("*.json")) if p.is_dir() else [p])
        return out

    def _load(self, path: Path) -> None:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            return
        if not isinstance(doc, dict) or doc.get("format") != "c0tool-tune/1":
            return
        for rec in doc.get("runs", []):
            if "+" in str(rec.get("key", "")):  # a warm-started run: another start, not this scene's
                continue
            res = RunResult.from_dict(rec)
            key = scene_key(res.params)
            if res.stopped_early is not None:  # an exact hit only: its numbers stop mid-window
                self.stopped.setdefault(key, []).append(res)
                self.files.setdefault(key, path.name)
                continue
            self.scenes.setdefault(key, []).append(res)
            self.files[key] = path.name

    def runs(self, params: RunParams) -> list[RunResult]:
        """The committed runs of the scene of ``params``, sorted by c0."""
        runs = self.scenes.get(scene_key(params))
        if not runs:
            raise InputError(f"replay: no committed runs of this scene ({params.kernel}, N = {params.N}, "
                             f"re = {params.re}, alpha = {params.alpha:g})")
        return runs

    def __call__(self, params: RunParams, *, build_dir=None, initial_state=None, return_state: bool = False):
        if initial_state is not None:
            raise InputError("replay: runs from another run's state (--warm-start) were not committed")
        key = scene_key(params)
        same = lambda r: abs(r.c0 / params.c0 - 1) <= SAME_C0  # noqa: E731
        stopped = next((r for r in self.stopped.get(key, []) if same(r)), None)
        if stopped is not None and not any(same(r) for r in self.scenes.get(key, [])):
            # the committed run at this c0 was stopped early (its window compaction passed the
            # largest tolerance): it fails every tolerance it was stopped for, as it did then
            res = dataclasses.replace(stopped, params=params, details={
                **stopped.details, "replay": {"interpolated": False, "source": self.files[key]}})
            return (res, {}) if return_state else res
        runs = self.runs(params)
        c0s = [r.c0 for r in runs]
        i = bisect.bisect_left(c0s, params.c0 * (1 - SAME_C0))
        if i < len(runs) and abs(runs[i].c0 / params.c0 - 1) <= SAME_C0:
            hit = runs[i]
            # the compile (in the first run of a committed session) is the runner's to model, once
            wall = hit.wall_time_s - (hit.compile_time_s if math.isfinite(hit.compile_time_s) else 0.0)
            res = dataclasses.replace(hit, params=params, wall_time_s=wall, details={
                **hit.details, "replay": {"interpolated": False, "source": self.files[scene_key(params)]}})
        elif 0 < i < len(runs):
            res = self._between(params, runs[i - 1], runs[i])
        else:
            raise InputError(f"replay: c0 = {params.c0:.4g} U lies outside the committed runs "
                             f"[{c0s[0]:.4g}, {c0s[-1]:.4g}] U of this scene")
        res = _stopped(res)
        return (res, {}) if return_state else res

    def _between(self, params: RunParams, a: RunResult, b: RunResult) -> RunResult:
        w = math.log(params.c0 / a.c0) / math.log(b.c0 / a.c0)
        vals = {f: _interp(getattr(a, f), getattr(b, f), w) for f in _INTERPOLATED}
        per = tuple(_interp(x, y, w) for x, y in zip(a.eps_max_by_period, b.eps_max_by_period))
        nu = a.details.get("nu")
        ts = time_step(params.c0, 1.0, params.k, nu)
        t_settle = _interp(a.t_settle, b.t_settle, w)
        t_end = t_settle + (a.t_end - a.t_settle)
        steps = int(math.ceil(t_end / ts.dt))
        per_step = _interp(a.run_time_s / max(a.steps, 1), b.run_time_s / max(b.steps, 1), w)
        return dataclasses.replace(
            a, params=params, stable=a.stable and b.stable, truncated=a.truncated or b.truncated,
            eps_max_by_period=per, dt=t_end / steps, dt_cfl=ts.dt_cfl, dt_visc=ts.dt_visc, dt_limit=ts.limit,
            steps=steps, steps_per_time=1.0 / ts.dt, t_settle=t_settle, t_end=t_end,
            run_time_s=per_step * steps, compile_time_s=0.0, wall_time_s=per_step * steps,
            details={"ncols": a.details.get("ncols"), "nu": nu,
                     "replay": {"interpolated": True, "between": [a.c0, b.c0], "source": self.files[scene_key(params)]}},
            **vals)


def _interp(x: float, y: float, w: float) -> float:
    if not (math.isfinite(x) and math.isfinite(y)):
        return math.nan
    if x > 0 and y > 0:
        return math.exp((1 - w) * math.log(x) + w * math.log(y))
    return (1 - w) * x + w * y


def _stopped(res: RunResult) -> RunResult:
    """``res`` cut where ``stop_eps`` would have stopped it (the end of the first period
    whose maximum exceeds the threshold)."""
    p = res.params
    if p.stop_eps is None or not res.stable or res.truncated:
        return res
    thr = p.stop_eps if p.stop_reference == "rho0" else (1 + p.stop_eps) * (1 + res.eps_lattice) - 1
    per = [x for x in res.eps_max_by_period]
    k = next((i for i, x in enumerate(per) if math.isfinite(x) and x > thr), None)
    if k is None:
        return res
    t = min(res.t_end, res.t_settle + (k + 1) * res.T)
    frac = (t / res.t_end) if res.t_end > 0 else 1.0
    steps = int(math.ceil(res.steps * frac))
    # the engine stops at the first sample above the threshold, so it records a max just
    # above it, not the period's max; the stop time here is the end of that period (the
    # committed runs do not say when within it), so the steps are an upper bound
    eps = math.nextafter(thr, math.inf)
    return dataclasses.replace(
        res, steps=steps, wall_time_s=res.wall_time_s * frac, run_time_s=res.run_time_s * frac,
        eps_max=eps, eps_max_rest=(1 + eps) / (1 + res.eps_lattice) - 1, eps_max_by_period=tuple(per[:k + 1]),
        stopped_early={"t": t, "reason": "eps", "eps_max": eps, "threshold": p.stop_eps,
                       "reference": p.stop_reference, "replayed": "end of the first period above the threshold"})


def committed_answer(case, runs, eps_tol: float):
    """The cheapest c0 the committed ``runs`` of a scene give for ``eps_tol`` under tune's
    rules: ``("c0x", c0x)`` where both committed runs around the plateau's top pass (any
    c0 below it costs the same), else ``("bracket", lo, hi)``: the lowest passing run above
    c0x (or overall, without a plateau) and the failing run below it (None at the bottom),
    or ``("none",)``."""
    ok = lambda r: case.passes(r, eps_tol)  # noqa: E731
    runs = sorted(runs, key=lambda r: r.c0)
    c0x = case.c0x
    start = 0.0
    if c0x is not None and runs[0].c0 <= c0x <= runs[-1].c0:
        below = max((r for r in runs if r.c0 <= c0x), key=lambda r: r.c0)
        above = min((r for r in runs if r.c0 > c0x), key=lambda r: r.c0)
        if ok(below) and ok(above):
            return ("c0x", c0x)
        start = c0x
    prev = None
    for r in runs:
        if r.c0 > start * (1 + SAME_C0) and ok(r):
            return ("bracket", None if prev is None else prev.c0, r.c0)
        prev = r
    return ("none",)


def agrees(case, runs, verdict) -> bool:
    """Whether a tune verdict's cheapest c0 is the committed answer (:func:`committed_answer`)
    to the search's precision: c0x (or a plateau c0 of the same cost); or a passing c0 above
    the committed failing run and at most ``rel_tol`` above the committed passing one; or
    none where the committed runs have none."""
    want = committed_answer(case, runs, verdict.eps_tol)
    got = verdict.cheapest
    if want[0] == "none":
        return got is None
    if got is None:
        return False
    if want[0] == "c0x":
        nu = case.viscosity[0]
        same = time_step(got.c0, 1.0, case.h, nu).dt == time_step(want[1], 1.0, case.h, nu).dt
        return got.c0 <= want[1] * (1 + SAME_C0) and same
    _, lo, hi = want
    return (lo is None or got.c0 > lo * (1 + SAME_C0)) and got.c0 <= hi * (1 + case.rel_tol)
