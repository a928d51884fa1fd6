"""Names shared by the recorder and the reader: format, timelines, entity paths, colours."""

from __future__ import annotations

#: what ``meta/run`` says a file is, and the layout version of its entities.
FORMAT = "hcsp-run"
FORMAT_VERSION = 2
#: the Rerun application id of every recording.
APPLICATION_ID = "hcsp"

ITERATION = "iteration"
PLANNING_TIME = "planning_time"
SOLUTION_TIME = "solution_time"

META_RUN = "meta/run"
META_SCENE = "meta/scene"
NODES = "tree/nodes"
GRAPH = "tree/graph"
STATS = "tree/stats"
LOCKS = "tree/locks"
ITERATIONS = "run/iterations"
COMMITTED = "run/committed"
RESULT = "run/result"
FAILURE_SUMMARY = "run/failure_summary"
FAILURES = "log/failures"
METRICS = "metrics"
#: the series of ``metrics`` (one ``Scalars`` row of these per iteration), in order.
METRIC_NAMES = ("nodes", "failed", "best_depth", "root_success")
WORLD = "world"

#: the node columns of ``tree/nodes`` (each row one node; the action path's names
#: joined by :data:`PATH_SEPARATOR`, the state and trajectory columns as
#: :mod:`hcsp.record.state_codec` writes them).
NODE_COLUMNS = (
    "node_id",
    "parent",
    "depth",
    "status",
    "action_path",
    "reason",
    "is_goal",
    "expandable",
    "can_grow",
    "state_layout",
    "state_values",
    "state_extra",
    "trajectory_group",
    "trajectory_virtual",
    "trajectory_duration_s",
    "trajectory_rows",
    "trajectory_cols",
    "trajectory_values",
    "planning_time_s",
)
#: node columns whose rows are lists of values (the others hold one value per row).
NODE_LIST_COLUMNS = ("state_values", "trajectory_values")
#: the columns of ``tree/stats``: per iteration, the policy's changes in order (a node
#: changed twice keeps its last row).
CHANGE_COLUMNS = ("node_id", "mu", "sigma")
#: the statistics the reader derives from them (:func:`hcsp.record.block.block_stats`).
STAT_COLUMNS = ("node_id", "alpha", "beta", "mu", "sigma", "score", "visits")

# status colours (RGB), the workbench's palette
ROOT_RGB = (31, 119, 220)
SUCCEEDED_RGB = (46, 160, 67)
FAILED_RGB = (214, 39, 40)
GOAL_RGB = (255, 140, 0)
LOCKED_RGB = (150, 150, 150)

PATH_SEPARATOR = "\x1f"
