"""Names shared by the recorder and the reader: format, timelines, entity paths, colours."""

from __future__ import annotations

#: what ``meta/run`` says a file is, and the layout version of its entities.
FORMAT = "hcsp-run"
FORMAT_VERSION = 1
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
FAILURES = "log/failures"
METRICS = "metrics"
WORLD = "world"

#: the node columns of ``tree/nodes`` (each row one node; the action path's names
#: joined by :data:`PATH_SEPARATOR`, the state as :mod:`hcsp.record.state_codec` writes it).
NODE_COLUMNS = (
    "node_id",
    "parent",
    "depth",
    "status",
    "action_path",
    "reason",
    "is_goal",
    "expandable",
    "state",
    "state_extra",
    "trajectory",
    "planning_time_s",
)
#: the statistics columns of ``tree/stats``.
STAT_COLUMNS = ("node_id", "alpha", "beta", "mu", "sigma", "score", "visits")

# status colours (RGB), the workbench's palette
ROOT_RGB = (31, 119, 220)
SUCCEEDED_RGB = (46, 160, 67)
FAILED_RGB = (214, 39, 40)
GOAL_RGB = (255, 140, 0)
LOCKED_RGB = (150, 150, 150)

PATH_SEPARATOR = "\x1f"
