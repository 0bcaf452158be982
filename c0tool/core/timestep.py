"""The time step of a weakly compressible SPH run: the smaller of the acoustic and viscous limits.

Every cost figure in c0tool (solve, table, report, verify, tune) uses this rule and
names the limit that binds, because a lower c0 saves nothing once the viscous limit
does:

.. math::

    \\Delta t = \\min\\left(C_{CFL} \\frac{h}{c_0 + U},\\; C_\\nu \\frac{h^2}{\\nu}\\right),
    \\qquad C_{CFL} = 0.25,\\; C_\\nu = 0.125

(Morris, Fox & Zhu 1997, eqs. 17-18; Monaghan 1992). Units: any consistent set;
``dt`` has the units of ``h / U``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["CFL", "VISCOUS", "TimeStep", "time_step", "plateau_end"]

#: the CFL number of the acoustic limit dt = CFL h / (c0 + U)
CFL = 0.25
#: the coefficient of the viscous limit dt = VISCOUS h^2 / nu
VISCOUS = 0.125


@dataclass(frozen=True)
class TimeStep:
    """The step and both limits; ``limit`` is ``"cfl"`` or ``"viscous"`` (the one that binds)."""

    dt: float
    dt_cfl: float
    dt_visc: float
    limit: str

    def steps_per_time(self) -> float:
        """Steps per unit simulated time, 1/dt: the cost of a run of fixed length."""
        return 1.0 / self.dt


def time_step(c0: float, U: float, h: float, nu: float | None) -> TimeStep:
    """The real time-step rule, dt = min(CFL h/(c0 + U), 0.125 h^2/nu).

    Parameters
    ----------
    c0 : float
        Model sound speed (units of U).
    U : float
        Largest flow speed.
    h : float
        Smoothing length.
    nu : float or None
        Kinematic viscosity; ``None`` or 0 means inviscid (no viscous limit).

    Returns
    -------
    TimeStep
        ``dt`` and both limits; ties count as ``"cfl"``.

    Examples
    --------
    >>> ts = time_step(10.0, 1.0, 1.0, 0.01)
    >>> round(ts.dt, 6), ts.limit
    (0.022727, 'cfl')
    >>> time_step(10.0, 1.0, 1.0, 10.0).limit
    'viscous'
    """
    dt_cfl = CFL * h / (c0 + U)
    dt_visc = VISCOUS * h * h / nu if nu else math.inf
    if dt_visc < dt_cfl:
        return TimeStep(dt_visc, dt_cfl, dt_visc, "viscous")
    return TimeStep(dt_cfl, dt_cfl, dt_visc, "cfl")


def plateau_end(U: float, h: float, nu: float | None) -> float | None:
    """c0x: the largest c0 at which the viscous limit still binds, or None if it never does.

    Where CFL h/(c0 + U) = VISCOUS h^2/nu, i.e. c0x = (CFL/VISCOUS) nu/h - U = 2 nu/h - U.
    Every c0 <= c0x takes the same step (the viscous one), so up to c0x a larger c0 costs
    nothing; above it the step shrinks as 1/(c0 + U). None where c0x <= 0 (the acoustic
    limit binds for every c0 > 0) or the flow is inviscid.

    Examples
    --------
    >>> round(plateau_end(1.0, 1.0, 16 * 0.8660254037844386 / 10), 4)   # N = 16, Re = 10, h = d
    1.7713
    >>> plateau_end(1.0, 1.0, 10 * 0.8660254037844386 / 100) is None    # N = 10, Re = 100
    True
    """
    if not nu:
        return None
    c0x = CFL / VISCOUS * nu / h - U
    return c0x if c0x > 0 else None
