"""The paper's c0 beside the c0 rules practitioners use, each with its time step and cost.

For one tolerance eps0 (the allowed relative density change) three numbers compete:

* ``paper``: the c0 of the paper's criterion F_A = F_B (34), from :func:`c0tool.core.solve.solve`;
* ``rule_10U``: the rule of thumb c0 = 10 U generalised to the tolerance,
  c0 = U / sqrt(eps0) (:func:`c0tool.core.criteria.rule_10U`; 10 U at eps0 = 0.01);
* ``morris1997``: Morris, Fox & Zhu (1997), c0^2 = max(U^2, nu U / L, F L) / eps0 with
  L = B (the half width) and F = p (the driving force per unit mass)
  (:func:`c0tool.core.criteria.morris1997`).

Each gets the real time step dt = min(0.25 h/(c0 + U), 0.125 h^2/nu)
(:func:`c0tool.core.timestep.time_step`, with the limit that binds), its steps per period
T = d N^2 / U, and its steps relative to ``rule_10U`` (the rule most users pick), so
that 0.1 means a tenth of the steps for the same simulated time. None of these says
whether the c0 meets the tolerance in a running simulation: only the engine does
(``c0tool tune``).

Units: c0, U in the units of U (any velocity unit; d cancels from kappa = c0/U), dt in
the units of h/U.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .criteria import CRITERIA, TITLES, morris1997, rule_10U
from .timestep import time_step

__all__ = ["Criterion", "CRITERIA", "criteria", "warnings"]

#: each particle mass (:data:`c0tool.core.lattice.MASS_CHOICES`) in words
_MASS_WORDS = {"rho0": "the mass of (11)", "lattice": "the lattice mass"}


@dataclass(frozen=True)
class Criterion:
    """One c0 rule evaluated for a problem (``None`` fields: the rule asks for no c0).

    ``steps_vs_10U`` is dt(rule_10U) / dt(this c0): the steps this c0 takes for a given
    simulated time, relative to the 10 U rule for the same eps0.
    """

    name: str
    title: str
    c0: float | None
    c0_over_U: float | None
    dt: float | None
    dt_limit: str | None
    steps_per_period: float | None
    steps_vs_10U: float | None


def criteria(c0_paper: float | None, *, U: float, eps0: float, nu: float, p: float, B: float, h: float,
             T: float) -> dict[str, Criterion]:
    """The three criteria for one problem, keyed by name (see the module docstring).

    Parameters
    ----------
    c0_paper : float or None
        The paper's c0 (None when the paper's criterion asks for no c0 > 0).
    U, eps0, nu, p, B, h, T : float
        Centre-line velocity, tolerance, kinematic viscosity, driving force per unit
        mass, half width, smoothing length and period of the problem.

    Examples
    --------
    >>> c = criteria(0.5, U=1.0, eps0=0.01, nu=0.01, p=0.02, B=1.0, h=1.0, T=100.0)
    >>> c["rule_10U"].c0, c["rule_10U"].dt_limit, round(c["paper"].steps_vs_10U, 4)
    (10.0, 'cfl', 0.1364)
    """
    c0s = {"paper": c0_paper, "rule_10U": rule_10U(U, eps0), "morris1997": morris1997(U, nu, B, p, eps0)}
    dt_10U = time_step(c0s["rule_10U"], U, h, nu).dt
    out = {}
    for name, c0 in c0s.items():
        if c0 is None:
            out[name] = Criterion(name, TITLES[name], None, None, None, None, None, None)
            continue
        ts = time_step(c0, U, h, nu)
        out[name] = Criterion(name, TITLES[name], c0, c0 / U, ts.dt, ts.limit, T / ts.dt, dt_10U / ts.dt)
    return out


def warnings(c0_paper: float | None, *, U: float, eps0: float, eps_kinematic: float,
             eps0_given: bool = True, mass: str = "rho0") -> list[str]:
    """What a user must know before taking the paper's c0: one line each, [] when nothing.

    * c0 < U: the model flow is supersonic (Mach U/c0 > 1);
    * eps0 not above the layer's own kinematic compaction (the largest eps_rho over a
      period when the lattice moves exactly as the ideal flow): that is the c0 -> infinity
      limit of the paper's lattice, so no c0 can meet such a tolerance there (a running
      simulation's particles relax from the lattice, which the engine measures). ``mass`` is the
      particle mass ``eps_kinematic`` was computed with (``rho0``: the paper's (11);
      ``lattice``: the rest lattice sums to rho0), named in the line.

    >>> warnings(0.5, U=1.0, eps0=0.01, eps_kinematic=0.001)[0][:31]
    "the paper's c0 = 0.5 U is below"
    >>> warnings(20.0, U=1.0, eps0=0.01, eps_kinematic=0.001)
    []
    """
    out = []
    if c0_paper is not None and c0_paper < U:
        out.append(
            f"the paper's c0 = {c0_paper / U:.3g} U is below the flow speed U (Mach {U / c0_paper:.3g}): the model flow is "
            "supersonic. The paper's criterion compares two fixed lattice arrangements and does not bound the "
            "compaction of a running simulation; measure this c0 with c0tool tune (or c0tool verify) before "
            "using it."
        )
    if math.isfinite(eps_kinematic) and eps0 <= eps_kinematic * (1 + 1e-12):
        what = "the default eps0 is" if not eps0_given else f"eps0 = {eps0:.4g} is not above"
        out.append(
            f"{what} the layer's own kinematic compaction {eps_kinematic:.4g} (max eps_rho over T when the "
            f"lattice moves exactly as the ideal flow, with {_MASS_WORDS[mass]}): that is the c0 -> infinity "
            "limit, so no c0 can meet this tolerance on the paper's lattice and the paper's criterion has none for it; "
            "a running simulation whose density is a kernel summation (the paper's; not PySPH's WCSPHScheme, whose "
            "density follows the continuity equation) meets it only where its particles relax from the lattice, which "
            "the engine measures" + (" (or use the lattice mass, --mass lattice)" if mass == "rho0" else "") + "."
        )
    return out
