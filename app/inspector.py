"""Markdown for the inspector: a tree node, and the policy's last selection.

Pure functions of plain data (call them with the session lock held: they read
the tree and the policy). The workbench puts the text into viser markdown.

* :func:`node_markdown` — one node: id, depth, status, the action path in the
  hierarchy, the iteration that created it, the edge's outcome and failure
  reason, its planning time, the state (every part rounded, object poses as
  position + quaternion, facts, held objects) and the policy's statistics.
* :func:`selection_markdown` — step-wise debugging: the candidates the policy
  weighed in its last choice, grouped by depth ("level"), with their weights
  (α, β, μ, σ and the Bayes-UCT2 score for MCTS) and the chosen one marked.

Words the browser tests read from the status text (``Iteration:``, ``Nodes:``,
``Failed:``, ``Solved:``, ``Updates:``) are never written here followed by a
colon, so the page has exactly one of each.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping

import numpy as np

from hcsp.core.action import given_up
from hcsp.core.policy import Policy, Selection
from hcsp.core.state import State
from hcsp.core.tree import EdgeStatus, TrajectoryTree

#: How the weights of known policies are headed (others: their own names).
WEIGHT_NAMES: dict[str, str] = {
    "alpha": "α",
    "beta": "β",
    "mu": "μ",
    "sigma": "σ",
    "score": "Bayes-UCT2",
    "prior": "prior μ",
    "children": "children",
    "visits": "visits",
    "probability": "probability",
    "times_selected": "times selected",
}
#: The columns of the candidates table for MCTS (the rest are in the node's statistics).
_MCTS_COLUMNS = ("alpha", "beta", "mu", "sigma", "score")
_STATUS_WORD = {
    EdgeStatus.SUCCEEDED: "succeeded",
    EdgeStatus.FAILED: "failed",
    EdgeStatus.PENDING: "pending",
}


def fmt(x: float, *, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant digits, ∞ and n/a spelled out."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if math.isinf(x):
        return "−∞" if x < 0 else "∞"
    if float(x).is_integer() and abs(x) < 1e9:
        return str(int(x))
    return f"{x:.{digits}g}"


def _values(v: np.ndarray, digits: int = 3) -> str:
    return ", ".join(f"{float(a):.{digits}f}" for a in np.asarray(v).reshape(-1))


def state_markdown(state: State, *, objects: Collection[str] = ()) -> str:
    """The state as a table: each part's values, object poses split, then facts and grasps.

    ``objects`` names the parts that are object poses ``(x, y, z, qx, qy, qz, qw)``
    in the world frame (metres); other parts are shown in their own units
    (radians for revolute joints, metres for positions).
    """
    rows = ["| part | values |", "|---|---|"]
    for name in sorted(state.parts):
        value = np.asarray(state.parts[name]).reshape(-1)
        if name in objects and value.size == 7:
            text = f"xyz ({_values(value[:3])}) m · quat xyzw ({_values(value[3:])})"
        else:
            text = _values(value)
        rows.append(f"| `{name}` | {text} |")
    lines = ["\n".join(rows)]
    facts = ", ".join(f"`{f}`" for f in sorted(state.facts)) or "none"
    lines.append(f"Facts — {facts}")
    held = ", ".join(f"`{obj}` by `{a.link}`" for obj, a in sorted(state.attachments.items()))
    lines.append(f"Held — {held or 'nothing'}")
    return "\n\n".join(lines)


def stats_markdown(stats: Mapping[str, float]) -> str:
    """The policy's statistics of a node as a two-column table ("no statistics" when empty)."""
    if not stats:
        return "no statistics"
    rows = [f"| {WEIGHT_NAMES.get(k, k)} | {fmt(float(v))} |" for k, v in stats.items()]
    return "\n".join(["| statistic | value |", "|---|---|", *rows])


