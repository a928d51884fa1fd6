"""The example plugin (``examples/plugin``), installed for the tests that need it.

If ``hcsp-example-plugin`` is installed in this environment it is used as it is;
otherwise it is installed once per session with pip (``--target``) into a
temporary folder — from a copy, so no build files land in the repository — and
the tests run ``hcsp`` with that folder on ``PYTHONPATH``: ``importlib.metadata``
finds its entry point there exactly as in site-packages.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PLUGIN_SRC = REPO / "examples" / "plugin"
LIFT_SCENE = PLUGIN_SRC / "scenes" / "lift_glass.yaml"


def plugin_env(site: Path | None, **extra: str) -> dict[str, str]:
    """This process's environment with ``site`` first on PYTHONPATH (None: unchanged)."""
    env = dict(os.environ, **extra)
    if site is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(site), env.get("PYTHONPATH", "")) if p)
    return env


@pytest.fixture(scope="session")
def example_plugin_site(tmp_path_factory: pytest.TempPathFactory) -> Path | None:
    """Where the example plugin is installed for subprocesses (None: in this environment)."""
    try:
        distribution("hcsp-example-plugin")
        return None
    except PackageNotFoundError:
        pass
    root = tmp_path_factory.mktemp("example_plugin")
    src = root / "src"
    shutil.copytree(PLUGIN_SRC, src, ignore=shutil.ignore_patterns(
        "build", "*.egg-info", "__pycache__"))
    site = root / "site"
    out = subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site),
         str(src)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert list(site.glob("hcsp_example_plugin-*.dist-info/entry_points.txt"))
    return site


def example_plugin_loaded() -> Iterator[None]:
    """A fixture's body: the example plugin loaded in this process by name, from its
    source folder, and taken back after (the registries as they were)."""
    from hcsp.scene.plugins import load_plugin, unload_plugin

    sys.path.insert(0, str(PLUGIN_SRC))
    try:
        load_plugin("hcsp_example_plugin")
        yield
    finally:
        unload_plugin("hcsp_example_plugin")
        sys.path.remove(str(PLUGIN_SRC))
