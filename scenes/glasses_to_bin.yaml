# Three glasses from a table into a bin (thesis §6.2, Fig. 6.2): the task the
# thesis interleaves planning and execution on.
#
# A Panda whose base stands still beside the table picks each glass from the
# side, lifts it to a carrying configuration, holds it over a free spot of the
# bin's opening, opens its hand and lets it drop: the glass lands upright on
# the bin's floor straight below (the `drop_into` action; the bin is deeper
# than the hand can reach into, see hcsp/domains/manipulation/drop_into.py). Grasps and
# spots over the bin are sampled during search, so the later glasses depend
# on where the earlier ones went. Plan it with
#
#     hcsp plan scenes/glasses_to_bin.yaml [--seed 3] [--json out.json]
#
# and compare the traversal policies of ch. 6 on it with
#
#     hcsp bench interleave --trials 30 --b 1,inf,dynamic
#
# Scene files are plain data: every `type`, `sampler` and model name below is
# looked up in hcsp's registries (nothing is evaluated). The format is
# documented in hcsp/scene/__init__.py.

name: glasses_to_bin
description: >-
  Thesis §6.2 (Fig. 6.2): move three glasses from a table into a bin with a
  Panda whose base stays beside the table; grasps and drop spots are sampled.

domain:
  type: manipulation
  params:
    robot:
      base: [0.0, -0.85, 1.5707963]   # beside the table's -y edge, facing +y (m, rad)
      arm: null                       # the tuck configuration
      gripper: 0.04                   # fully open (m per finger)
    bodies:
      # pybullet_data's table: a 1.5 x 1.0 m slab, top at z = 0.625
      - {name: table, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      # the bin (assets/objects/bin: origin at its bottom centre) at 0.7 scale:
      # 0.28 x 0.21 x 0.175 m outside, rim at z = 0.80, inside floor at z = 0.632
      - {name: bin, urdf: "assets:bin", pose: [0.30, -0.22, 0.626, 0, 0, 0], scale: 0.7}
      # glasses: 0.03 m radius, 0.12 m tall, 1 mm above the table top
      - {name: glass_1, urdf: "assets:glass", pose: [-0.12, -0.28, 0.626, 0, 0, 0], movable: true}
      - {name: glass_2, urdf: "assets:glass", pose: [-0.28, -0.20, 0.626, 0, 0, 0], movable: true}
      - {name: glass_3, urdf: "assets:glass", pose: [-0.02, -0.12, 0.626, 0, 0, 0], movable: true}
    workspace: [-1.5, 1.5, -1.5, 1.5]
    motion:
      planner: rrtconnect
      max_checks: 20000             # collision checks per planner call (a deterministic budget)
      time_limit: 5.0
      simplify: true
      resolution: 0.02
      max_step: 0.05

# A sequence of three pick-and-drops: reach, close, grasp, lift, over the bin,
# open, drop.
hierarchy:
  type: sequence
  name: glasses_to_bin
  children:
    - type: sequence
      name: glass_1
      children:
        - {type: sampled_pose_set, name: reach_1,
           params: {sampler: side_grasp, args: {object: glass_1}}}
        - {type: hand, name: close_1, params: {opening: 0.034}}
        - {type: grasp, name: grasp_1, params: {object: glass_1}}
        - {type: plan_configuration, name: lift_1, params: {group: arm, goal: carry_side}}
        - {type: sampled_pose_set, name: over_bin_1,
           params: {sampler: above_container, args: {object: glass_1, container: bin}}}
        - {type: hand, name: open_1, params: {opening: 0.04}}
        - {type: drop_into, name: drop_1, params: {object: glass_1, container: bin}}
    - type: sequence
      name: glass_2
      children:
        - {type: sampled_pose_set, name: reach_2,
           params: {sampler: side_grasp, args: {object: glass_2}}}
        - {type: hand, name: close_2, params: {opening: 0.034}}
        - {type: grasp, name: grasp_2, params: {object: glass_2}}
        - {type: plan_configuration, name: lift_2, params: {group: arm, goal: carry_side}}
        - {type: sampled_pose_set, name: over_bin_2,
           params: {sampler: above_container, args: {object: glass_2, container: bin}}}
        - {type: hand, name: open_2, params: {opening: 0.04}}
        - {type: drop_into, name: drop_2, params: {object: glass_2, container: bin}}
    - type: sequence
      name: glass_3
      children:
        - {type: sampled_pose_set, name: reach_3,
           params: {sampler: side_grasp, args: {object: glass_3}}}
        - {type: hand, name: close_3, params: {opening: 0.034}}
        - {type: grasp, name: grasp_3, params: {object: glass_3}}
        - {type: plan_configuration, name: lift_3, params: {group: arm, goal: carry_side}}
        - {type: sampled_pose_set, name: over_bin_3,
           params: {sampler: above_container, args: {object: glass_3, container: bin}}}
        - {type: hand, name: open_3, params: {opening: 0.04}}
        - {type: drop_into, name: drop_3, params: {object: glass_3, container: bin}}

defaults:
  strategy: mcts
  seed: 0
  budget: 2000
  time_limit: 60
