"""hcsp: hierarchical configuration-space task planning (Shapiro, CMU-CS-15-133, 2015).

The core (state, tree, actions, policies, search) imports only the standard
library and numpy; backends and the web app build on it.
"""

from hcsp.actions.general import (
    CheckpointAction,
    ParallelAction,
    Predicate,
    RepetitionAction,
    SequenceAction,
)
from hcsp.core.action import Action, MetaAction, PrimitiveAction
from hcsp.core.search import Planner, RunResult, StepResult
from hcsp.core.state import Attachment, State
from hcsp.core.trajectory import Trajectory
from hcsp.core.tree import EdgeStatus, Node, TrajectoryTree
from hcsp.policies import make_policy

__version__ = "0.1.0"

__all__ = [
    "Action",
    "Attachment",
    "CheckpointAction",
    "EdgeStatus",
    "MetaAction",
    "Node",
    "ParallelAction",
    "Planner",
    "Predicate",
    "PrimitiveAction",
    "RepetitionAction",
    "RunResult",
    "SequenceAction",
    "State",
    "StepResult",
    "Trajectory",
    "TrajectoryTree",
    "make_policy",
]
