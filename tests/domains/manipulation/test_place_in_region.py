"""``place_in_region``'s ``avoid``: placements keep away from places kept free."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from hcsp.core.state import Attachment
from hcsp.domains.manipulation.samplers import SAMPLERS, SampleFailure
from hcsp.domains.manipulation.transforms import invert, pose_to_matrix
from hcsp.scene.loader import scene_from_dict

SCENE = Path(__file__).resolve().parents[3] / "scenes" / "table_rearrangement.yaml"


def _scene(avoid: str):
    """Table rearrangement with a 0.6 m square placement region on the table, B held."""
    data = copy.deepcopy(yaml.safe_load(SCENE.read_text()))
    table = data["domain"]["params"]["bodies"][0]
    table["region"] = {"min": [-0.3, -0.3, 0.626], "max": [0.3, 0.3, 0.626]}
    data["hierarchy"] = {"type": "sampled_pose_set", "name": "put_b", "params": {
        "sampler": "place_in_region",
        "args": {"object": "B", "support": "T", "avoid": avoid, "avoid_radius": 0.2}}}
    return scene_from_dict(data, source=str(SCENE))


def _holding_b(scene):
    w, s = scene.world, scene.start_state
    T_tool_obj = invert(w.T_world_tool(s)) @ pose_to_matrix(w.object_pose(s, "B"))
    return s.attach(Attachment("B", w.robot.tool_link, T_tool_obj))


def test_placements_stay_avoid_radius_from_each_avoided_origin() -> None:
    scene = _scene("A")
    try:
        w, held = scene.world, _holding_b(scene)
        a_xy = w.object_pose(held, "A")[:2]  # (-0.05, -0.25): inside the region
        T_obj_tool = invert(w.T_tool_link(w.robot.tool_link)
                            @ held.attachments["B"].T_link_obj)
        rng = np.random.default_rng(0)

        def distances(avoid: str) -> list[float]:
            args = {"object": "B", "support": "T", "clearance": 0.002, "lift": 0.0,
                    "avoid": avoid, "avoid_radius": 0.2, "spread": np.pi, "tries": 40,
                    "check_final": 0}
            out = []
            for _ in range(200):
                T_world_tool = SAMPLERS["place_in_region"].fn(w, held, rng, args)
                p_obj = (T_world_tool @ invert(T_obj_tool))[:2, 3]
                out.append(float(np.hypot(*(p_obj - a_xy))))
            return out

        kept = distances("A")
        assert min(kept) >= 0.2 and max(kept) > 0.5  # the region's far side still reached
        assert min(distances("")) < 0.2  # without it, placements do come that close
    finally:
        scene.world.close()


def test_every_try_at_a_kept_free_place_fails_saying_so() -> None:
    scene = _scene("T")  # the table's own origin: a radius covering the whole region
    try:
        w, held = scene.world, _holding_b(scene)
        args = {"object": "B", "support": "T", "clearance": 0.002, "lift": 0.0,
                "avoid": "T", "avoid_radius": 0.5, "spread": np.pi, "tries": 10,
                "check_final": 0}
        with pytest.raises(SampleFailure, match="10 of them at places kept free"):
            SAMPLERS["place_in_region"].fn(w, held, np.random.default_rng(0), args)
    finally:
        scene.world.close()


def test_an_unknown_avoided_body_is_named_at_its_key_path() -> None:
    from hcsp.core.errors import SceneError

    with pytest.raises(SceneError, match=r"hierarchy\.params\.args\.avoid: unknown body 'Z'"):
        _scene("A Z")
