"""``c0tool study``'s work: every scene of a plan tuned in turn, resumable, one build folder.

Each scene is one :func:`c0tool.engine.tune.tune` into ``out_dir`` (its results file
``<case>.json`` keeps every finished run, so a rerun skips what is done). The scenes
share one PySPH build folder, so each kernel and scheme is compiled once for the whole
study, and one runner setting (``jobs`` local processes or a Dask ``scheduler``).
A scene whose every tolerance lies at or below its lattice's own compaction is answered
without a run and recorded as such.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..core.errors import InputError
from .plan import Plan

__all__ = ["SceneOutcome", "StudyOutcome", "run_study", "scene_command"]


@dataclass(frozen=True)
class SceneOutcome:
    """What one scene of the plan gave: its case name, runs and time, or why it has none."""

    index: int
    case: str
    status: str  # "done" | "refused"
    runs_used: int = 0
    runs_new: int = 0
    wall_time_s: float = 0.0
    note: str = ""


@dataclass
class StudyOutcome:
    plan: str
    scenes: list = field(default_factory=list)
    wall_time_s: float = 0.0

    def to_json(self) -> dict:
        from dataclasses import asdict

        return {"plan": self.plan, "wall_time_s": self.wall_time_s, "scenes": [asdict(s) for s in self.scenes],
                "runs_new": sum(s.runs_new for s in self.scenes),
                "scenes_done": sum(s.status == "done" for s in self.scenes)}


def scene_command(plan: Plan, i: int, out: str) -> str:
    """The ``c0tool tune`` command of scene ``i`` (stored in its results file; runnable alone)."""
    from .plan import SCENE_KEYS

    options = {"layers": "--layers", "re": "--re", "nu": "--nu", "alpha": "--alpha", "k": "--k",
               "jitter": "--jitter", "seed": "--seed", "mass": "--mass", "scheme": "--scheme",
               "reference": "--reference", "window": "--window"}
    scene = plan.scenes[i]
    parts = ["c0tool tune", f"--kernel {scene['kernel']}"] + [f"--eps {e:g}" for e in plan.eps]
    for key in SCENE_KEYS:
        if key in options and key in scene:
            value = scene[key]
            parts.append(f"{options[key]} {value:g}" if isinstance(value, float) else f"{options[key]} {value}")
    return " ".join(parts + [f"--out {out}"])


def run_study(plan: Plan, *, out_dir, jobs: int = 1, scheduler: Optional[str] = None,
              build_dir=None, engine=None, scenes: Optional[list[int]] = None,
              progress: Optional[Callable[[int, int, int, int, str], None]] = None) -> StudyOutcome:
    """Tune every scene of ``plan`` (or the indices ``scenes``) into ``out_dir``.

    ``progress(scene_done, scene_total, run_done, run_planned, text)`` is called as runs
    finish. Returns the outcome per scene and the study's wall time.
    """
    from ..engine.tune import TuneCase, tune

    t0 = time.perf_counter()
    chosen = list(range(len(plan.scenes))) if scenes is None else scenes
    progress = progress or (lambda *a: None)
    own_build = build_dir is None
    build = Path(tempfile.mkdtemp(prefix="c0tool-study-build-")) if own_build else Path(build_dir)
    outcome = StudyOutcome(plan=plan.source)
    try:
        for n, i in enumerate(chosen):
            case = TuneCase(**plan.case_arguments(i))
            name = case.name()
            progress(n, len(chosen), 0, 1, f"scene {i + 1}: {name}")
            t_scene = time.perf_counter()
            try:
                result = tune(case, engine=engine, jobs=jobs, scheduler=scheduler, out_dir=out_dir,
                              build_dir=str(build), command=scene_command(plan, i, str(out_dir)),
                              progress=lambda done, planned, text: progress(n, len(chosen), done, planned,
                                                                          f"scene {i + 1}: {text}"))
            except InputError as exc:  # decided before any run (the lattice alone), or a bad scene
                outcome.scenes.append(SceneOutcome(index=i, case=name, status="refused", note=str(exc)))
                continue
            outcome.scenes.append(SceneOutcome(
                index=i, case=name, status="done", runs_used=len(result.runs), runs_new=result.runs_new,
                wall_time_s=time.perf_counter() - t_scene))
            progress(n + 1, len(chosen), 1, 1, f"scene {i + 1} done")
    finally:
        if own_build:
            shutil.rmtree(build, ignore_errors=True)
        outcome.wall_time_s = time.perf_counter() - t0
    return outcome
