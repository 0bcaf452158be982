"""A fake engine: a cheap analytic stand-in for one PySPH run, for tests and demos of ``tune``.

:class:`FakeEngine` has the engine's signature, ``engine(params, *, build_dir=None,
initial_state=None, return_state=False) -> RunResult``, and answers in microseconds with
a response shaped like the measured one (``c0tool verify``, monaghan, N = 16, Re = 100):
max eps is not monotone in c0 (a band near 0.2-2 U compresses far more than either end)
and the velocity error grows with c0 (the artificial viscosity alpha c0 h). The cost is
the real rule (:func:`c0tool.core.timestep.time_step`), so the viscous limit binds at small c0
when nu is large. Nothing here is a measurement of SPH.

``c0tool tune`` uses it instead of PySPH when the environment variable
``C0TOOL_TUNE_ENGINE`` is ``fake`` (see :func:`c0tool.engine.tune.engine_from_env`);
``C0TOOL_FAKE_DELAY`` (seconds) makes each fake run sleep, so that a test can kill a
tune in the middle of its scan.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..core.channel import period, viscosity
from ..core.timestep import time_step
from .spec import RunParams, RunResult

__all__ = ["MONAGHAN_RE100", "FakeEngine", "run", "SUPPORTS_INITIAL_STATE"]

#: (c0/U, max eps) measured by ``c0tool verify`` for monaghan, N = 16, Re = 100, alpha 0.1
#: over one period (the issue's coarse scan); the fake interpolates it in log-log
MONAGHAN_RE100 = ((0.03, 0.035), (0.08, 0.016), (0.17, 0.095), (0.37, 0.49), (1.9, 0.053),
                  (2.9, 0.027), (4.0, 0.0104), (4.4, 0.0079), (10.0, 0.0016))

SUPPORTS_INITIAL_STATE = True


@dataclass(frozen=True)
class FakeEngine:
    """max eps(c0) by log-log interpolation of ``table``; u_err = u0 + u1 alpha c0.

    Below the table the response is held at its first value, above it falls as
    (U/c0)^2 (a weakly compressible flow's Ma^2). Runs with c0 < ``unstable_below``
    come back unstable (NaN measurements), like a run that blew up. ``delay`` seconds
    of sleep per run (default: ``C0TOOL_FAKE_DELAY`` or 0).
    """

    table: tuple = MONAGHAN_RE100
    u0: float = 0.01
    u1: float = 0.26
    unstable_below: float = 0.0
    delay: Optional[float] = None

    _stop = staticmethod(lambda *a: _fake_stop(*a))

    def eps_max(self, c0: float) -> float:
        xs = np.log([c for c, _ in self.table])
        ys = np.log([e for _, e in self.table])
        x = math.log(c0)
        if x > xs[-1]:
            return float(math.exp(ys[-1] - 2.0 * (x - xs[-1])))
        return float(math.exp(np.interp(x, xs, ys)))

    def __call__(self, params: RunParams, *, build_dir=None, initial_state=None,
                 return_state: bool = False) -> RunResult:
        delay = self.delay if self.delay is not None else float(os.environ.get("C0TOOL_FAKE_DELAY", "0") or 0)
        if delay:
            time.sleep(delay)
        c0 = float(params.c0)
        nu = params.nu if params.nu is not None else viscosity(params.re, params.N)
        ts = time_step(c0, 1.0, params.k, nu)
        T = period(params.N)
        # a stand-in for the engine's settling rule: shorter from a settled state
        t_settle = params.t_settle if params.t_settle is not None else (0.05 if initial_state else 0.1) * T
        t_end = t_settle + params.window_periods * T
        steps = int(math.ceil(t_end / ts.dt))
        stable = c0 >= self.unstable_below
        eps_lat = -0.0041
        if stable:
            eps = self.eps_max(c0) * (1.0 + 0.1 * params.jitter)
            u_err = self.u0 + self.u1 * params.alpha * c0
        else:
            eps = u_err = math.nan
        details = {"engine": "c0tool.engine.fake.FakeEngine", "ncols": params.ncols or 5, "nu": nu,
                   "restart": initial_state is not None}
        stopped = self._stop(params, eps, eps_lat, u_err, t_settle, t_end) if stable else None
        if stopped is not None:  # the stand-in of pysph_run's early stop: the window ends at t
            steps = int(math.ceil(stopped["t"] / ts.dt))
        result = RunResult(
            params=params, stable=stable, truncated=False,
            eps_max=eps, eps_max_rest=(1.0 + eps) / (1.0 + eps_lat) - 1.0, eps_p99=0.9 * eps,
            eps_min=eps_lat, eps_mean=0.5 * eps, compaction_max=eps, compaction_mean=0.5 * eps,
            eps_lattice=eps_lat, eps_max_by_period=(eps,), u_err_l2=u_err, u_err_max=1.5 * u_err,
            flow_rate_ratio=1.0 - u_err, flow_rate_drift=0.0,
            dt=t_end / steps, dt_cfl=ts.dt_cfl, dt_visc=ts.dt_visc, dt_limit=ts.limit,
            steps=steps, steps_per_time=ts.steps_per_time(), T=T, t_settle=t_settle, t_end=t_end,
            wall_time_s=delay, compile_time_s=0.0, run_time_s=delay, details=details,
            stopped_early=stopped,
        )
        if not return_state:
            return result
        return result, {"fluid": {"c0": np.array([c0]), "steps": np.array([steps])}}


def _fake_stop(params: RunParams, eps: float, eps_lat: float, u_err: float, t_settle: float, t_end: float):
    """Where :func:`c0tool.engine.pysph_run.stop_rule` would stop a fake run: the fake's
    eps is reached a quarter into the window; its u error is constant, so the bound
    (2 f - 1) u_err passes the threshold at f = (1 + tol/u_err)/2."""
    window = t_end - t_settle
    if params.stop_eps is not None:
        e = eps if params.stop_reference == "rho0" else (1.0 + eps) / (1.0 + eps_lat) - 1.0
        if e > params.stop_eps:
            return {"t": t_settle + 0.25 * window, "reason": "eps", "eps_max": eps,
                    "threshold": params.stop_eps, "reference": params.stop_reference}
    if params.stop_u_err is not None and u_err > params.stop_u_err:
        f = max(0.5, 0.5 * (1.0 + params.stop_u_err / u_err) + 1e-9)
        return {"t": t_settle + f * window, "reason": "u_err", "u_err_bound": (2 * f - 1) * u_err,
                "threshold": params.stop_u_err}
    return None


#: the default fake engine (the one ``C0TOOL_TUNE_ENGINE=fake`` selects)
run = FakeEngine()
