"""The time step of a weakly compressible SPH run: the smaller of the acoustic and viscous limits.

Every cost figure in c0tool (solve, table, report, verify, tune) uses this rule and
names the limit that binds, because a lower c0 saves nothing once the viscous limit
does:

.. math::

    \\Delta t = \\min\\left(C_{CFL} \\frac{h}{c_0 + U},\\; C_\\nu \\frac{h^2}{\\nu}\\right),
    \\qquad C_{CFL} = 0.25,\\; C_\\nu = 0.125

(Morris, Fox & Zhu 1997, eqs. 17-18; Monaghan 1992). Units: any consistent set;
``dt`` has the units of ``h / U``.

The two limits are equal at c0 + U = (C_CFL / C_nu) nu / h = 2 nu / h, so every c0 up to

.. math::

    c_{0x} = 2 \\frac{\\nu}{h} - U

costs the same step (the viscous limit binds below it); above c0x the step falls as
1/(c0 + U). Where c0x <= 0 the CFL limit binds for every c0 > 0
(:func:`viscous_crossover`). This follows from the rule alone, for any scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["CFL", "VISCOUS", "RE_H_PLATEAU", "TIED", "TimeStep", "time_step", "binding", "viscous_crossover",
           "crossover_over_U"]

#: the CFL number of the acoustic limit dt = CFL h / (c0 + U)
CFL = 0.25
#: the coefficient of the viscous limit dt = VISCOUS h^2 / nu
VISCOUS = 0.125
#: the cell Reynolds number Re_h = U h / nu at which c0x = 0: below it the viscous limit
#: binds for every c0 up to c0x > 0 (a plateau of equal cost), at and above it for none
RE_H_PLATEAU = CFL / VISCOUS
#: the binding limit's name where both limits give the same step (at c0x); a step's own
#: ``limit`` counts that tie as ``"cfl"``
TIED = "viscous = cfl"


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


def binding(dt_cfl: float | None, dt_visc: float | None, limit: str) -> str:
    """The limit that binds, ``limit``, or :data:`TIED` where the two limits are equal (to
    1e-9): a c0 at c0x lies at the end of the viscous plateau, not past it.

    >>> binding(0.5, 0.5, "cfl"), binding(0.4, 0.5, "cfl")
    ('viscous = cfl', 'cfl')
    """
    if dt_cfl and dt_visc and math.isclose(dt_cfl, dt_visc, rel_tol=1e-9):
        return TIED
    return limit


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


def viscous_crossover(U: float, h: float, nu: float | None, signed: bool = False) -> float | None:
    """c0x = (C_CFL / C_nu) nu / h - U = 2 nu / h - U: the largest c0 whose step is the viscous limit's.

    Every c0 in (0, c0x] takes the same step 0.125 h^2/nu, so within that range a larger
    c0 costs no extra steps (at c0x the two limits are equal, a tie counts as ``"cfl"``).

    Parameters
    ----------
    U : float
        Largest flow speed.
    h : float
        Smoothing length.
    nu : float or None
        Kinematic viscosity; ``None`` or 0: inviscid, no viscous limit.
    signed : bool
        Return 2 nu/h - U even where it is not positive (to print how far below 0 it is).

    Returns
    -------
    float or None
        c0x in the units of U, or None where the CFL limit binds for every c0 > 0
        (c0x <= 0 unless ``signed``, or no viscosity).

    Examples
    --------
    >>> round(viscous_crossover(1.0, 1.0, 1.0), 12)   # 2 nu/h - U
    1.0
    >>> time_step(0.999, 1.0, 1.0, 1.0).limit, time_step(1.001, 1.0, 1.0, 1.0).limit
    ('viscous', 'cfl')
    >>> viscous_crossover(1.0, 1.0, 0.1) is None      # 2 nu/h < U: the CFL limit always binds
    True
    """
    if not nu:
        return None
    c0x = CFL / VISCOUS * nu / h - U
    return c0x if c0x > 0 or signed else None


def crossover_over_U(Re_h: float, signed: bool = False) -> float | None:
    """c0x / U = (C_CFL / C_nu) / Re_h - 1 = 2 / Re_h - 1: :func:`viscous_crossover` in the
    scene's dimensionless variable, the cell Reynolds number Re_h = U h / nu.

    >>> crossover_over_U(1.0), crossover_over_U(4.0) is None, crossover_over_U(4.0, signed=True)
    (1.0, True, -0.5)
    """
    return viscous_crossover(1.0, 1.0, 1.0 / Re_h, signed=signed)
