"""The c0tool command line: a thin Typer layer over the layers below, one module per command.

Exit codes: 0 success, 2 bad usage or bad input (one line on stderr), 1 internal error.
Bad input is :class:`c0tool.core.errors.InputError` (and its subclasses ``KernelError``,
``SolveError``) or a usage error of the option parser; nothing else exits 2.
Machine output (``--json``) goes to stdout as one JSON object; tables are drawn with
rich only for people (no colour when stdout is not a terminal), by :mod:`c0tool.report.render`.
Choices are ``str`` Enums and integer bounds are Typer's ``min=``/``max=``, so the parser
checks them once, for every command alike (:mod:`c0tool.cli.common`).

This module only builds the group and registers each command module's function on it
(Typer's "one file per command"); the commands import nothing back from here. A command
function that runs past 60 lines does so in its signature: one option a line, with its
help, which reads better whole than split.

May import: every layer (core, engine, study, report), and those only inside the
command functions, so that ``c0tool --help`` and a warm ``solve`` load little.
"""

from __future__ import annotations

import importlib
import sys
from typing import Optional

import typer

from .. import __version__
from ..core.errors import InputError
from .common import Settings, option_of

#: every command, in the order ``c0tool --help`` lists them: its name, then its module in
#: this package and the function there (Typer's "one file per command")
COMMANDS = (("kernels", "kernels", "kernels_cmd"), ("eps", "eps", "eps_cmd"), ("solve", "solve", "solve_cmd"),
            ("table", "table", "table_cmd"), ("bench", "bench", "bench_cmd"), ("plot", "plot", "plot_cmd"),
            ("verify", "verify", "verify_cmd"), ("report", "report", "report_cmd"), ("tune", "tune", "tune_cmd"),
            ("study", "study", "study_cmd"))


def build_app(only: Optional[str] = None) -> typer.Typer:
    """The command group, with every command, or with ``only`` the one the command line names.

    A run needs its own command alone: Typer builds the parser of every registered command
    before it parses (about 20 ms for the ten), and importing the other command modules
    costs more. The group's own help (no command, or an unknown one) registers them all.
    """
    group = typer.Typer(
        name="c0tool",
        help="The model sound speed c0 for weakly compressible SPH shear flow, derived rather than guessed.",
        add_completion=False,
        no_args_is_help=True,
        pretty_exceptions_enable=False,
        rich_markup_mode="markdown",  # docstring lines are joined into paragraphs; examples go in `code`
    )
    for name, module, function in COMMANDS:
        if only is None or name == only:
            group.command(name)(getattr(importlib.import_module(f".{module}", __name__), function))
    group.callback(invoke_without_command=True)(_root)
    return group


