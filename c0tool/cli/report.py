"""``c0tool report``: the report, written into a folder."""

from __future__ import annotations

import sys
from typing import Optional

import typer

from ..core.errors import InputError
from .common import JsonOpt, ReportFormat, Steps, emit_json, interactive, settings, wants_json

REPORT_MAX_LAYERS = 200


def report_cmd(
    ctx: typer.Context,
    out: str = typer.Option("reports", "-o", "--out", help="Folder to write the report into."),
    fmt: Optional[ReportFormat] = typer.Option(None, "--format", help="md or html (default: both)."),
    layers: int = typer.Option(20, "--layers", min=6, max=REPORT_MAX_LAYERS, help="Rows N in the half channel (6, so that every kernel has interior layers, to 200)."),
    verify_results: Optional[str] = typer.Option(None, "--verify-results", help="Results of c0tool verify --sweep to include (default: DIR/verify/verify.json, if present)."),
    tune_dir: Optional[str] = typer.Option(None, "--tune-dir", help="Folder of c0tool tune results for the section Speed against error (default: $C0TOOL_TUNE_DIR, else DIR/tune if it exists, else the committed study that ships with c0tool)."),
    as_json: bool = JsonOpt,
):
    """Write the report: speed against error from the committed c0tool tune study, Table 1 beside the paper (15), the period statistics and pressure
    intervals (13), the paper's claims checked, the c0 equation (34), Table 2, the
    consistency diagnostics of (12) and (14), the figures, and the PySPH check of c0
    when c0tool verify --sweep results are present.

    Example:

    ```
    c0tool report -o reports --format md
    ```
    """
    from pathlib import Path

    from ..report.build import REPORT_STEPS, write_report

    as_json = wants_json(ctx, as_json)
    if not out.strip():
        raise InputError("-o: the folder name is empty (use -o . for the current folder)")
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise InputError(f"-o {out}: exists and is not a folder")
    blocker = next((a for a in target.parents if a.exists()), None)
    if blocker is not None and not blocker.is_dir():
        raise InputError(f"-o {out}: {blocker} is a file, not a folder")
    verify_path = None
    if verify_results is not None:  # a corrupt file is refused by write_report, before any work
        verify_path = Path(verify_results)
        if not verify_path.is_file():
            raise InputError(f"--verify-results {verify_results}: no such file")
    tune_path = None
    if tune_dir is not None:
        tune_path = Path(tune_dir)
        if not tune_path.is_dir():
            raise InputError(f"--tune-dir {tune_dir}: no such folder")
    try:
        with Steps(interactive(ctx, as_json), REPORT_STEPS, "report") as bar:
            files = write_report(out, formats=(fmt.value,) if fmt else ("md", "html"), layers=layers,
                                 step=bar.step, verify_results=verify_path, tune_dir=tune_path)
    except OSError as exc:  # write_report has removed the folders it made
        raise InputError(f"-o {out}: cannot write the report ({exc.strerror or exc})") from None
    if as_json:
        emit_json({"folder": str(target), "files": [str(f) for f in files]})
    elif not settings(ctx).quiet:
        for f in files:
            sys.stdout.write(f"{f}\n")
