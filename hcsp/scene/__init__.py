"""Scene files: a world, an action hierarchy and planning defaults, as YAML data.

A scene is a YAML mapping with these top-level keys (any other key is an
error, at every level)::

    name: gates_3                    # required: a non-empty string
    description: Three walls.        # optional: free text
    domain:                          # required: which world to build
      type: gates                    #   a registered domain (hcsp.scene.DOMAINS)
      params:                        #   its parameters (schema: DomainType.params)
        walls: 3
        world_seed: 0
    hierarchy:                       # required: the root action
      type: repetition               #   a registered action type (hcsp.scene.ACTIONS)
      name: traverse                 #   optional, unique in the scene
      params:                        #   the type's plain parameters
        until: passed_all_walls      #     a predicate: a registered name
        max_repeats: 3
      child:                         #   sub-actions sit beside params:
        type: gate_move              #     `child:` one mapping, `children:` a list
        name: move
    defaults:                        # optional: how `hcsp plan` runs it
      strategy: mcts                 #   mcts | normalized | random | backtracking
      seed: 0                        #   the planner's seed (not the world's)
      budget: 10000                  #   maximum iterations
      time_limit: null               #   maximum planning seconds, null = none

An action mapping has the keys ``type`` (required), ``name`` (optional),
``params`` (optional mapping) and the sub-action keys its type declares
(``children`` for sequence and parallel, ``child`` for repetition and
checkpoint). An action without a name is named after its type and position:
the root after its type (``repetition``), the others ``type@path``, e.g.
``gate_move@child`` or ``gate_move@children[1]`` (``@`` is reserved for these
names). Parameters left out take their defaults; required ones must be given.

The built-in types (more come from other domains, see
:mod:`hcsp.scene.registry`):

* domain ``gates`` (§5.3): ``walls`` (int >= 1, required), ``world_seed``
  (int >= 0, default 0), ``c`` (float > 0, default 0.12), ``gates_per_wall``
  (int >= 1, default 3), ``gate_fraction`` (float in (0, 1], default 0.2);
* actions ``sequence`` (children), ``parallel`` (children; params ``weights``:
  the relative chance of each child, default equal), ``repetition``
  (child; params ``until``: predicate, ``max_repeats``: int >= 1, default
  1000), ``checkpoint`` (child) — §3.1 — and ``gate_move`` (gates only);
* action ``automata`` (§3.3.2): ``children`` are the nodes (each child's
  ``name`` is its node name); ``params.transitions`` is a list of rules
  ``{from, to, when}`` tried in order — a configuration produced by node
  ``from`` (``start`` for entering ones) goes to node ``to`` (``goal`` to
  leave) when ``when`` holds (``always``, a registered predicate, or
  ``not NAME``); ``max_rounds`` (int >= 1, default 100) bounds the loop;
* predicate ``passed_all_walls`` (gates only);
* domain ``manipulation`` (§3.2, §4.1; see ``scenes/pick_and_place.yaml``):
  ``robot`` (``base``, ``arm``, ``gripper``), ``bodies`` (a list of ``name``,
  ``urdf``, ``pose``, ``scale``, ``movable``), ``workspace``, ``motion``
  (``planner``, ``time_limit``, ``simplify``, ``resolution``, ``max_step``),
  ``acm_samples``; its actions ``plan_configuration``, ``pose``,
  ``sampled_pose_set`` (with a named pose sampler and its ``args``), ``tsr``,
  ``hand``, ``grasp`` and ``release`` (:mod:`hcsp.scene.manipulation`);
  its pose samplers include ``block_top_grasp``, ``place_on_object`` and
  ``place_next_to`` for blocks (:mod:`hcsp.manipulation.samplers_blocks`);
* action ``pddl`` (§3.3.1, any domain with geometric predicates; see
  ``scenes/table_rearrangement.yaml`` and :mod:`hcsp.scene.symbolic`):
  ``domain`` and ``problem`` (PDDL text inline, or ``.pddl`` file names
  relative to the scene file), ``operators`` (a *templates* parameter:
  operator name -> an action mapping whose strings may hold the operator's
  parameters as ``{param}`` placeholders, ``{{``/``}}`` for literal braces;
  each grounding is validated and built like any sub-action, named e.g.
  ``GraspBlock(C)``), ``time_limit`` (s, default 30) and ``check_goal``
  (default true). The PDDL predicates are decided from geometry by the
  registered geometric predicates (:mod:`hcsp.symbolic.atoms`; the
  manipulation domain's ``On``, ``NextTo``, ``RobotIsGrasping``,
  ``Graspable`` are in :mod:`hcsp.manipulation.predicates`); PDDL objects
  are the scene's bodies, names compared case-insensitively;
* table clearing (§4.3, manipulation domain; see ``scenes/table_clearing.yaml``):
  actions ``slide`` (push a held plate in a straight line along its table
  until it overhangs an ``edge``; params ``object``, ``edge``, ``overhang_min``,
  ``overhang_max``, ``lateral``, ``step``, ``max_joint_step``) and
  ``cartesian_move`` (the tool by a world ``offset`` in a straight line); the
  predicate ``plate_at_edge`` (the body named ``plate`` rests upright,
  overhanging its table's edge by >= 0.04 m); pose samplers
  ``plate_top_contact``, ``plate_edge_grasp`` and ``place_clear_of_slide``
  (:mod:`hcsp.scene.table_clearing`);
* containers (§6.2, see ``scenes/glasses_to_bin.yaml`` and
  :mod:`hcsp.scene.containers`): a static body with the bin model
  (``assets:bin``, any ``scale`` and yaw) is a container; the hand sampler
  ``above_container`` (args ``object``, ``container``, ``clearance``,
  ``margin``, ``spacing``, ``spread``, ``reach``, ``tries``) holds the grasped
  object upright over a free spot of its opening, and the virtual action
  ``drop_into`` (params ``object``, ``container``, ``margin``, ``clearance``,
  ``max_tilt``) lets go: the object lands upright on the container's floor
  straight below, or the edge fails with what it would land in.

Problems raise :class:`SceneError`, whose message is one line naming the file
and the key path, e.g. ``scenes/x.yaml: hierarchy.children[1].type: unknown
action type 'foo' (known: automata, checkpoint, gate_move, parallel, pddl,
repetition, sequence)``. Files are parsed as plain data (a YAML SafeLoader) and nothing in
them is evaluated or imported.

Use::

    scene = load_scene("scenes/gates_3.yaml")
    planner = scene.planner(strategy="mcts", seed=1)
    result = planner.run(budget=scene.defaults.budget, until_solved=True)
"""

from hcsp.scene import builtin as _builtin  # registers the built-in types
from hcsp.scene import containers as _containers  # registers above_container, drop_into
from hcsp.scene import manipulation as _manipulation  # registers (lazy backends)
from hcsp.scene import symbolic as _symbolic  # registers the PDDL action (lazy backends)
from hcsp.scene import table_clearing as _table_clearing  # registers (§4.3)
from hcsp.scene.errors import SceneError
from hcsp.scene.files import dump_scene, read_scene_data
from hcsp.scene.loader import Scene, SceneDefaults, default_specs, load_scene, scene_from_dict
from hcsp.scene.registry import (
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

del _builtin, _containers, _manipulation, _symbolic, _table_clearing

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
