"""Two rules of the core that every scene obeys (issue 17): the free range of c0 below
c0x = 2 nu/h - U, from the time-step rule alone, and the kinematic compaction with the
lattice mass (the engine's ``--mass lattice``)."""

from __future__ import annotations

import pytest

from c0tool.core.compaction import layer_stats, with_mass
from c0tool.core.kernels import get_kernel
from c0tool.core.lattice import MASS_CHOICES
from c0tool.core.timestep import time_step, viscous_crossover


def test_c0x_is_where_the_two_limits_of_the_step_meet():
    for U, h, nu in ((1.0, 1.0, 1.3856), (2.0, 0.5, 0.7), (1.0, 1.0 / 60, 0.01)):
        c0x = viscous_crossover(U, h, nu)
        below, above = time_step(c0x * (1 - 1e-9), U, h, nu), time_step(c0x * (1 + 1e-9), U, h, nu)
        assert below.limit == "viscous" and above.limit == "cfl"
        assert below.dt == pytest.approx(above.dt, rel=1e-8)  # continuous at c0x: the plateau ends there
    assert viscous_crossover(1.0, 1.0, 0.1) is None and viscous_crossover(1.0, 1.0, None) is None


def test_pysph_poiseuille_example_is_viscous_limited_870_times_over():
    """PySPH's examples/poiseuille.py: Re = 0.0125, nu = 0.01, d = 0.5, h = dx = 1/60, c0 = 10 Vmax,
    Vmax = nu Re / (2 d) as the example computes it. Issue 17 quotes: the step is viscous-limited
    870 times over, and c0x is about 9,600 Vmax."""
    re_, nu, d, h = 0.0125, 0.01, 0.5, 1.0 / 60.0
    vmax = nu * re_ / (2 * d)
    step = time_step(10 * vmax, vmax, h, nu)
    assert step.limit == "viscous"
    assert round(step.dt_cfl / step.dt_visc, -1) == 870
    assert round(viscous_crossover(vmax, h, nu) / vmax, -2) == 9600
    # every c0 up to c0x would cost the same steps as the example's 10 Vmax
    assert time_step(0.999 * viscous_crossover(vmax, h, nu), vmax, h, nu).dt == step.dt


def test_lattice_mass_divides_by_the_rest_lattice_like_the_engine():
    from c0tool.engine.geometry import lattice_density

    for name in ("monaghan", "morris", "wendland-c2"):
        st = layer_stats(get_kernel(name), 5, 16, 1.0)
        assert 1 + st.eps_0 == pytest.approx(lattice_density(name), rel=1e-12)  # the same rest density
        assert with_mass(st.eps_max, st.eps_0, "lattice") == pytest.approx(
            (1 + st.eps_max) / lattice_density(name) - 1, rel=1e-9)
    from c0tool.engine.spec import MASS_CHOICES as ENGINE

    assert MASS_CHOICES == ENGINE  # one list of choices
