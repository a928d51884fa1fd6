"""Run the real ``hcsp`` command line in a subprocess (as a user would)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run_hcsp(
    *args: str | Path, cwd: Path = REPO, timeout: float = 300,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """``python -m hcsp ARGS`` with captured text output (``env``: the whole environment
    of the command; None: this process's)."""
    return subprocess.run(
        [sys.executable, "-m", "hcsp", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=env,
    )


def edited_scene(source: Path, tmp_path: Path, edit) -> Path:
    """A copy of the scene file ``source`` in ``tmp_path`` after ``edit(data)`` changed it."""
    import yaml

    data = yaml.safe_load(Path(source).read_text())
    edit(data)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
