# Symbolic table rearrangement (thesis §4.2; the PDDL action of §3.3.1).
#
# Blocks A, B and C stand on table T: A and B side by side, C on A. The goal
# On(A,T) ∧ On(C,T) ∧ NextTo(C,A) ∧ On(B,C) is planned symbolically by Fast
# Downward from the predicates evaluated on the start geometry; every step of
# the plan (GraspBlock(C), PlaceBlockNextToBlock(C,A,T), GraspBlock(B),
# PlaceBlockOnBlock(B,C)) is then planned geometrically with the manipulation
# actions: sampled grasps and placements, IK, OMPL arm motions. Plan it with
#
#     hcsp plan scenes/table_rearrangement.yaml [--seed 3] [--json out.json]
#
# The domain and problem are the .pddl files next to this file (they could be
# written inline instead, as YAML block scalars starting with "(").
# Scene files are plain data: every `type`, `sampler` and model name below is
# looked up in hcsp's registries (nothing is evaluated); `{block}` and the
# like are placeholders the PDDL action fills with object names.

name: table_rearrangement
description: >-
  Thesis §4.2: rearrange three blocks on a table with a Panda whose base is
  fixed beside it; the block sequence comes from a PDDL planner, every grasp
  and placement is sampled and planned.

domain:
  type: manipulation
  params:
    robot:
      base: [0.0, -0.85, 1.5707963]   # beside the table's -y edge, facing +y (m, rad)
      arm: null                       # the tuck configuration
      gripper: 0.04                   # fully open (m per finger)
    bodies:
      # pybullet_data's table: a 1.5 x 1.0 m slab, top at z = 0.625
      - {name: T, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      # 0.05 m cubes (assets/objects/block: origin at the bottom centre), 1 mm above
      # their support; A and B 0.09 m apart (NextTo), C on A
      - {name: A, urdf: "assets:block", pose: [-0.05, -0.25, 0.626, 0, 0, 0], movable: true}
      - {name: B, urdf: "assets:block", pose: [0.04, -0.25, 0.626, 0, 0, 0], movable: true}
      - {name: C, urdf: "assets:block", pose: [-0.05, -0.25, 0.677, 0, 0, 0], movable: true}
    workspace: [-1.5, 1.5, -1.5, 1.5]
    motion:
      planner: rrtconnect
      max_checks: 20000             # collision checks per planner call (deterministic budget)
      time_limit: 5.0
      simplify: true
      resolution: 0.02
      max_step: 0.05

hierarchy:
  type: pddl
  name: rearrange
  params:
    domain: table_rearrangement_domain.pddl
    problem: table_rearrangement_problem.pddl
    operators:
      # each template is an ordinary sub-hierarchy; {block}, {block1}, ... are the
      # operator's PDDL parameters, filled in with the grounding's objects
      GraspBlock:
        type: sequence
        children:
          - type: sampled_pose_set        # arm to a top grasp (IK + arm plan)
            name: reach
            params:
              sampler: block_top_grasp
              args: {object: "{block}"}
          - type: hand                    # close the fingers onto the block
            name: close
            params: {opening: 0.027}
          - type: grasp                   # virtual: the block is held from here on
            name: grasp
            params: {object: "{block}"}
      PlaceBlockOnBlock:
        type: sequence
        children:
          - type: sampled_pose_set        # arm to a pose that sets the block on block2
            name: place
            params:
              sampler: place_on_object
              args: {object: "{block1}", target: "{block2}"}
          - {type: hand, name: open, params: {opening: 0.04}}
          - {type: release, name: release, params: {object: "{block1}"}}
      PlaceBlockOnTable:
        type: sequence
        children:
          - type: sampled_pose_set
            name: place
            params:
              sampler: place_on_surface
              args: {object: "{block}", surface: "{table}", margin: 0.1, reach: 0.7}
          - {type: hand, name: open, params: {opening: 0.04}}
          - {type: release, name: release, params: {object: "{block}"}}
      PlaceBlockNextToBlock:
        type: sequence
        children:
          - type: sampled_pose_set        # beside block2 on the table, clear of the others
            name: place
            params:
              sampler: place_next_to
              args: {object: "{block1}", target: "{block2}", surface: "{table}"}
          - {type: hand, name: open, params: {opening: 0.04}}
          - {type: release, name: release, params: {object: "{block1}"}}

defaults:
  strategy: mcts
  seed: 0
  budget: 2000
  time_limit: 120