def __getattr__(name: str):
    if name == "app":  # the whole group, for whoever drives it directly (typer.testing.CliRunner)
        return build_app()
    for _, module, function in COMMANDS:  # each command's function, as before the lazy registration
        if name == function:
            return getattr(importlib.import_module(f".{module}", __name__), function)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _command_of(argv: list[str]) -> Optional[str]:
    """The command a command line names (the root options take no value), if it is one."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if any(word == name for name, *_ in COMMANDS) else None


def _root(
    ctx: typer.Context,
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
    as_json: bool = typer.Option(False, "--json", help="Machine output for every command that has it (as each command's --json)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bars, notes or lists of written files (also after the command); errors still go to stderr."),
):
    """c0tool: the model sound speed c0 that a chosen kernel, resolution and allowed
    compaction need (plane Poiseuille flow, triangular lattice)."""
    ctx.obj = Settings(as_json=as_json, quiet=quiet)
    if version:
        sys.stdout.write(f"c0tool {__version__}\n")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        sys.stdout.write(ctx.get_help() + "\n")
        raise typer.Exit(0)


# -- the command line before the parser sees it ----------------------------------------------------

#: global flags that may also be written after the command (``c0tool solve ... -q``)
_GLOBAL_FLAGS = ("-q", "--quiet")


def _hoist_global_options(argv: list[str]) -> list[str]:
    """The argument list with the global flags moved before the command and several values
    after one repeatable option spread out: ``c0tool solve ... -q`` is ``c0tool -q solve ...``
    and ``table --kernels morris monaghan`` is ``table --kernels morris --kernels monaghan``.

    Only when the command takes no positional argument (none does), so that a bare word after
    a repeatable option's value can mean nothing else. Option values are skipped by what the
    command's options are, so ``--kernel-expr -q`` keeps ``-q`` as the expression. ``--json``
    needs no moving: every command has its own.
    """
    # longer than 60 lines and read better whole: one left-to-right scan of argv with its state; split, the state would travel
    argv = list(argv)
    i = 0
    while i < len(argv) and argv[i].startswith("-") and argv[i] != "--":
        i += 1  # the global options before the command
    if i >= len(argv) or argv[i] == "--":
        return argv
    rest = argv[i + 1:]
    bare_pairs = any(not a.startswith("-") and not b.startswith("-") for a, b in zip(rest, rest[1:]))
    if not (set(rest) & set(_GLOBAL_FLAGS)) and not bare_pairs:
        return argv  # nothing to rewrite: skip building the parser's view of the command
    import typer.main

    command = typer.main.get_command(build_app(_command_of(argv))).commands.get(argv[i])  # type: ignore[attr-defined]
    if command is None:
        return argv  # an unknown command: the parser says so
    options, takes_arguments = {}, False
    for param in command.params:
        if param.param_type_name == "argument":
            takes_arguments = True
        for opt in (*param.opts, *param.secondary_opts):
            options[opt] = param
    hoisted, body, repeat = [], [], None
    j = 0
    while j < len(rest):
        tok = rest[j]
        if tok == "--":
            body += rest[j:]
            break
        if tok in _GLOBAL_FLAGS and tok not in options:
            hoisted.append(tok)
            j += 1
            continue
        name = tok.split("=", 1)[0] if tok.startswith("--") else tok
        param = options.get(name)
        if param is not None:
            takes_value = not (getattr(param, "is_flag", False) or getattr(param, "count", False))
            if takes_value and "=" not in tok:
                body += rest[j:j + 2]
                j += 2
            else:
                body.append(tok)
                j += 1
            repeat = name if takes_value and getattr(param, "multiple", False) else None
            continue
        if repeat is not None and not takes_arguments and not tok.startswith("-"):
            body += [repeat, tok]  # one more value of the repeatable option
            j += 1
            continue
        body.append(tok)
        repeat = None
        j += 1
    return argv[:i] + hoisted + [argv[i]] + body


def _refuse_repeated(argv: list[str]) -> None:
    """Refuse a single-valued option given twice (``solve --eps 0.01 --eps 0.02``): the parser
    would silently keep the last value. One line naming the option (InputError, exit 2).

    Options that take several values (``tune --eps``) and flags are left alone. The parser's
    view of the command is built only when some option word repeats, so that the usual
    command line costs nothing here.
    """
    i = 0
    while i < len(argv) and argv[i].startswith("-") and argv[i] != "--":
        i += 1
    if i >= len(argv):
        return
    rest = argv[i + 1:]
    if "--" in rest:
        rest = rest[:rest.index("--")]
    words = [t.split("=", 1)[0] for t in rest if t.startswith("-")]
    if len(set(words)) == len(words):
        return
    import typer.main

    command = typer.main.get_command(build_app(_command_of(argv))).commands.get(argv[i])  # type: ignore[attr-defined]
    if command is None:
        return
    options = {opt: param for param in command.params for opt in (*param.opts, *param.secondary_opts)}
    seen: dict[str, list[str]] = {}
    j = 0
    while j < len(rest):
        tok = rest[j]
        name, has_value = (tok.split("=", 1)[0], "=" in tok) if tok.startswith("--") else (tok, False)
        param = options.get(name)
        takes_value = param is not None and not (getattr(param, "is_flag", False) or getattr(param, "count", False))
        if not takes_value:
            j += 1
            continue
        value = tok.split("=", 1)[1] if has_value else (rest[j + 1] if j + 1 < len(rest) else "")
        j += 1 if has_value else 2
        if getattr(param, "multiple", False):
            continue
        seen.setdefault(param.name, []).append(f"{name} {value}")
    for given in seen.values():
        if len(given) > 1:
            raise InputError(f"{given[0].split()[0]} is given {len(given)} times ({', '.join(given)}): give it once")


def main(argv: Optional[list[str]] = None) -> int:
    """Console entry point: maps every failure to an exit code and one line on stderr.

    Exit 2 only for what the user can fix: a usage error found by the option parser
    (typer's ``TyperException`` family with exit code 2) or an :class:`InputError`
    raised by a deliberate check. Anything else, a ``ValueError`` from numpy included,
    is a fault of c0tool: exit 1 with ``c0tool: internal error: ...``.
    """
    args = _hoist_global_options(argv if argv is not None else sys.argv[1:])
    command = next((a for a in args if not a.startswith("-")), None)
    try:
        _refuse_repeated(args)
        code = build_app(_command_of(args))(args=args, prog_name="c0tool", standalone_mode=False)
    except typer.Exit as exc:
        return exc.exit_code
    except (typer.Abort, KeyboardInterrupt):
        sys.stderr.write("c0tool: aborted\n")
        return 1
    except InputError as exc:
        sys.stderr.write(f"c0tool: error: {_one_line(exc.worded(lambda q: option_of(command, q)))}\n")
        return 2
    except typer.TyperException as exc:  # the parser's usage errors: bad option, bad number
        if getattr(exc, "exit_code", 1) == 2:
            sys.stderr.write(f"c0tool: error: {_one_line(exc.format_message())}\n")
            return 2
        sys.stderr.write(f"c0tool: internal error: {type(exc).__name__}: {_one_line(exc.format_message())}\n")
        return 1
    except BrokenPipeError:
        return _reader_gone()
    except SystemExit as exc:
        # rich (Console.on_broken_pipe) and click (its PacifyFlushWrapper) catch EPIPE themselves
        # and exit 1, silently, so `c0tool solve ... | head -1` failed a pipefail script; a reader
        # that stops reading is no fault of c0tool, as a BrokenPipeError raised here is not
        if isinstance(exc.__context__, BrokenPipeError) or type(sys.stdout).__name__ == "PacifyFlushWrapper":
            return _reader_gone()
        raise
    except Exception as exc:  # the tool's own fault: still one line, exit 1
        sys.stderr.write(f"c0tool: internal error: {type(exc).__name__}: {_one_line(str(exc))}\n")
        return 1
    # click returns the code of a typer.Exit raised inside a command (standalone_mode=False):
    # tune's exits after a signal, 130 and 143
    return code if isinstance(code, int) else 0


def _reader_gone() -> int:
    """Exit 0 where stdout's reader closed the pipe, with stdout pointed at /dev/null so that the
    interpreter's last flush at exit cannot fail again (Python's own advice for SIGPIPE)."""
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.__stdout__.fileno())
    except (OSError, AttributeError, ValueError):
        pass
    return 0


def _one_line(text: str) -> str:
    return " ".join(text.split())


def run() -> None:
    sys.exit(main())
