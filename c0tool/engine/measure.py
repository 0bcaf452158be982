"""What a run measures over its window, accumulated step by step (numpy only).

Per sample (every step with t >= t_settle) :class:`WindowMeasure` takes the fluid's
density, velocity and y, and keeps, for the interior particles,

* eps = rho/rho0 - 1: its max, min and mean, and the max in each whole period T
  of the window (``eps_max_by_period``: saturation or growth is read off it);
* the compaction |eps|: its max (with the time it occurred) and mean;
* each particle's own max of eps over the window, whose 99th percentile over the interior
  particles (``eps_p99``) says whether the max is set by a few particles (a disordered
  start) or by the whole layer;
* eps_rest = rho/rho_rest - 1 against the rest lattice's density rho_rest =
  rho0 (1 + eps_lattice): since rho_rest is one constant, its max follows from eps's;

and, for all fluid particles, the window-mean velocity, from which :meth:`summary`
gives the relative L2 error against u = U (1 - y^2/B^2) (7), the flow-rate ratio and
a least-squares fit of the no-slip line. Every ratio is in units of the inputs.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WindowMeasure", "profile_error"]


def profile_error(u: np.ndarray, y: np.ndarray, B: float, U: float) -> tuple[float, float, float]:
    """(relative L2 error, max |error| / U, flow-rate ratio) of u(y) against (7).

    >>> y = np.array([-0.5, 0.0, 0.5]); u = 1 - y**2
    >>> profile_error(u, y, 1.0, 1.0)
    (0.0, 0.0, 1.0)
    """
    ue = U * (1.0 - (y / B) ** 2)
    return (float(np.sqrt(np.sum((u - ue) ** 2) / np.sum(ue**2))),
            float(np.max(np.abs(u - ue)) / U),
            float(np.sum(u) / np.sum(ue)))


class WindowMeasure:
    """Accumulators over the measurement window [t_settle, t_end] (one sample per step)."""

    def __init__(self, interior: np.ndarray, *, rho0: float, eps_lattice: float,
                 t_settle: float, T: float, n_periods: int, B: float, U: float):
        self.interior = np.asarray(interior, bool)
        self.n_int = int(self.interior.sum())
        self.rho0, self.eps_lattice = rho0, eps_lattice
        self.t_settle, self.T, self.B, self.U = t_settle, T, B, U
        self.n_periods = max(int(n_periods), 0)
        self.by_period = np.full(self.n_periods, -np.inf)
        self.n = 0
        self.abs_max, self.t_abs_max, self.abs_sum = -1.0, math.nan, 0.0
        self.max, self.t_max, self.min, self.sum = -np.inf, math.nan, np.inf, 0.0
        self.u_sum = self.y_sum = None
        self.per_particle = None  # each interior particle's max of eps over the window
        self.q_first = self.q_last = math.nan

    def add(self, t: float, rho: np.ndarray, u: np.ndarray, y: np.ndarray) -> bool:
        """Take one sample; False (and nothing taken) if it is not finite: the run blew up."""
        if not (np.all(np.isfinite(rho)) and np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
            return False
        eps = rho[self.interior] / self.rho0 - 1.0
        a = np.abs(eps)
        amax, emax = float(a.max()), float(eps.max())
        if amax > self.abs_max:
            self.abs_max, self.t_abs_max = amax, t
        if emax > self.max:
            self.max, self.t_max = emax, t
        self.abs_sum += float(a.sum())
        self.per_particle = eps.copy() if self.per_particle is None else np.maximum(self.per_particle, eps)
        self.min = min(self.min, float(eps.min()))
        self.sum += float(eps.sum())
        if self.n_periods:
            i = min(int((t - self.t_settle) / self.T), self.n_periods - 1)
            self.by_period[i] = max(self.by_period[i], emax)
        if self.u_sum is None:
            self.u_sum, self.y_sum = np.zeros_like(u, dtype=float), np.zeros_like(y, dtype=float)
        self.u_sum += u
        self.y_sum += y
        q = float(np.sum(u) / np.sum(self.U * (1.0 - (y / self.B) ** 2)))
        if self.n == 0:
            self.q_first = q
        self.q_last = q
        self.n += 1
        return True

    def u_err_so_far(self) -> float:
        """The relative L2 error against (7) of the mean velocity of the samples so far
        (what :meth:`summary` reports as ``u_err_l2`` if the window ended now)."""
        if self.n == 0:
            return math.nan
        return profile_error(self.u_sum / self.n, self.y_sum / self.n, self.B, self.U)[0]

    def eps_rest(self, eps: float) -> float:
        """rho/rho_rest - 1 for a given rho/rho0 - 1 (rho_rest = rho0 (1 + eps_lattice))."""
        return (1.0 + eps) / (1.0 + self.eps_lattice) - 1.0

    def summary(self) -> dict:
        """The window's numbers (NaN where nothing was sampled)."""
        nan = math.nan
        if self.n == 0:
            return dict(eps_max=nan, eps_max_rest=nan, eps_p99=nan, eps_min=nan, eps_mean=nan,
                        compaction_max=nan, compaction_mean=nan, eps_max_by_period=(),
                        u_err_l2=nan, u_err_max=nan, flow_rate_ratio=nan, flow_rate_drift=nan,
                        details={"n_samples": 0})
        u, y = self.u_sum / self.n, self.y_sum / self.n
        l2, mx, q = profile_error(u, y, self.B, self.U)
        l2_i, mx_i, _ = profile_error(u[self.interior], y[self.interior], self.B, self.U)
        ym, um = y[self.interior], u[self.interior]
        (fa, fb), *_ = np.linalg.lstsq(np.vstack([np.ones_like(ym), -ym**2]).T, um, rcond=None)
        b_eff = float(math.sqrt(fa / fb)) if fa > 0 and fb > 0 else nan
        cum = np.maximum.accumulate(self.by_period) if self.n_periods else np.array([])
        growth = float(cum[-1] - cum[-2]) if cum.size >= 2 and np.all(np.isfinite(cum[-2:])) else nan
        return dict(
            eps_max=self.max, eps_max_rest=self.eps_rest(self.max),
            eps_p99=float(np.percentile(self.per_particle, 99)), eps_min=self.min,
            eps_mean=self.sum / (self.n * self.n_int),
            compaction_max=self.abs_max, compaction_mean=self.abs_sum / (self.n * self.n_int),
            eps_max_by_period=tuple(float(v) if np.isfinite(v) else nan for v in self.by_period),
            u_err_l2=l2, u_err_max=mx, flow_rate_ratio=q, flow_rate_drift=self.q_last - self.q_first,
            details={
                "n_samples": self.n,
                "t_eps_max": self.t_max,
                # how much the running max of eps rose in the last whole period: ~0 saturated
                "eps_growth_last_period": growth,
                "t_compaction_max": self.t_abs_max,
                "u_err_l2_interior": l2_i,
                "u_err_max_interior": mx_i,
                "profile_fit": {"u_max": float(fa), "B_eff": b_eff, "B_eff_over_B": b_eff / self.B,
                                "what": "window-mean u of the interior fitted by"
                                        " u_max (1 - y^2/B_eff^2)"},
            },
        )
