"""A small manipulation scene for action tests: one table, a glass, the robot beside it."""

from __future__ import annotations

import copy
from typing import Any

from hcsp.scene import Scene, scene_from_dict

#: the robot faces the glass across table_1's +x edge (table top at z = 0.625)
BASE = [1.3, 0.25, 3.14159]

SMALL: dict[str, Any] = {
    "name": "small",
    "domain": {
        "type": "manipulation",
        "params": {
            "robot": {"base": BASE},
            "bodies": [
                {"name": "table_1", "urdf": "pybullet_data:table/table.urdf",
                 "pose": [0, 0, 0, 0, 0, 0]},
                {"name": "glass", "urdf": "assets:glass", "pose": [0.55, 0.25, 0.626, 0, 0, 0],
                 "movable": True},
            ],
            "acm_samples": 1000,
        },
    },
    "hierarchy": {"type": "hand", "name": "noop", "params": {"opening": 0.04}},
}


def small_scene(hierarchy: dict[str, Any] | None = None, **params: Any) -> Scene:
    """The small scene with another hierarchy and/or domain parameters."""
    data = copy.deepcopy(SMALL)
    if hierarchy is not None:
        data["hierarchy"] = hierarchy
    data["domain"]["params"].update(params)
    return scene_from_dict(data, source="small.yaml")
