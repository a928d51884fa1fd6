"""Fixtures of the manipulation tests: a private cache directory and the robot model."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from hcsp.domains.manipulation.robot import RobotModel, mobile_panda


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """``$HCSP_CACHE`` pointed at a fresh directory for the module's tests."""
    path = tmp_path_factory.mktemp("hcsp_cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HCSP_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def robot(cache: Path) -> RobotModel:
    """The composed mobile Panda, written into the fresh cache."""
    return mobile_panda()
