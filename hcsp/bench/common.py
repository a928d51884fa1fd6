"""Helpers every benchmark shares: scenes cached per process, distributions, paths."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]

_SCENES: dict[str, Any] = {}
"""Scenes loaded in this process, by path (one per worker, reused across trials)."""


def cached_scene(path: str) -> Any:
    """The scene at ``path``, loaded once per process (workers reuse it across trials)."""
    if path not in _SCENES:
        from hcsp.scene import load_scene

        _SCENES[path] = load_scene(path)
    return _SCENES[path]


def distribution(values: list[float]) -> dict[str, float]:
    """min, median, p90 (linear interpolation), max and mean of ``values``."""
    v = np.asarray(values, dtype=np.float64)
    return {
        "min": float(v.min()),
        "median": float(np.median(v)),
        "p90": float(np.percentile(v, 90)),
        "max": float(v.max()),
        "mean": float(v.mean()),
    }


def display_path(path: str) -> str:
    """``path`` relative to the repository when inside it (stable across machines)."""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(REPO))
    except ValueError:
        return str(p)
