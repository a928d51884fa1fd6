"""Run the real ``hcsp`` command line in a subprocess (as a user would)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run_hcsp(
    *args: str | Path, cwd: Path = REPO, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """``python -m hcsp ARGS`` with captured text output."""
    return subprocess.run(
        [sys.executable, "-m", "hcsp", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )
