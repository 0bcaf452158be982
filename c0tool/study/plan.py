"""The study's plan: which scenes ``c0tool study`` tunes, with which tolerances, in which order.

A plan is a TOML (or JSON) file, format ``c0tool-plan/1``::

    format = "c0tool-plan/1"
    eps = [0.005, 0.01, 0.02]        # compaction tolerances, one search serves all
    u_err = [0.01, 0.02, 0.05]       # velocity tolerances, applied to the same runs by the table
    find = "smallest"                # tune's goal (cheapest, smallest or map)
    criteria = "all"                 # which practitioners' c0 are measured beside it

    [[scene]]
    kernel = "monaghan"
    layers = 16
    re = 10                          # or nu
    # optional: alpha, k, jitter, seed, mass, scheme, reference, window

The committed plan is ``reports/tune/plan.toml``; it ships with the package
(:func:`committed_plan_path`). Scenes run in the order the file gives.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import InputError

__all__ = ["PLAN_FORMAT", "SCENE_KEYS", "Plan", "load_plan", "committed_plan_path"]

PLAN_FORMAT = "c0tool-plan/1"
#: a scene's keys in the plan -> the TuneCase field each sets
SCENE_KEYS = {"kernel": "kernel", "layers": "N", "re": "re", "nu": "nu", "alpha": "alpha", "k": "k",
              "jitter": "jitter", "seed": "seed", "mass": "mass", "scheme": "scheme", "reference": "reference",
              "window": "window_periods"}


@dataclass(frozen=True)
class Plan:
    """A checked plan: the tolerances, the goal and the scenes as TuneCase arguments."""

    source: str
    eps: tuple[float, ...]
    u_err: tuple[float, ...]
    find: str
    criteria: str
    scenes: tuple[dict, ...]

    def case_arguments(self, i: int) -> dict:
        """The TuneCase arguments of scene ``i`` (its tolerances included)."""
        scene = self.scenes[i]
        args = {SCENE_KEYS[key]: value for key, value in scene.items()}
        if "N" in args:
            args["N"] = int(args["N"])
        for key in ("re", "nu", "alpha", "k", "jitter", "window_periods"):
            if key in args:
                args[key] = float(args[key])
        args["eps_tols"] = self.eps
        args["find"], args["criteria"] = self.find, self.criteria
        return args


def _numbers(doc: dict, key: str, where: str, required: bool) -> tuple[float, ...]:
    values = doc.get(key, [])
    if required and not values:
        raise InputError(f"{where}: the plan needs a list {key} = [...]")
    if not isinstance(values, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                and math.isfinite(v) and 0 < v < 1 for v in values):
        raise InputError(f"{where}: {key} must be a list of numbers in (0, 1), got {values!r}")
    return tuple(float(v) for v in values)


def _scene(entry, i: int, where: str) -> dict:
    if not isinstance(entry, dict):
        raise InputError(f"{where}: scene {i + 1} is not a table of keys")
    unknown = sorted(set(entry) - set(SCENE_KEYS))
    if unknown:
        raise InputError(f"{where}: scene {i + 1} has unknown keys {', '.join(unknown)} "
                         f"(known: {', '.join(SCENE_KEYS)})")
    for key in ("kernel", "layers"):
        if key not in entry:
            raise InputError(f"{where}: scene {i + 1} lacks {key}")
    if ("re" in entry) == ("nu" in entry):
        raise InputError(f"{where}: scene {i + 1} needs one of re and nu")
    return dict(entry)


def load_plan(path) -> Plan:
    """Read and check a plan file (TOML, or JSON by its suffix); InputError naming the file."""
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{where}: cannot read the plan ({exc.strerror or exc})") from None
    try:
        doc = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{where}: not a valid plan file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != PLAN_FORMAT:
        raise InputError(f"{where}: not a c0tool plan (format = {PLAN_FORMAT!r} expected)")
    from ..engine.search import GOALS
    from ..engine.tune import CRITERIA_CHOICES

    find, criteria = doc.get("find", "cheapest"), doc.get("criteria", "10U")
    if find not in GOALS:
        raise InputError(f"{where}: find must be one of {', '.join(GOALS)}, got {find!r}")
    if criteria not in CRITERIA_CHOICES:
        raise InputError(f"{where}: criteria must be one of {', '.join(CRITERIA_CHOICES)}, got {criteria!r}")
    scenes = doc.get("scene", [])
    if not isinstance(scenes, list) or not scenes:
        raise InputError(f"{where}: the plan has no [[scene]]")
    return Plan(source=where, eps=_numbers(doc, "eps", where, True), u_err=_numbers(doc, "u_err", where, False),
                find=find, criteria=criteria, scenes=tuple(_scene(s, i, where) for i, s in enumerate(scenes)))


def committed_plan_path() -> Path:
    """The committed plan: ``reports/tune/plan.toml`` of the committed study (wherever
    ``$C0TOOL_TUNE_DIR`` points: a folder of one's own results holds no plan)."""
    from .calibration import TUNE_DIR

    return TUNE_DIR / "plan.toml"