def node_markdown(
    tree: TrajectoryTree,
    policy: Policy,
    node_id: int,
    *,
    solution: Collection[int] = (),
    objects: Collection[str] = (),
) -> str:
    """Everything about one node, as markdown (see the module docstring)."""
    if not 0 <= node_id < len(tree):
        return f"No node {node_id} (the tree has {len(tree)})."
    node = tree[node_id]
    status = _STATUS_WORD[node.status]
    tags = [t for t, on in (("goal", node.is_goal), ("on the solution", node_id in solution),
                            ("locked", node.locked), ("dead end", node.dead_end)) if on]
    path = " › ".join(f"`{a}`" for a in node.action_path) or "the start state (root)"
    traj = node.trajectory
    if node.parent is None:
        outcome = "root: the start state"
    elif node.failed:
        outcome = f"failed — {node.reason or 'no reason given'}"
    elif traj is not None:
        kind = "virtual step" if traj.virtual else f"{len(traj.waypoints)} waypoints"
        outcome = f"{status} — `{traj.group}`, {kind}, {traj.duration_s:.2f} s"
    else:
        outcome = status
    lines = [
        f"### Node {node_id}" + (f" ({', '.join(tags)})" if tags else ""),
        "| | |",
        "|---|---|",
        f"| depth | {node.depth} |",
        f"| parent | {node.parent if node.parent is not None else '—'} |",
        f"| status | {status} |",
        f"| action path | {path} |",
        f"| created at iteration | {node.iteration} |",
        f"| edge outcome | {outcome} |",
        *([f"| given up | {why} |"] if node.locked and (why := given_up(node.options)) else []),
        f"| planning time | {node.planning_time_s * 1e3:.3g} ms |",
        f"| children | {len(node.children)} |",
        f"| times selected | {node.times_selected} |",
        "",
        "**State**",
        "",
        state_markdown(node.state, objects=objects),
        "",
        f"**Policy statistics** ({policy.name})",
        "",
        stats_markdown(policy.node_stats(node_id)),
    ]
    return "\n".join(lines)


def _columns(selection: Selection) -> list[str]:
    keys: list[str] = []
    for cand in selection.candidates:
        keys.extend(k for k in cand.weights if k not in keys)
    if all(k in keys for k in _MCTS_COLUMNS):
        return list(_MCTS_COLUMNS)
    return keys


def selection_markdown(
    tree: TrajectoryTree, selection: Selection | None, *, iteration: int, policy_name: str = ""
) -> str:
    """The candidates of the policy's last choice, grouped by depth, the chosen one marked."""
    if selection is None:
        return "No selection yet: press **Step** to see which nodes the policy weighed."
    cols = _columns(selection)
    head = "| node | " + " | ".join(WEIGHT_NAMES.get(k, k) for k in cols) + " |"
    sep = "|---|" + "---|" * len(cols)
    by_depth: dict[int, list] = {}
    for cand in selection.candidates:
        depth = tree[cand.node_id].depth if 0 <= cand.node_id < len(tree) else -1
        by_depth.setdefault(depth, []).append(cand)
    out = [
        f"Iteration {iteration}: {policy_name} ({selection.rule}) chose node "
        f"**{selection.node_id}** among {len(selection.candidates)} candidates shown.",
    ]
    for depth in sorted(by_depth):
        out += ["", f"**Level {depth}**", "", head, sep]
        for cand in by_depth[depth]:
            node = f"▶ **{cand.node_id}**" if cand.chosen else str(cand.node_id)
            vals = " | ".join(fmt(float(cand.weights.get(k, float("nan"))), digits=3)
                              for k in cols)
            out.append(f"| {node} | {vals} |")
    if selection.rule == "bayes-ucb2":
        out += ["", "Bayes-UCT2 score = μ + sqrt(2 ln t)·σ (eq. 5.2); the highest is chosen. "
                "α, β: the node's Beta distribution (eq. 5.3); a node's prior μ and its "
                "children are in its statistics (select it)."]
    return "\n".join(out)

