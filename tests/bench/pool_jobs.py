"""Jobs for tests/bench/test_pool_workers.py, importable by spawned workers."""

from __future__ import annotations

import os
import time
from pathlib import Path


def sleep_and_tell(folder: str, seconds: float) -> int:
    """Write this worker's pid into ``folder``, then sleep."""
    (Path(folder) / f"{os.getpid()}.pid").write_text("", encoding="utf-8")
    time.sleep(seconds)
    return os.getpid()
