"""§3.3.1 PDDL action, core only: a toy abstraction and a counting planner (no PDDL text)."""

from __future__ import annotations

from hcsp.actions.general import ParallelAction, SequenceAction
from hcsp.core.action import ExpansionContext, resolve_root
from hcsp.core.events import NodesLocked
from hcsp.core.search import Planner
from hcsp.domains.symbolic.action import PDDLAction, SymbolicPlan
from hcsp.policies import make_policy
from hcsp_app.inspector import node_markdown
from tests.toy import (
    AlwaysFail,
    FixedPolicy,
    Increment,
    Recorder,
    UniformSet,
    deepest_expandable,
    start,
    x_of,
)

CTX = ExpansionContext(node_id=0, iteration=0)


def at(state) -> frozenset:
    """The toy abstraction: the integer part of x is the one true atom."""
    return frozenset({("at", (str(int(x_of(state))),))})


class CountingPlanner:
    """``inc`` steps from at(k) up to at(goal); no plan from above the goal."""

    def __init__(self, goal: int = 3) -> None:
        self.goal = goal
        self.asked: list[frozenset] = []

    def plan(self, atoms: frozenset) -> SymbolicPlan:
        self.asked.append(atoms)
        (_, (k,)), = atoms
        if int(k) > self.goal:
            return SymbolicPlan(None, f"at({k}) is past the goal")
        return SymbolicPlan(tuple(("inc", ()) for _ in range(self.goal - int(k))), "solved")


def pddl(planner, **kw) -> PDDLAction:
    return PDDLAction(
        "plan", abstraction=at, planner=planner, operators={("inc", ()): Increment("inc")},
        goal_check=lambda atoms: "" if atoms == frozenset({("at", ("3",))}) else "not at 3",
        show_operator=lambda op: op[0], **kw,
    )


def test_delegates_to_the_plan_of_the_entry_state() -> None:
    action = pddl(CountingPlanner())
    tree_planner = Planner(action, start(1.0), FixedPolicy(deepest_expandable), seed=0)
    result = tree_planner.run(budget=10)
    tree = tree_planner.tree
    assert result.solved and result.iterations == 2
    assert [tree[i].action_path for i in tree.solution()[1:]] == [("plan", "inc")] * 2
    assert x_of(tree[tree.solution()[-1]].state) == 3.0
    assert action.planner_calls == 1 and action.plan_names(start(1.0)) == ["inc", "inc"]


def test_one_planner_call_per_distinct_symbolic_state() -> None:
    counting = CountingPlanner()
    action = pddl(counting)
    for x in (0.0, 0.2, 0.9, 0.5, 2.0, 2.7, 0.1):
        action.begin(start(x), CTX)
    assert action.planner_calls == 2
    assert counting.asked == [frozenset({("at", ("0",))}), frozenset({("at", ("2",))})]


def test_entries_from_many_start_states_share_cached_plans() -> None:
    # a first step samples x in [0, 3): the PDDL action is entered from many
    # configurations but only three symbolic states (Fig. 3.8's setting)
    counting = CountingPlanner()
    root = SequenceAction("task", [UniformSet("spread", lo=0.0, hi=2.999), pddl(counting)])
    tree_planner = Planner(root, start(0.0), make_policy("random"), seed=3)
    tree_planner.run(budget=200, until_solved=False)
    entries = [n for n in tree_planner.tree.nodes if n.action_path == ("task", "spread")]
    assert len(entries) > 5
    assert len(counting.asked) == len({at(n.state) for n in entries}) == 3
    # the sequence depends on the entry state: from at(0) three steps, from at(2) one
    names = {int(x_of(n.state)): root.children()[1].plan_names(n.state) for n in entries}
    assert names == {0: ["inc"] * 3, 1: ["inc"] * 2, 2: ["inc"]}


def test_no_plan_is_a_failed_edge_with_the_reason_and_the_search_goes_on() -> None:
    action = pddl(CountingPlanner(goal=3))
    root = ParallelAction("either", [action, Increment("other", by=10)])
    tree_planner = Planner(root, start(5.0), make_policy("random"), seed=0)
    tree_planner.run(budget=30, until_solved=False)
    failed = [n for n in tree_planner.tree.nodes if n.failed]
    assert failed and all(n.action_path == ("either", "plan", "no_plan") for n in failed)
    assert all(n.reason == "plan: no symbolic plan from " + action.show_atoms(at(start(5.0)))
               + ": at(5) is past the goal" for n in failed)
    assert tree_planner.tree.solved  # through the other branch


