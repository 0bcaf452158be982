"""The triangular lattice of the paper's plane shear flow and its rows.

Particles of size d sit on a triangular (hexagonal close-packed) lattice: row m is at
y = m dy with dy = (sqrt(3)/2) d and its x positions are (j + (m mod 2)/2) d.
Rows |m| <= N are fluid (the half channel is B = N dy wide), rows |m| > N are fixed
wall particles (u = 0).

Everything here is measured in units of d and of the period T = d N^2 / U (19), so it
does not depend on d or U. Seen from a particle in layer n, row n + l is at relative
height l dy, has relative x offset (l mod 2)/2 (mod 1, whatever n is) and moves
relative to the particle by

    du_{n+l} = u_{n+l} - u_n = -(U / N^2) l (2n + l)        (16), (17)

for fluid rows, and by -u_n = -(U / N^2) (N^2 - n^2) for wall rows. In time t it is
shifted by s = du t = c d (t / T) with the integer *frequency* c = -l (2n + l) (fluid)
or c = -(N^2 - n^2) (wall): the row repeats its arrangement |c| times per period, so
its own period is T_{n+l} = T / |c| (18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError
from .kernels import SUPPORT_RTOL

#: the particle mass: ``rho0`` (m = sqrt(3)/2 d^2 rho0, the paper's (11), so the undisturbed
#: lattice sums to rho0 (1 + eps_rho(0))) or ``lattice`` (m scaled so that it sums to
#: exactly rho0); ``solve``'s and the engine's ``--mass`` choices
#: (:func:`c0tool.core.compaction.with_mass`)
MASS_CHOICES = ("rho0", "lattice")

SQRT3_2 = math.sqrt(3.0) / 2.0


@dataclass(frozen=True)
class Row:
    """Row n + l seen from a particle of layer n (lengths in units of d).

    Attributes
    ----------
    l : int
        Row index relative to the particle's row.
    y2 : float
        (y / d)^2 = (3/4) l^2, exact in binary floating point.
    offset : float
        x offset of the row's particles, 0 or 1/2 (units of d).
    wall : bool
        True for a wall row (|n + l| > N), fixed with u = 0.
    freq : int
        Shift of the row per period T in units of d (s = freq * d * t/T).
    """

    l: int
    y2: float
    offset: float
    wall: bool
    freq: int


#: the support H = R k (units of d) must lie in this range: below it the self term
#: sigma / k^2 overflows (and no neighbour is left long before), above it a particle has
#: more than ~pi 2500 neighbours per arrangement and the row sums run out of memory and time
SUPPORT_RANGE = (1e-3, 50.0)


def support_radius(R: float, k: float) -> float:
    """H / d = R k: the kernel support in units of the particle size (h = k d)."""
    H = R * k
    lo, hi = SUPPORT_RANGE
    if not lo <= H <= hi:
        raise InputError(
            f"the kernel support H = R k = {H:.3g} d is outside {lo:g} d <= H <= {hi:g} d: "
            f"choose --k between {lo / R:.3g} and {hi / R:.3g} (R = {R:g})"
        )
    return H


def row_reach(H: float) -> int:
    """The largest |l| whose row can hold a neighbour within r <= H (units of d)."""
    lmax = int(math.floor(H / SQRT3_2)) + 1
    while lmax > 0 and 0.75 * lmax * lmax > H * H * (1 + 2 * SUPPORT_RTOL):
        lmax -= 1
    return lmax


def row_frequency(n: int, l: int, N: int) -> int:
    """Integer shift per period of row n + l relative to layer n, see (16)-(19)."""
    if abs(n + l) > N:
        return -(N * N - n * n)
    return -l * (2 * n + l)


def layer_rows(n: int, N: int, H: float) -> list[Row]:
    """The rows within the support H (units of d) of a particle in layer n."""
    check_layer(n, N)
    lmax = row_reach(H)
    return [
        Row(l=l, y2=0.75 * l * l, offset=0.5 * (l % 2), wall=abs(n + l) > N, freq=row_frequency(n, l, N))
        for l in range(-lmax, lmax + 1)
    ]


def is_interior(n: int, N: int, H: float) -> bool:
    """True when the support of a particle in layer n holds no wall particle."""
    return n + row_reach(H) <= N


def interior_range(N: int, H: float) -> range:
    """Layers 0 <= n <= N whose support holds no wall particle, n <= N - row_reach(H),
    as a range (N may be huge: nothing is built per layer)."""
    return range(0, max(N - row_reach(H) + 1, 0))


def interior_layers(N: int, H: float) -> list[int]:
    """Layers 0 <= n <= N whose support holds no wall particle."""
    return list(interior_range(N, H))


def period(N: int, d: float = 1.0, U: float = 1.0) -> float:
    """Full period T = d N^2 / U (19), in the time unit of d / U."""
    return d * N * N / U


def row_periods(n: int, N: int, H: float, d: float = 1.0, U: float = 1.0) -> dict[int, float]:
    """T_{n+l} = d N^2 / (U |l (2n + l)|) (18) for the moving rows in the support (inf if at rest)."""
    T = period(N, d, U)
    return {r.l: (T / abs(r.freq) if r.freq else math.inf) for r in layer_rows(n, N, H)}


def check_layer(n: int, N: int) -> None:
    if not isinstance(N, int) or N < 1:
        raise InputError(f"layers N must be an integer >= 1, got {N}")
    if not isinstance(n, int) or not 0 <= n <= N:
        raise InputError(f"layer n must be an integer with 0 <= n <= N = {N}, got {n}")
