"""An expansion as a plain-data job gives exactly what the in-process planner computes."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from hcsp.core.action import ExpansionContext
from hcsp.core.search import expand_option
from hcsp.core.state import Attachment, State
from hcsp.parallel import ExpansionJob, SceneSpec, decode_state, encode_state, run_job
from hcsp.parallel.jobs import ExpansionOutcome, WorkerScene
from hcsp.scene import load_scene, scene_from_dict
from tests.parallel.conftest import SCENES


def test_state_codec_is_exact_and_read_only() -> None:
    T = np.eye(4)
    T[0, 3] = -0.0
    s = State({"arm": [0.1, -0.0, np.nan], "p": [1e-300]}, frozenset({"On(A,T)"}),
              {"glass": Attachment("glass", "hand", T)})
    back = decode_state(pickle.loads(pickle.dumps(encode_state(s))))
    assert back.digest() == s.digest()
    assert back == s
    assert not back["arm"].flags.writeable
    assert not back.attachments["glass"].T_link_obj.flags.writeable


def _serial_jobs(scene, spec: SceneSpec, *, seed: int, iterations: int):
    """Grow a tree one step at a time, keeping each step's job and in-process outcome."""
    planner = scene.planner(seed=seed)
    index = {id(a): i for i, a in enumerate(scene.root.walk())}
    out = []
    for _ in range(iterations):
        exp = planner.propose()
        if exp is None:
            break
        source = planner.tree[exp.selection.node_id].state
        job = ExpansionJob.of(exp, source, node_id=len(planner.tree),
                              action_index=index[id(exp.option.primitive)], scene_key=spec.key)
        ctx = ExpansionContext(node_id=len(planner.tree), iteration=exp.iteration)
        sample, result = expand_option(exp.option, source, exp.rng, ctx)
        planner.commit(exp, sample, result, 0.0)
        out.append((job, sample, result))
        if planner.tree.solved:
            break
    return planner, out


def _same(outcome: ExpansionOutcome, sample, result) -> bool:
    s2, r2 = outcome.results()
    same_target = (s2.target is None) == (sample.target is None) and (
        sample.target is None or s2.target.digest() == sample.target.digest())
    same_reached = (r2.reached is None) == (result.reached is None) and (
        result.reached is None or r2.reached.digest() == result.reached.digest())
    same_traj = (r2.trajectory is None) == (result.trajectory is None) and (
        result.trajectory is None or r2.trajectory == result.trajectory)
    return (same_target and same_reached and same_traj and s2.reason == sample.reason
            and r2.ok == result.ok and r2.reason == result.reason)


@pytest.mark.slow
@pytest.mark.parametrize("scene_file,iterations", [("table_clearing.yaml", 40)])
def test_jobs_replay_in_any_order_on_a_fresh_build(scene_file: str, iterations: int) -> None:
    """Purity: every expansion of a serial run, re-run as a job on a *separately built*
    scene (as a worker does) in reverse order and then again shuffled, returns the very
    sample, trajectory and reason — the world's history in a worker does not matter."""
    scene = load_scene(SCENES / scene_file)
    spec = SceneSpec.from_scene(scene)
    _, steps = _serial_jobs(scene, spec, seed=5, iterations=iterations)
    assert len(steps) >= 20
    kinds = {r.ok for _, _, r in steps}
    assert kinds == {True, False}  # both outcomes are exercised
    built = scene_from_dict(spec.data, source=spec.source)
    ws = WorkerScene(built, built.root.walk())
    order = list(range(len(steps)))[::-1] + list(np.random.default_rng(0).permutation(len(steps)))
    mismatches = [k for k in order if not _same(run_job(steps[k][0], ws), *steps[k][1:])]
    assert mismatches == []


def test_a_job_naming_a_missing_primitive_is_a_lost_expansion(gates8, gates8_spec) -> None:
    planner = gates8.planner(seed=0)
    exp = planner.propose()
    job = ExpansionJob.of(exp, planner.tree.root.state, node_id=1, action_index=0,
                          scene_key=gates8_spec.key)  # index 0 is the root, a meta action
    ws = WorkerScene(gates8, gates8.root.walk())
    out = run_job(job, ws, worker="w")
    assert out.lost and not out.ok
    assert "no primitive" in out.reason and "hierarchy position 0" in out.reason
