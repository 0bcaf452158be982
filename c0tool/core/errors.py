"""The one error type that means "bad input": the command line maps it, and only it, to exit 2.

Every deliberate refusal in c0tool (a kernel that cannot be built, a number out of range,
a case the tool will not compute) raises :class:`InputError` or a subclass of it
(``kernels.KernelError``, ``solve.SolveError``). Any other exception that reaches the
command line, a ``ValueError`` from numpy included, is a bug in c0tool and exits 1.
"""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input from the user: reported in one line, exit code 2.

    The message names the quantity or the option (``"--eps must be < 1, got 5"``).
    It derives from ``ValueError`` so that library callers who catch ``ValueError``
    keep working.
    """
