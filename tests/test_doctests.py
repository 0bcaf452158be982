"""The Examples sections of the core's docstrings run (numpydoc examples are claims too)."""

import doctest
import importlib

import pytest

MODULES = ["", "core.channel", "core.jsonable", "core.errors", "core.assembly", "core.cache", "study.calibration", "study.walltime", "study.holdout", "core.compaction", "core.compare", "core.criteria",
           "core.fileio", "core.kernels", "core.lattice", "core.solve", "core.timestep"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"c0tool.{name}" if name else "c0tool")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
