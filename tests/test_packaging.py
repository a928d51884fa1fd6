"""What ``pip install`` puts in site-packages: hcsp and the workbench as ``hcsp_app``
(the folder ``app/``), every package listed, no top-level ``app``."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib.metadata import entry_points
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((REPO / "pyproject.toml").read_text())


def _packages_on_disk() -> set[str]:
    found = set()
    for folder, name in (("hcsp", "hcsp"), ("app", "hcsp_app")):
        for init in (REPO / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(REPO / folder)
            found.add(".".join([name, *rel.parts]))
    return found


def test_every_package_is_listed_and_the_workbench_is_hcsp_app() -> None:
    setuptools = CONFIG["tool"]["setuptools"]
    assert set(setuptools["packages"]) == _packages_on_disk()
    assert setuptools["package-dir"] == {"hcsp_app": "app"}
    assert not any(p == "app" or p.startswith("app.") for p in setuptools["packages"])


def test_hcsp_app_is_the_subcommand_and_app_is_not_importable_outside_the_repo(
        tmp_path: Path) -> None:
    (cmd,) = [e for e in entry_points(group="hcsp.commands") if e.name == "app"]
    assert cmd.value == "hcsp_app.cli:register"
    code = ("import importlib.util as u, hcsp_app; "
            "print(u.find_spec('app') is None, hcsp_app.__name__)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, check=True)
    assert out.stdout.split() == ["True", "hcsp_app"]
