"""The core: the paper's lattice analysis of plane Poiseuille flow, and nothing else.

What is here, one job a module:

- ``kernels``: smoothing kernels, each generated from one description (a sympy shape and
  a support): value, derivative, normalisation, the fast numpy form.
- ``lattice``: the triangular lattice, its rows, their reach and period.
- ``channel``: the channel's relations (B = N sqrt(3)/2 d, nu = U B / Re, T = d N^2 / U,
  the driving force p = 2 nu U / B^2); every layer takes them from here.
- ``compaction``: the compaction function eps_rho(t, n) and its period statistics.
- ``exact``: eps_rho's exact mean over the period (line integrals).
- ``assembly``: the two arrangements A and B, and the symbolic F_A - F_B.
- ``solve``: c0 from F_A = F_B (eq. 34), Table 2, the vectorised sweep.
- ``consistency``: how well the lattice sums reproduce (12) and (14).
- ``timestep``: the real time step, min of the acoustic and the viscous limit.
- ``criteria``: the practitioners' rules (10 U, Morris, Fox & Zhu 1997), their names and labels.
- ``compare``: the paper's c0 and the rules side by side, with their time steps.
- ``errors``: :class:`InputError`, the one bad-input error of every layer.
- ``cache``, ``fileio``: memoisation of what the core derives, and atomic writes. The
  cache is the core's only file access, and it never changes a result.

May import: numpy, scipy, sympy, the standard library, and other core modules (and the
package's ``__version__``). Nothing of the engine, the study, the report or the CLI.
"""
