# A scene file: a world to plan in, an action hierarchy, planning defaults.
# It is plain YAML data: every name below is looked up in hcsp's registries
# (nothing is evaluated). Unknown keys are errors. Run it with
#
#     hcsp plan scenes/gates_8.yaml [--strategy random] [--seed 3] [--json out.json]
#
# The full format is documented in hcsp/scene/__init__.py.

name: gates_8
description: >-
  Gate traversal (thesis §5.3, Fig. 5.2): cross 8 walls left to right, landing
  in an unseen opening of each wall; a move from p samples U[p - c, p + c].

# The world: a registered domain type and its parameters.
domain:
  type: gates
  params:
    walls: 8            # number of walls (int >= 1)
    world_seed: 0       # seed the openings are drawn with (the world, not the planner)
    c: 0.12             # half-width of a move's sampling interval
    gates_per_wall: 3   # openings per wall
    gate_fraction: 0.2  # fraction of each wall that is open

# The action hierarchy: nested action mappings. Each has a `type`, an optional
# unique `name` (default: type@position), its `params`, and sub-actions beside
# the params (`child:` for repetition/checkpoint, `children:` for
# sequence/parallel).
hierarchy:
  type: repetition
  name: traverse
  params:
    until: passed_all_walls  # a registered predicate: the goal set
    max_repeats: 8           # one move per wall
  child:
    type: gate_move          # the primitive: one transition to the next wall
    name: move

# How `hcsp plan` runs the scene unless flags say otherwise.
defaults:
  strategy: mcts      # mcts | normalized | random | backtracking
  seed: 0             # the planner's seed: same scene + seed => same tree
  budget: 10000       # maximum iterations
  time_limit: null    # maximum planning seconds (null: no limit)
