"""The layers are enforced: import-linter's contracts (``[tool.importlinter]`` in
pyproject.toml) hold, a deliberate violation breaks them, and no module imports
another module's ``_private`` names."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.layers.private_names import REPO, all_violations, violations_in

LINT = Path(sys.executable).with_name("lint-imports")


def lint(cwd: Path, *, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return subprocess.run([str(LINT), "--no-cache", "--config", str(cwd / "pyproject.toml")],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def test_the_contracts_hold() -> None:
    out = lint(REPO)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "BROKEN" not in out.stdout
    assert "4 kept, 0 broken" in out.stdout


@pytest.fixture()
def copy_of_the_packages(tmp_path: Path) -> Path:
    """hcsp and the workbench (as hcsp_app) copied where a violation can be added."""
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(REPO / "hcsp", tmp_path / "hcsp", ignore=ignore)
    shutil.copytree(REPO / "app", tmp_path / "hcsp_app", ignore=ignore)
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_copy_passes_as_the_repository_does(copy_of_the_packages: Path) -> None:
    out = lint(copy_of_the_packages, pythonpath=copy_of_the_packages)
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_core_importing_a_domain_breaks_the_layers(copy_of_the_packages: Path) -> None:
    bad = copy_of_the_packages / "hcsp" / "core" / "shortcut.py"
    bad.write_text("from hcsp.domains.manipulation.transforms import pose_to_matrix\n")
    out = lint(copy_of_the_packages, pythonpath=copy_of_the_packages)
    assert out.returncode != 0
    assert "layers: core" in out.stdout and "BROKEN" in out.stdout
    assert "hcsp.core.shortcut -> hcsp.domains.manipulation.transforms" in out.stdout


def test_a_general_action_importing_pybullet_is_refused(copy_of_the_packages: Path) -> None:
    general = copy_of_the_packages / "hcsp" / "actions" / "general.py"
    general.write_text(general.read_text() + "\nimport pybullet  # noqa: E402,F401\n")
    out = lint(copy_of_the_packages, pythonpath=copy_of_the_packages)
    assert out.returncode != 0
    assert "the core and the general actions import no backend BROKEN" in out.stdout
    assert "hcsp.actions.general -> pybullet" in out.stdout


def test_one_domain_importing_another_breaks_their_independence(
        copy_of_the_packages: Path) -> None:
    bad = copy_of_the_packages / "hcsp" / "domains" / "gates" / "borrowed.py"
    bad.write_text("from hcsp.domains.symbolic.atoms import Formula\n")
    out = lint(copy_of_the_packages, pythonpath=copy_of_the_packages)
    assert out.returncode != 0
    assert "domains are independent of each other BROKEN" in out.stdout


def test_no_module_imports_another_modules_private_names() -> None:
    assert all_violations() == []


def test_the_private_name_check_finds_a_violation(copy_of_the_packages: Path) -> None:
    root = copy_of_the_packages
    (root / "app").mkdir()  # the checker reads the workbench's folder under its own name
    bad = root / "hcsp" / "bench" / "zz_private_probe.py"
    bad.write_text("from hcsp.bench.pick_place import _strategy_json\n"
                   "from hcsp.bench import plot\n\nx = plot._leading\n")
    found = list(violations_in(bad, root))
    assert found == [
        "hcsp/bench/zz_private_probe.py:1: imports hcsp.bench.pick_place._strategy_json",
        "hcsp/bench/zz_private_probe.py:4: uses hcsp.bench.plot._leading",
    ]
