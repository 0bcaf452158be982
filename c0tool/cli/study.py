"""``c0tool study``: every scene of a plan tuned in the engine, resumable."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from ..core.errors import InputError
from .common import emit_json, interactive, settings, wants_json


class _StudyBar:
    """Two progress bars on a terminal: the scenes of the study and the runs of the current one."""

    def __init__(self, show: bool, scenes: int):
        self._bar = None
        if show:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                                 TimeElapsedColumn(), console=Console(stderr=True), transient=True)
            self._study = self._bar.add_task("study", total=max(scenes, 1))
            self._scene = self._bar.add_task("scene", total=1)

    def __enter__(self):
        if self._bar:
            self._bar.start()
        return self

    def __exit__(self, *exc):
        if self._bar:
            self._bar.stop()
        return False

    def update(self, scene_done: int, scene_total: int, run_done: int, run_planned: int, text: str) -> None:
        if self._bar:
            self._bar.update(self._study, completed=scene_done, total=max(scene_total, 1),
                             description=f"study: {scene_done}/{scene_total} scenes")
            self._bar.update(self._scene, completed=run_done, total=max(run_planned, 1), description=text)


def _scene_indices(spec: Optional[str], count: int) -> Optional[list[int]]:
    """``--scenes 1-5,9`` (1-based, as the plan lists them) as 0-based indices."""
    if spec is None:
        return None
    out = []
    try:
        for part in spec.split(","):
            lo, _, hi = part.strip().partition("-")
            a, b = int(lo), int(hi or lo)
            if not 1 <= a <= b <= count:
                raise ValueError
            out += list(range(a - 1, b))
    except ValueError:
        raise InputError(f"--scenes {spec}: give scene numbers 1..{count} as 1-5,9") from None
    return sorted(set(out))


def study_cmd(
    ctx: typer.Context,
    plan_file: Optional[str] = typer.Argument(None, metavar="[PLAN]", help="Plan file (TOML or JSON, format c0tool-plan/1; default: the committed study's plan, reports/tune/plan.toml, shipped with c0tool)."),
    out: str = typer.Option("reports/tune", "--out", help="Folder of the scenes' results files (a rerun resumes them)."),
    scenes: Optional[str] = typer.Option(None, "--scenes", help="Only these scenes, numbered as in the plan: 1-5,9."),
    jobs: int = typer.Option(1, "--jobs", min=1, help="Runs in parallel local processes."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a Dask distributed scheduler (extra [dask])."),
    build_dir: Optional[str] = typer.Option(None, "--build-dir", help="Folder for PySPH's compiled code, shared by every scene (default: temporary)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object: per scene its case, status, runs and time."),
):
    """Tune every scene of a plan in the engine, in the plan's order: one c0tool tune per
    scene into --out, the scenes sharing one PySPH build folder and one runner. Each
    scene's results file keeps its finished runs, so rerunning the same command resumes
    where it stopped. Prints per scene its runs and time, and the study's wall time.

    Example:

    ```
    c0tool study --jobs 2
    c0tool study my_plan.toml --scenes 1-4 --out my_study
    ```
    """
    from ..study.plan import committed_plan_path, load_plan
    from ..study.run import run_study

    as_json = wants_json(ctx, as_json)
    if not out.strip():
        raise InputError("--out: the folder name is empty")
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    if jobs > 1 and scheduler:
        raise InputError("--jobs and --scheduler are mutually exclusive (the cluster sets the parallelism)")
    plan = load_plan(plan_file if plan_file is not None else committed_plan_path())
    chosen = _scene_indices(scenes, len(plan.scenes))
    from ..engine.tune import engine_from_env, pysph_available

    engine = engine_from_env()
    if engine is None and not pysph_available():
        from ..engine.pysph_run import UNAVAILABLE_MESSAGE

        raise InputError(UNAVAILABLE_MESSAGE)
    from ..engine.runner import Interrupted, interruptible

    try:
        with interruptible(), _StudyBar(interactive(ctx, as_json), len(chosen or plan.scenes)) as bar:
            outcome = run_study(plan, out_dir=target, jobs=jobs, scheduler=scheduler, build_dir=build_dir,
                                engine=engine, scenes=chosen, progress=bar.update)
    except Interrupted as exc:  # every finished run is in its scene's file: a rerun resumes
        again = " ".join(["c0tool study", *([plan_file] if plan_file else []), "--out", out]
                         + (["--scenes", scenes] if scenes else []) + (["--jobs", str(jobs)] if jobs > 1 else [])
                         + (["--scheduler", scheduler] if scheduler else []))
        sys.stderr.write(f"c0tool: interrupted by {exc}: every finished run is kept in its scene's results file "
                         f"in {out}; resume with: {again}\n")
        raise typer.Exit(exc.exit_code) from None
    _draw_figures(outcome, target, out)  # each tuned scene's figure, as c0tool tune draws it
    if as_json:
        emit_json(outcome.to_json())
        return
    if settings(ctx).quiet:
        return
    from ..report.render_engine import print_study

    print_study(outcome)
    sys.stdout.write(f"{target}\n")


def _draw_figures(outcome, target: Path, out: str) -> None:
    """``<case>.png`` beside each tuned scene's results file, from its summary."""
    import json

    from .tune import _write_figure

    for scene in outcome.scenes:
        path = target / f"{scene.case}.json"
        if scene.status != "done" or not path.is_file():
            continue
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("summary"):
            _write_figure(doc["summary"], target / f"{scene.case}.png", out, doc.get("case"))
