"""The channel of plane Poiseuille flow: its width, viscosity, Reynolds number and period.

N fluid rows on each side of the centre line on the triangular lattice of spacing d give
the half width B = N sqrt(3)/2 d. The Reynolds number is Re = U B / nu, with U the
centre-line velocity, and the driving force per unit mass that holds the steady profile
(7) is p = 2 nu U / B^2 (9). The period of the lattice's relative motion is
T = d N^2 / U (19). Every layer takes these relations from here, so that each is written
once.

>>> B = half_width(16)
>>> round(B, 4), round(reynolds(viscosity(10.0, 16), 16), 12)
(13.8564, 10.0)
"""

from __future__ import annotations

from .lattice import SQRT3_2, period

__all__ = ["half_width", "viscosity", "reynolds", "cell_reynolds", "driving_force_of", "period"]


def half_width(N: int, d: float = 1.0) -> float:
    """B = N sqrt(3)/2 d: the wall row N lies on y = B."""
    return N * SQRT3_2 * d


def viscosity(re: float, N: int, d: float = 1.0, U: float = 1.0) -> float:
    """nu = U B / Re."""
    return U * half_width(N, d) / re


def reynolds(nu: float, N: int, d: float = 1.0, U: float = 1.0) -> float:
    """Re = U B / nu."""
    return U * half_width(N, d) / nu


def cell_reynolds(nu: float, k: float = 1.0, d: float = 1.0, U: float = 1.0) -> float:
    """Re_h = U h / nu with h = k d: the Reynolds number of one smoothing length. The viscous
    time-step limit binds up to c0x = 2 nu/h - U, so below Re_h = 2 (c0x > 0)."""
    return U * k * d / nu


def driving_force_of(nu: float, N: int, d: float = 1.0, U: float = 1.0) -> float:
    """p = 2 nu U / B^2 (9): the body force per unit mass of the steady profile (7)."""
    B = half_width(N, d)
    return 2 * nu * U / (B * B)
