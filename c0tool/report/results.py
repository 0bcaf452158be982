"""The engine's verify results saved with their figure (the report layer draws; the engine
only writes what it measured)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["save_results"]


def save_results(doc: dict, out_dir) -> tuple[str, str]:
    """Write ``verify.json`` and ``verify_sweep.png`` into out_dir (each atomically)."""
    from ..core.fileio import atomic_write_text
    from ..engine.results import results_text
    from .plots import save, verify_sweep_figure

    text = results_text(doc)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, png_path = out_dir / "verify.json", out_dir / "verify_sweep.png"
    save(verify_sweep_figure(doc), png_path)
    atomic_write_text(json_path, text)
    return str(json_path), str(png_path)