def test_a_planner_that_raises_only_fails_edges() -> None:
    class Broken:
        def plan(self, atoms):
            raise RuntimeError("solver crashed")

    tree_planner = Planner(pddl(Broken()), start(0.0), make_policy("mcts"), seed=0)
    result = tree_planner.run(budget=3, until_solved=False)
    assert result.iterations == 3
    reasons = {n.reason for n in tree_planner.tree.nodes if n.failed}
    assert reasons == {"plan: no symbolic plan from " + str(sorted(at(start(0.0))))
                       + ": the planner raised RuntimeError: solver crashed"}


def test_an_unbuilt_step_and_a_false_goal_are_failed_edges() -> None:
    # the plan needs 'inc', which has no action: step 1 fails with the reason
    action = PDDLAction("plan", abstraction=at, planner=CountingPlanner(), operators={},
                        unbuilt={("inc", ()): "its template failed"},
                        show_operator=lambda op: op[0])
    res = resolve_root(action, start(1.0), CTX)
    (option,) = res.options
    assert option.path == ("plan", "unbuilt")
    sample = option.primitive.sample(start(1.0), None, CTX)
    assert sample.target is None
    assert sample.reason == "plan: plan step 1 inc was not built: its template failed"
    # at the goal already: an empty plan, then the goal check decides
    at_goal = resolve_root(pddl(CountingPlanner()), start(3.0), CTX)
    assert at_goal.reaches_goal and not at_goal.options
    lying = PDDLAction("plan", abstraction=at, planner=CountingPlanner(goal=1), operators={},
                       goal_check=lambda atoms: "goal atoms false: at(3)")
    res = resolve_root(lying, start(1.0), CTX)
    assert not res.reaches_goal and res.options[0].path == ("plan", "goal_check")
    assert "after the plan, goal atoms false: at(3)" in res.options[0].primitive.reason


class ShortPlanner(CountingPlanner):
    """Plans one ``inc`` too few: the goal check fails after the plan."""

    def plan(self, atoms: frozenset) -> SymbolicPlan:
        self.asked.append(atoms)
        (_, (k,)), = atoms
        return SymbolicPlan(tuple(("inc", ()) for _ in range(max(1, self.goal - int(k) - 1))),
                            "solved")


def test_rounds_plan_again_from_the_state_reached() -> None:
    for rounds, solved in ((1, False), (2, True)):
        short = ShortPlanner()
        action = pddl(short, rounds=rounds)
        tree_planner = Planner(action, start(0.0), FixedPolicy(deepest_expandable), seed=0)
        result = tree_planner.run(budget=20)
        assert result.solved is solved
        # round 2 asks from where round 1 stopped (at 2), and ends at 3
        asked = [next(iter(a))[1][0] for a in short.asked]
        assert asked == (["0"] if rounds == 1 else ["0", "2"])


class TwoWayPlanner(CountingPlanner):
    """Alternatives: a plan that stops short of the goal, and one that reaches it."""

    def alternatives(self, atoms: frozenset) -> list[SymbolicPlan]:
        (_, (k,)), = atoms
        n = self.goal - int(k)
        return [SymbolicPlan(tuple(("inc", ()) for _ in range(n - 1)), "short"),
                SymbolicPlan(tuple(("inc", ()) for _ in range(n)), "exact")]


def test_alternative_plans_are_branches_of_one_node() -> None:
    action = pddl(TwoWayPlanner())
    assert len(resolve_root(action, start(0.0), CTX).options) == 2  # one per alternative
    tree_planner = Planner(action, start(0.0), make_policy("random"), seed=0)
    result = tree_planner.run(budget=200)
    assert result.solved and action.planner_calls == 2
    assert x_of(tree_planner.tree[tree_planner.tree.solution()[-1]].state) == 3.0


class DetourPlanner(CountingPlanner):
    """Alternatives: ``inc`` then the never-plannable ``jump``, or ``inc`` to the goal."""

    def alternatives(self, atoms: frozenset) -> list[SymbolicPlan]:
        (_, (k,)), = atoms
        return [SymbolicPlan((("inc", ()), ("jump", ())), "detour"),
                SymbolicPlan(tuple(("inc", ()) for _ in range(self.goal - int(k))), "exact")]


def detour(planner, **kw) -> PDDLAction:
    return PDDLAction(
        "plan", abstraction=at, planner=planner,
        operators={("inc", ()): Increment("inc"), ("jump", ()): AlwaysFail("jump", "no way")},
        goal_check=lambda atoms: "" if atoms == frozenset({("at", ("3",))}) else "not at 3",
        show_operator=lambda op: op[0], **kw)


