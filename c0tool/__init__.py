"""c0tool: the model sound speed c0 for weakly compressible SPH plane shear flow.

The pure core (no I/O, no printing): :mod:`c0tool.kernels` (smoothing kernels from one
description each), :mod:`c0tool.lattice` (the triangular lattice and its rows),
:mod:`c0tool.compaction` (the compaction function eps_rho(t, n)).
"""

__version__ = "0.1.0"
