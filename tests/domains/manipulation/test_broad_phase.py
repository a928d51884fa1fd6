"""The sphere broad phase: covers hold their shapes, batch FK is pybullet's, and it never
calls a configuration free that pybullet finds in collision (>= 100,000 per shipped robot).

The comparison (:func:`hcsp.bench.broad_phase_soundness.compare_with_pybullet`) draws
uniform configurations and near-contact ones (contact crossings bracketed by
bisection, jittered by a few mm of joint motion) and checks each with both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hcsp.bench.broad_phase_soundness import compare_with_pybullet
from hcsp.core.state import Attachment
from hcsp.domains.manipulation.broad_phase import broad_phase
from hcsp.domains.manipulation.ompl_batch_motion import bisection_order, so2_interpolate
from hcsp.domains.manipulation.sphere_cover import cover_convex, cover_triangles
from hcsp.scene import load_scene

REPO = Path(__file__).resolve().parents[3]
#: the robots the shipped scenes name, each with a scene that uses it
ROBOT_SCENES = {
    "mobile_panda": "pick_and_place.yaml",
    "kuka_iiwa": "pick_and_place_iiwa.yaml",
    "xarm6": "pick_and_place_xarm.yaml",
}


def _inside(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None] - centers[None], axis=-1) - radii
    return (d <= 1e-12).any(axis=1)


def test_a_convex_cover_holds_every_point_of_the_hull() -> None:
    rng = np.random.default_rng(0)
    for _ in range(5):
        pts = rng.normal(size=(40, 3)) * [0.2, 0.05, 0.1]
        cover = cover_convex(pts, cell=0.03, max_spheres=32)
        w = rng.dirichlet(np.ones(len(pts)) * 0.05, size=4000)  # near the vertices too
        assert _inside(np.concatenate([w @ pts, pts]), cover.centers, cover.radii).all()


def test_a_triangle_cover_holds_every_point_of_the_surface() -> None:
    rng = np.random.default_rng(1)
    v = rng.uniform(-0.2, 0.2, (30, 3))
    f = rng.integers(0, 30, (40, 3))
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    cover = cover_triangles(v, f, cell=0.04)
    w = rng.dirichlet(np.ones(3), size=(len(f), 200))
    pts = np.einsum("tkj,tji->tki", w, v[f]).reshape(-1, 3)
    assert _inside(pts, cover.centers, cover.radii).all()


def test_bisection_order_is_ompls() -> None:
    # DiscreteMotionValidator: queue (1, n-1), check the middle, queue both halves
    assert bisection_order(8).tolist() == [4, 2, 6, 1, 3, 5, 7]
    assert bisection_order(2).tolist() == [1]
    assert sorted(bisection_order(37).tolist()) == list(range(1, 37))
    # the short way round, wrapped into [-pi, pi)
    v = so2_interpolate(3.0, -3.0, np.array([0.0, 0.25, 1.0]))
    np.testing.assert_allclose(v, [3.0, 3.0 + 0.25 * (2 * np.pi - 6.0), -3.0], atol=1e-12)


@pytest.fixture(scope="module")
def panda():
    scene = load_scene(REPO / "scenes" / ROBOT_SCENES["mobile_panda"])
    yield scene
    scene.world.collision.close()


def test_batch_fk_is_pybullets(panda) -> None:
    world, start = panda.world, panda.start_state
    bp = broad_phase(world.collision, start, "arm")
    rng = np.random.default_rng(2)
    space = world.space("arm")
    for q in rng.uniform(space.lower, space.upper, (5, space.lower.size)):
        world.collision.apply(start.with_parts(arm=q))
        R, p = bp.fk.frames(q[None])
        for link in ("panda_link3", "panda_hand", "panda_leftfinger"):
            slot, T = bp.fk.anchor(link)
            want = world.collision.link_transform(link)
            np.testing.assert_allclose(R[0, slot] @ T[:3, :3], want[:3, :3], atol=1e-6)
            np.testing.assert_allclose(p[0, slot] + R[0, slot] @ T[:3, 3], want[:3, 3],
                                       atol=1e-6)


def test_outside_the_limits_is_never_free(panda) -> None:
    world, start = panda.world, panda.start_state
    bp = broad_phase(world.collision, start, "arm")
    q = np.array([world.robot.tuck_arm] * 3, dtype=float)
    q[1, 0] = world.space("arm").upper[0] + 0.1
    free = bp.certainly_free(q)
    assert not free[1] and free[0] == free[2]


def _assert_sound(result, *, min_free: float) -> None:
    n = result.random + result.near
    assert result.false_free == 0, result
    assert result.colliding > 0.05 * n, result  # the comparison sees collisions
    assert result.free_by_filter > min_free * (n - result.colliding), result  # and clears


@pytest.mark.slow
@pytest.mark.parametrize("robot", sorted(ROBOT_SCENES))
def test_never_free_where_pybullet_collides(robot: str) -> None:
    scene = load_scene(REPO / "scenes" / ROBOT_SCENES[robot])
    try:
        result = compare_with_pybullet(scene.world, scene.start_state, "arm",
                                       random=60_000, near=40_000, seed=0)
    finally:
        scene.world.collision.close()
    print(robot, result)  # the counts, with pytest -s
    assert result.random + result.near >= 100_000
    _assert_sound(result, min_free=0.2)


@pytest.mark.slow
def test_never_free_holding_an_object_or_driving(panda) -> None:
    world, start = panda.world, panda.start_state
    held = start.attach(Attachment("glass", world.robot.tool_link,
                                   np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.02],
                                             [0, 0, 0, 1.0]])))
    _assert_sound(compare_with_pybullet(world, held, "arm", random=12_000, near=8_000,
                                        seed=1), min_free=0.1)
    _assert_sound(compare_with_pybullet(world, start, "base", random=12_000, near=8_000,
                                        seed=2), min_free=0.1)


@pytest.mark.slow
def test_never_free_among_primitives_and_a_concave_mesh() -> None:
    scene = load_scene(REPO / "scenes" / "pick_and_place_primitives.yaml")
    try:
        world = scene.world
        # the robot at table_2's +x edge, facing the concave bin on its corner
        start = scene.start_state.with_parts(base=np.array([3.7, 2.5, np.pi]))
        _assert_sound(compare_with_pybullet(world, start, "arm", random=12_000, near=8_000,
                                            seed=3), min_free=0.1)
    finally:
        scene.world.collision.close()


@pytest.mark.slow
def test_the_same_tree_with_batch_checks_on_and_off() -> None:
    import yaml

    from hcsp.scene import scene_from_dict

    data = yaml.safe_load((REPO / "scenes" / "pick_and_place.yaml").read_text())
    trees = {}
    for flag in (True, False):
        data["domain"]["params"].setdefault("motion", {})["batch_checks"] = flag
        scene = scene_from_dict(data, source=str(REPO / "scenes" / "pick_and_place.yaml"))
        try:
            assert scene.world.batch_checks is flag
            planner = scene.planner(strategy="mcts", seed=4)
            planner.run(budget=14, until_solved=False)
            trees[flag] = planner.tree.signature()
            if flag:
                assert scene.world.stats.filter_free > 0  # the broad phase did answer
        finally:
            scene.world.collision.close()
    assert trees[True] == trees[False]
