"""The one error type that means "bad input": the command line maps it, and only it, to exit 2.

Every deliberate refusal in c0tool (a kernel that cannot be built, a number out of range,
a case the tool will not compute) raises :class:`InputError` or a subclass of it
(``kernels.KernelError``, ``solve.SolveError``). Any other exception that reaches the
command line, a ``ValueError`` from numpy included, is a bug in c0tool and exits 1.

A library error names the quantity (``eps0``, ``layers``, ``bracket``), never a command-line
flag: the library does not know how it was called. The message is a template with one
``{0}``, ``{1}`` ... per quantity, so the command line can put its option in each place
(:meth:`InputError.worded`) while ``str(error)`` names the quantities.

>>> e = InputError.about("layers", "must be an integer >= 1, got 0")
>>> str(e), e.worded({"layers": "--layers"}.get)
('layers must be an integer >= 1, got 0', '--layers must be an integer >= 1, got 0')
"""

from __future__ import annotations

from typing import Callable, Optional

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input from the user: reported in one line, exit code 2.

    ``InputError(message)`` is a plain message. ``InputError(template, *quantities)``
    names quantities: ``template`` has ``{0}``, ``{1}``, ... where they go (other braces
    doubled), and ``str()`` fills in the quantities' own names. It derives from
    ``ValueError`` so that library callers who catch ``ValueError`` keep working.
    """

    def __init__(self, message: str, *quantities: str):
        self.template = message
        self.quantities = tuple(quantities)
        super().__init__(message.format(*quantities) if quantities else message)

    @classmethod
    def about(cls, quantity: str, detail: str) -> "InputError":
        """``quantity detail``: the usual one-quantity message ("eps0 must be ...")."""
        return cls("{0} " + detail.replace("{", "{{").replace("}", "}}"), quantity)

    def worded(self, name_of: Callable[[str], Optional[str]]) -> str:
        """The message with each quantity named by ``name_of(quantity)`` (falling back on
        the quantity's own name where it gives None)."""
        if not self.quantities:
            return str(self)
        return self.template.format(*((name_of(q) or q) for q in self.quantities))