def jump_failures(tree) -> int:
    return sum(1 for n in tree if n.failed and n.action_path == ("plan", "jump"))


def test_an_alternative_whose_step_only_fails_is_given_up_and_its_nodes_locked() -> None:
    action = detour(DetourPlanner(), abandon_after=4)
    events = Recorder()
    tree_planner = Planner(action, start(0.0), make_policy("random"), seed=1, observers=[events])
    tree_planner.run(budget=300, until_solved=False)
    tree = tree_planner.tree
    assert jump_failures(tree) == 4  # never tried again once given up
    (locked,) = events.of(NodesLocked)
    assert locked.checkpoint == "gave up" and tree[locked.at_node].failed
    assert "alternative 1 of 2: its step 2 jump failed 4 times and never succeeded " \
           "(last: no way)" in locked.reason
    assert locked.node_ids and all(tree[i].locked for i in locked.node_ids)
    assert all(tree[i].action_path == ("plan", "inc") for i in locked.node_ids)
    assert tree.solved
    # the workbench's node inspector says why a node was locked
    text = node_markdown(tree, tree_planner.policy, locked.node_ids[0])
    assert "| given up | plan: gave up the plan to goal alternative 1 of 2" in text
    # without giving up, the same search keeps trying the jump
    again = Planner(detour(DetourPlanner()), start(0.0), make_policy("random"), seed=1)
    again.run(budget=300, until_solved=False)
    assert jump_failures(again.tree) > 4


def test_the_only_plan_is_never_given_up() -> None:
    class OnlyDetour(DetourPlanner):
        def alternatives(self, atoms):
            return super().alternatives(atoms)[:1]

    events = Recorder()
    tree_planner = Planner(detour(OnlyDetour(), abandon_after=1), start(0.0),
                           make_policy("random"), seed=1, observers=[events])
    tree_planner.run(budget=50, until_solved=False)
    assert jump_failures(tree_planner.tree) > 1 and not events.of(NodesLocked)


def test_rewinding_forgets_what_was_learned_since_the_mark() -> None:
    action = detour(DetourPlanner(), abandon_after=2)
    tree_planner = Planner(action, start(0.0), FixedPolicy(deepest_expandable), seed=0)
    tree_planner.step()
    before = action.learned()
    mark = tree_planner.mark()
    tree_planner.run(budget=40, until_solved=False)
    assert action.learned() != before
    tree_planner.rewind(mark)
    assert action.learned() == before
    # and a new planner on the same hierarchy starts from nothing
    Planner(action, start(0.0), FixedPolicy(deepest_expandable), seed=0)
    assert action.learned() == ({}, set(), {})


class HalvesPlanner(CountingPlanner):
    """From at(0): half, half (to 1), inc (to 2), half, half (to 3)."""

    def plan(self, atoms: frozenset) -> SymbolicPlan:
        self.asked.append(atoms)
        return SymbolicPlan((("half", ()), ("half", ()), ("inc", ()), ("half", ()),
                             ("half", ())), "solved")


def halves(**kw) -> PDDLAction:
    return PDDLAction(
        "plan", abstraction=at, planner=HalvesPlanner(),
        operators={("inc", ()): Increment("inc"), ("half", ()): Increment("half", by=0.5)},
        goal_check=lambda atoms: "" if atoms == frozenset({("at", ("3",))}) else "not at 3",
        show_operator=lambda op: op[0], **kw)


def test_commit_after_locks_every_attempt_at_the_steps_since_the_last_commit() -> None:
    events = Recorder()
    tree_planner = Planner(halves(commit_after=frozenset({"inc"})), start(0.0),
                           make_policy("random"), seed=3, observers=[events])
    assert tree_planner.run(budget=400).solved
    tree = tree_planner.tree
    (commit,) = events.of(NodesLocked)  # one inc in the plan: one commit
    assert commit.checkpoint == "plan"
    reached = tree[commit.at_node]
    assert reached.action_path == ("plan", "inc") and reached.depth == 3
    # everything grown before it — the two halves' other attempts, the root — is locked,
    # and only its subtree grows from then on
    assert set(commit.node_ids) == set(range(commit.at_node))
    assert len(commit.node_ids) > 3  # there were other attempts to lock
    assert all(tree[i].locked for i in commit.node_ids)
    assert commit.at_node in tree.solution()
    # without commit_after the same search locks nothing
    again = Recorder()
    Planner(halves(), start(0.0), make_policy("random"), seed=3, observers=[again]).run(
        budget=400)
    assert not again.of(NodesLocked)
