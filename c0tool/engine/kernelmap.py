"""Which PySPH kernel class the engine uses for each c0tool kernel, and its value from c0tool.

The mapping is stated once (:data:`KERNELS`); the results file copies it once at its top.
Each entry was checked against PySPH 1.0b2's source (``pysph/base/kernels.py``) and is
tested against it (``tests/test_engine_pysph.py``): the same W(r, h) to 1e-12.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError

__all__ = ["KERNELS", "SCHEME_GAMMA", "runs_eos", "kernel_info", "kernel_w"]

#: the EOS exponent each engine scheme runs: the paper's cut-off linear EOS (13) with the
#: summation density, PySPH's Tait EOS with WCSPHScheme's default gamma
SCHEME_GAMMA = {"summation": 1.0, "wcsph": 7.0}


def runs_eos(scheme: str, gamma: float) -> bool:
    """Whether the engine's ``scheme`` answers for a solve at EOS exponent ``gamma``: its own
    exponent, or, for ``wcsph``, also the paper's default gamma = 1 (a PySPH user asking for the
    scheme they run, whose Tait exponent is WCSPHScheme's 7 whatever the paper's EOS)."""
    own = SCHEME_GAMMA.get(scheme)
    return own is not None and (gamma == own or (scheme != "summation" and gamma == 1.0))

#: c0tool kernel name -> the PySPH kernel class, its support R (units of h) and what it is
KERNELS: dict[str, dict] = {
    "monaghan": {
        "pysph_class": "CubicSpline",
        "R": 2.0,
        "definition": "10/(7 pi h^2) * {1 - 3/2 q^2 + 3/4 q^3 on [0,1]; (2-q)^3/4 on (1,2]}"
        " = method (23) 15/(7 pi h^2) {2/3 - q^2 + q^3/2; (2-q)^3/6}",
    },
    "morris": {
        "pysph_class": "QuinticSpline",
        "R": 3.0,
        "definition": "7/(478 pi h^2) * {(3-q)^5 - 6(2-q)^5 + 15(1-q)^5; (3-q)^5 - 6(2-q)^5;"
        " (3-q)^5} on [0,1], (1,2], (2,3] = method (24)",
    },
    "wendland-c2": {
        "pysph_class": "WendlandQuintic",
        "R": 2.0,
        "definition": "7/(4 pi h^2) (1 - q/2)^4 (2q + 1) on [0,2]: PySPH's WendlandQuintic is"
        " the 2-D Wendland C2 kernel (its docstring: 'WendlandQuintic kernel(C2)';"
        " C4 is PySPH's WendlandQuinticC4)",
    },
}


def kernel_info(kernel: str) -> dict:
    """The :data:`KERNELS` entry of ``kernel``; :class:`InputError` naming the choices."""
    try:
        return KERNELS[kernel]
    except KeyError:
        raise InputError(
            f"{{0}} {kernel}: not available for the PySPH run; choose one of {', '.join(KERNELS)}", "kernel"
        ) from None


def kernel_w(kernel: str, r, h: float) -> np.ndarray:
    """W(r, h) in 2-D from c0tool's own kernel description (independent of PySPH).

    >>> float(kernel_w("monaghan", 0.0, 1.0)) == 10 / (7 * np.pi)
    True
    """
    from ..core.kernels import get_kernel

    kernel_info(kernel)
    return get_kernel(kernel).W(r, h)
