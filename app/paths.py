"""Where the workbench finds the project: the repository root and the default scene."""

from __future__ import annotations

from pathlib import Path

#: the repository (``scenes/``, ``assets/``): the builder's default project folder.
REPO = Path(__file__).resolve().parents[1]
#: the scene ``hcsp app`` opens without one named: the thesis's pick and place (§4.1).
DEFAULT_SCENE = REPO / "scenes" / "pick_and_place.yaml"
