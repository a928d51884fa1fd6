"""Speculating that a long iteration fails (:mod:`hcsp.parallel.speculation`):
rewinding restores tree and policy exactly, a confirmed speculation settles into the
sequential tree, a refuted one leaves no trace — in process, on local workers and on
Ray — and observers only ever see the sequential planner's events."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hcsp.core.events import NodeAdded, NodeSelected
from hcsp.core.search import ExpansionContext, expand_option
from hcsp.core.tree import EdgeStatus
from hcsp.parallel import FAULT_ENV, LocalBackend, SceneSpec, ShorteningDriver
from hcsp.parallel.driver import commit_timed
from hcsp.parallel.speculation import SPECULATIVE_REASON, Speculation, parse_speculate_after
from tests.parallel.conftest import assert_plan_usage_error, plan_pick
from tests.parallel.test_shortening_driver import _same_trajectories

POLICIES = ("random", "normalized", "backtracking", "mcts")


def _policy_stats(planner) -> list[dict[str, float]]:
    return [planner.policy.node_stats(i) for i in range(len(planner.tree))]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(before=st.integers(0, 40), ahead=st.integers(1, 30), policy=st.sampled_from(POLICIES),
       seed=st.integers(0, 3))
def test_rewind_restores_tree_policy_and_counters(gates8, before: int, ahead: int, policy: str,
                                                  seed: int) -> None:
    planner = gates8.planner(strategy=policy, seed=seed)
    planner.run(budget=before, until_solved=False)
    signature, stats = planner.tree.signature(), _policy_stats(planner)
    counts = [(n.times_selected, list(n.children), n.locked) for n in planner.tree]
    state = (planner.iteration, planner.tree.failed_count, list(planner.tree.goal_ids))
    mark = planner.mark()
    planner.run(budget=ahead, until_solved=False)
    assert len(planner.tree) > len(signature)  # it did grow
    planner.rewind(mark)
    assert planner.tree.signature() == signature and _policy_stats(planner) == stats
    assert [(n.times_selected, list(n.children), n.locked) for n in planner.tree] == counts
    assert (planner.iteration, planner.tree.failed_count, list(planner.tree.goal_ids)) == state
    # and the search goes on exactly as if it had never left
    planner.run(budget=ahead, until_solved=False)
    fresh = gates8.planner(strategy=policy, seed=seed)
    fresh.run(budget=before + ahead, until_solved=False)
    assert planner.tree.signature() == fresh.tree.signature()
    assert _policy_stats(planner) == _policy_stats(fresh)


def _record(planner) -> list[tuple]:
    seen: list[tuple] = []

    def note(event) -> None:
        if isinstance(event, NodeAdded):
            seen.append(("added", event.iteration, event.node.signature()))
        elif isinstance(event, NodeSelected):
            seen.append(("selected", event.iteration, event.selection.node_id))
    planner.subscribe(note)
    return seen


def _speculating_run(scene, *, policy: str, seed: int, iterations: int,
                     pattern: list[int]) -> tuple[object, list[tuple], int, int]:
    """Grow ``iterations`` as the driver does: each expansion computed when it is
    proposed (a worker's job), its commit held back while ``pattern[i % len]`` more
    iterations are speculated past it (0: none). Returns the planner, its events and
    how many speculations were confirmed and refuted."""
    planner = scene.planner(strategy=policy, seed=seed)
    events = _record(planner)
    planner.start()
    held = refuted = i = 0
    last = 0.0

    def expand(exp):
        source = planner.tree[exp.selection.node_id].state
        ctx = ExpansionContext(node_id=len(planner.tree), iteration=exp.iteration)
        return expand_option(exp.option, source, exp.rng, ctx)

    while planner.iteration < iterations:
        exp = planner.propose(announce=False)
        if exp is None:
            break
        sample, result = expand(exp)
        ahead = min(pattern[i % len(pattern)], iterations - planner.iteration)
        i += 1
        if ahead == 0:
            commit_timed(planner, exp, sample, result, 0.0, last)
            continue
        spec, last = Speculation.begin(planner, exp, last)
        assert planner.tree[spec.node_id].reason == SPECULATIVE_REASON
        for _ in range(ahead):
            nxt = planner.propose(announce=False)
            if nxt is None:
                break
            commit_timed(planner, nxt, *expand(nxt), 0.0, last)
        if not result.ok:
            spec.confirm(planner, sample, result, 0.0)
            held += 1
        else:
            spec.refute(planner, keep=lambda e: False)
            commit_timed(planner, exp, sample, result, 0.0, last)
            refuted += 1
    return planner, events, held, refuted


@pytest.mark.parametrize("policy", POLICIES)
def test_speculating_past_every_iteration_grows_the_sequential_tree(gates8, policy) -> None:
    serial = gates8.planner(strategy=policy, seed=3)
    serial_events = _record(serial)
    serial.run(budget=120, until_solved=False)
    planner, events, held, refuted = _speculating_run(gates8, policy=policy, seed=3,
                                                      iterations=120, pattern=[3])
    assert held > 0 and refuted > 0  # both ways taken on this failure-heavy scene
    assert planner.tree.signature() == serial.tree.signature()
    assert events == serial_events  # observers saw the sequential events, once each


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pattern=st.lists(st.integers(0, 6), min_size=1, max_size=5), seed=st.integers(0, 5),
       policy=st.sampled_from(POLICIES))
def test_any_speculation_pattern_grows_the_sequential_tree(gates8, pattern, seed, policy) -> None:
    serial = gates8.planner(strategy=policy, seed=seed)
    serial_events = _record(serial)
    serial.run(budget=80, until_solved=False)
    planner, events, _, _ = _speculating_run(gates8, policy=policy, seed=seed, iterations=80,
                                             pattern=pattern)
    assert planner.tree.signature() == serial.tree.signature()
    assert events == serial_events


def test_settle_failure_refuses_a_success(gates8) -> None:
    planner = gates8.planner(seed=0)
    planner.run(budget=30, until_solved=False)
    ok = next(n for n in planner.tree if n.parent is not None and not n.failed)
    from hcsp.core.action import PlanResult, Sample

    with pytest.raises(ValueError, match="only a failed edge settles"):
        planner.settle_failure(ok.id, Sample(None, "x"), PlanResult(False, reason="x"), 0.0)


def _slow_iterations(serial) -> tuple[int, int]:
    """The sequential tree's first failed iteration and the first arm-edge success
    after it (not the last iteration).

    The success comes after the failure because a speculation refuted leaves its
    speculative expansion running on a worker (an expansion cannot be interrupted):
    a slow success speculated on first could keep both workers busy through the
    slow failure, which then has no idle worker to be speculated on."""
    last = max(n.iteration for n in serial.tree)
    failed = next(n.iteration for n in serial.tree
                  if n.status is EdgeStatus.FAILED and n.iteration < last)
    moved = next(n.iteration for n in serial.tree if n.trajectory is not None
                 and n.trajectory.group == "arm" and failed < n.iteration < last)
    return failed, moved


def _speculating_driver(pick, backend, *, seed: int):
    # above every unfaulted expansion before the slow ones here (<= 0.25 s), well
    # below the fault's hold-up (1 s): only the slow iterations are speculated on
    driver = ShorteningDriver(pick.planner(seed=seed), backend, SceneSpec.from_scene(pick),
                              speculate_after_s=0.3)
    events = _record(driver.planner)
    result = driver.run(budget=400)
    backend.drain()
    return driver, result, events


@pytest.mark.slow
@pytest.mark.parametrize("backend_name", ["local", pytest.param("ray", marks=pytest.mark.ray)])
def test_slow_iterations_are_speculated_on_and_the_tree_is_sequential(pick, monkeypatch,
                                                                      backend_name) -> None:
    """Two iterations held up 1 s in the worker (``slow@N``): the one that fails is
    speculated past and confirmed, the one that succeeds is speculated past and taken
    back; the tree, the trajectories and the observers' events are the sequential ones."""
    serial = pick.planner(seed=1)
    serial_events = _record(serial)
    serial.run(budget=400, until_solved=True)
    failed, moved = _slow_iterations(serial)
    monkeypatch.setenv(FAULT_ENV, f"slow@{failed},slow@{moved}")
    if backend_name == "ray":
        ray = pytest.importorskip("ray")
        from hcsp.parallel.ray_backend import RayBackend

        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        try:
            with RayBackend(workers=2, timeout_s=60.0) as backend:
                backend.start(SceneSpec.from_scene(pick))
                driver, result, events = _speculating_driver(pick, backend, seed=1)
        finally:
            ray.shutdown()
    else:
        with LocalBackend(workers=2, timeout_s=60.0) as backend:
            backend.start(SceneSpec.from_scene(pick))
            driver, result, events = _speculating_driver(pick, backend, seed=1)
    assert result.solved and driver.tree.signature() == serial.tree.signature()
    _same_trajectories(driver.tree, serial.tree)
    assert events == serial_events
    assert result.speculation_held >= 1 and result.speculated - result.speculation_held >= 1
    assert result.speculative_dropped >= 1  # grown past the success, then taken back
    assert result.expansions == len(driver.tree) - 1 and result.lost == 0
    assert result.unshortened == result.shortening_lost == 0


@pytest.mark.slow
def test_no_speculation_when_off(pick, pick_local2, monkeypatch) -> None:
    serial = pick.planner(seed=1)
    serial.run(budget=400, until_solved=True)
    failed, _ = _slow_iterations(serial)
    monkeypatch.setenv(FAULT_ENV, f"slow@{failed}")
    driver = ShorteningDriver(pick.planner(seed=1), pick_local2, SceneSpec.from_scene(pick),
                              speculate_after_s=None)
    result = driver.run(budget=400)
    pick_local2.drain()
    assert result.speculated == 0 and driver.tree.signature() == serial.tree.signature()


@pytest.mark.slow
def test_a_time_limit_during_a_speculation_takes_it_back(pick, monkeypatch) -> None:
    """The run stops while a hung iteration is still out: the nodes grown past it go,
    and the tree is the sequential tree up to the iterations folded for real."""
    serial = pick.planner(seed=1)
    serial_events = _record(serial)
    serial.run(budget=400, until_solved=True)
    failed, _ = _slow_iterations(serial)
    monkeypatch.setenv(FAULT_ENV, f"hang@{failed}")
    with LocalBackend(workers=2, timeout_s=30.0) as backend:
        backend.start(SceneSpec.from_scene(pick))
        driver = ShorteningDriver(pick.planner(seed=1), backend, SceneSpec.from_scene(pick),
                                  speculate_after_s=0.05)
        events = _record(driver.planner)
        result = driver.run(budget=400, time_limit=4.0)
    assert result.stopped_by == "time_limit" and result.speculated >= 1
    assert result.abandoned == 1 and result.speculative_dropped >= 1
    assert len(driver.tree) == failed  # everything before the hung iteration, nothing after
    assert driver.tree.signature() == serial.tree.signature()[:failed]
    assert events == [e for e in serial_events if e[1] < failed]
    assert result.iterations == failed  # the abandoned one was proposed


def test_parse_speculate_after() -> None:
    assert parse_speculate_after("off") is None and parse_speculate_after("0.2") == 0.2
    assert parse_speculate_after("0") == 0.0
    for bad in ("-1", "nan", "soon"):
        with pytest.raises(ValueError, match="--speculate-after"):
            parse_speculate_after(bad)


@pytest.mark.slow
def test_plan_cli_reports_speculation_and_keeps_the_serial_plan(tmp_path,
                                                                pick_serial_plan) -> None:
    serial = pick_serial_plan
    eager = plan_pick(tmp_path, "--workers", "2", "--parallel", "shortening",
                      "--speculate-after", "0")
    par = eager["parallel"]
    assert par["speculate_after_s"] == 0.0 and par["speculated"] > 0
    assert eager["solution"] == serial["solution"]
    assert eager["iterations"] == serial["iterations"]
    for extra, words in ((["--workers", "2", "--parallel", "tree", "--speculate-after", "1"],
                          "--speculate-after belongs to the shortening schedule"),
                         (["--workers", "2", "--speculate-after", "x"],
                          "--speculate-after takes seconds >= 0 or off"),
                         (["--speculate-after", "0.2"], "--speculate-after needs --workers")):
        assert_plan_usage_error(tmp_path, extra, words)
