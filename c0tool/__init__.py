"""c0tool: the model sound speed c0 for weakly compressible SPH plane shear flow.

The package is five layers, each a folder; imports run one way, down this list:

- :mod:`c0tool.cli`: the ``c0tool`` command, one module per command.
- :mod:`c0tool.report`: the report, the figures, the terminal's tables.
- :mod:`c0tool.study`: the committed engine results, read back and compared.
- :mod:`c0tool.engine`: plane Poiseuille flow run in PySPH, and the search for c0.
- :mod:`c0tool.core`: the paper's lattice analysis; pure, no engine, no printing.

The names most users want are here too, loaded on first use (so that ``import c0tool``
costs nothing): ``solve``, ``Problem``, ``get_kernel``, ``Compaction``, ``time_step``,
``InputError``.

>>> import c0tool
>>> round(c0tool.solve(c0tool.Problem(kernel=c0tool.get_kernel("morris"), eps0=0.01)).c0, 4)
0.0231
"""

__version__ = "0.1.0"

#: the package face: name -> the module that defines it (imported when first asked for)
_FACE = {
    "solve": "c0tool.core.solve",
    "Problem": "c0tool.core.solve",
    "get_kernel": "c0tool.core.kernels",
    "Compaction": "c0tool.core.compaction",
    "time_step": "c0tool.core.timestep",
    "InputError": "c0tool.core.errors",
}

__all__ = ["__version__", *_FACE]


def __getattr__(name: str):
    module = _FACE.get(name)
    if module is None:
        raise AttributeError(f"module 'c0tool' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value
