"""The c0 rules practitioners use today, generalised to a density tolerance.

For a tolerance delta on the relative density variation (|rho/rho0 - 1| ~ Ma^2 =
(U/c0)^2 for a weakly compressible flow):

* the rule of thumb c0 = 10 U_max (Monaghan 1994), which is delta = 1 %; in general
  c0 = U_max / sqrt(delta) (:func:`rule_10U`);
* Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214-226, eq. (19):
  c0^2 = max(U^2/delta, nu U/(L delta), F L/delta), with L a length scale of the flow
  (here the half width B) and F the body force per unit mass (here p)
  (:func:`morris1997`). SPHinXsys uses this form (c = 10 max(U, sqrt(nu U / L))).

These are pure formulas; whether a c0 meets the tolerance in a running simulation is
what the engine (``c0tool tune``) measures.
"""

from __future__ import annotations

import math

__all__ = ["CRITERIA", "TITLES", "LABELS", "SHORT_LABELS", "RULE_OF_THUMB_EPS", "rule_10U", "morris1997"]

#: the criteria c0tool sets side by side, in the order they are printed (the paper's c0
#: is computed by :mod:`c0tool.core.solve`; the two rules here)
CRITERIA = ("paper", "rule_10U", "morris1997")
#: each criterion with its formula, for tables of c0
TITLES = {
    "paper": "paper, F_A = F_B (34)",
    "rule_10U": "10 U rule, U/sqrt(eps0)",
    "morris1997": "Morris 1997, sqrt(max(U^2, nu U/B, p B)/eps0)",
}
#: each criterion's name in prose, legends and tables
LABELS = {"paper": "paper (34)", "rule_10U": "10 U rule", "morris1997": "Morris 1997"}
#: each criterion's mark beside a run in a narrow table
SHORT_LABELS = {"paper": "P", "rule_10U": "10U", "morris1997": "M97"}
#: the tolerance at which the 10 U rule gives 10 U: c0 = U / sqrt(0.01)
RULE_OF_THUMB_EPS = 0.01


def rule_10U(U: float, eps0: float) -> float:
    """c0 = U / sqrt(eps0): the 10 U rule for a tolerance eps0 (10 U at eps0 = 0.01).

    >>> rule_10U(1.0, 0.01)
    10.0
    """
    return U / math.sqrt(eps0)


def morris1997(U: float, nu: float, L: float, F: float, eps0: float) -> float:
    """c0 of Morris, Fox & Zhu (1997): sqrt(max(U^2, nu U / L, F L) / eps0).

    Parameters
    ----------
    U : float
        Velocity scale (largest speed).
    nu : float
        Kinematic viscosity.
    L : float
        Length scale of the flow (the half width B of the channel).
    F : float
        Body force per unit mass (the driving force p).
    eps0 : float
        Density tolerance delta.

    Examples
    --------
    >>> round(morris1997(1.0, 0.1, 1.0, 0.2, 0.01), 6)
    10.0
    """
    return math.sqrt(max(U * U, nu * U / L, F * L) / eps0)
