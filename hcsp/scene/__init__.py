"""Scene files: a world, an action hierarchy and planning defaults, as YAML data.

The file format and every registered domain, action type, predicate, pose
sampler and geometric predicate with its parameters are documented on the
generated page ``docs/reference/scene-files.md`` (:mod:`hcsp.scene.reference`
renders it from the registries when the documentation site is built).

Files are parsed as plain data (a YAML SafeLoader); names are looked up in the
registries of :mod:`hcsp.core.registry`, which importing this package fills with
every built-in type, and nothing in a file is evaluated or imported. Problems
raise :class:`SceneError`: one line naming the file and the key path.

Use::

    scene = load_scene("scenes/gates_3.yaml")
    planner = scene.planner(strategy="mcts", seed=1)
    result = planner.run(budget=scene.defaults.budget, until_solved=True)
"""

# every built-in scene type, each registered by the package that owns it
from hcsp.actions import registration as _general  # sequence ... automata
from hcsp.core.errors import SceneError
from hcsp.core.registry import (
    ACTIONS,
    DOMAINS,
    PREDICATES,
    ActionType,
    BuildContext,
    BuiltDomain,
    DomainType,
    ParamSpec,
    PredicateType,
    Registry,
    register_action,
    register_domain,
    register_predicate,
    schemas,
)
from hcsp.domains.gates import registration as _gates
from hcsp.domains.manipulation import registration as _manipulation  # (lazy backends)
from hcsp.domains.manipulation import registration_containers as _containers  # §6.2
from hcsp.domains.manipulation import registration_table_clearing as _table_clearing  # §4.3
from hcsp.domains.symbolic import registration as _symbolic  # the PDDL action
from hcsp.scene.files import dump_scene, read_scene_data
from hcsp.scene.loader import Scene, SceneDefaults, default_specs, load_scene, scene_from_dict

del _general, _gates, _containers, _manipulation, _symbolic, _table_clearing

__all__ = [
    "ACTIONS",
    "DOMAINS",
    "PREDICATES",
    "ActionType",
    "BuildContext",
    "BuiltDomain",
    "DomainType",
    "ParamSpec",
    "PredicateType",
    "Registry",
    "Scene",
    "SceneDefaults",
    "SceneError",
    "default_specs",
    "dump_scene",
    "load_scene",
    "read_scene_data",
    "register_action",
    "register_domain",
    "register_predicate",
    "scene_from_dict",
    "schemas",
]
