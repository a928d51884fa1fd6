# Pick and place with base movement (thesis §4.1) on another robot: pybullet_data's
# KUKA LBR iiwa on a planar base with a WSG 50 gripper composed onto its flange
# (assets/robots/kuka_iiwa.yaml: the whole description inline, no SRDF). It drives
# to the glass, grasps it from above, lifts it into the carrying configuration,
# drives to table_2 and sets it down there.
#
#     hcsp plan scenes/pick_and_place_iiwa.yaml [--seed 3] [--json out.json]

name: pick_and_place_iiwa
description: >-
  Thesis §4.1 with a mobile KUKA iiwa and a WSG 50 gripper: move a glass from one
  table to the other; base poses, top grasps and placements are sampled during search.

domain:
  type: manipulation
  params:
    robot:
      model: kuka_iiwa          # assets/robots/kuka_iiwa.yaml
      base: [-1.6, -1.4, 0.0]   # x, y (m), theta (rad) of the base on the floor
      arm: null                 # null: the tuck configuration
      gripper: null             # null: open
    bodies:
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: table_2, urdf: "pybullet_data:table/table.urdf", pose: [2.6, 2.2, 0.0, 0, 0, 0]}
      - name: glass
        urdf: "assets:glass"
        pose: [0.5, 0.25, 0.626, 0, 0, 0]
        movable: true
    motion:
      planner: rrtconnect
      max_checks: 20000
      time_limit: 5.0
      simplify: true
      resolution: 0.02
      max_step: 0.05

hierarchy:
  type: sequence
  name: pick_and_place
  children:
    - type: sampled_pose_set
      name: drive_to_glass
      params:
        sampler: base_near
        args: {target: glass, distance_min: 0.5, distance_max: 0.7}
    - type: sequence
      name: grasp
      children:
        - type: sampled_pose_set    # the gripper down over the glass (IK + arm plan)
          name: reach_glass
          params:
            sampler: top_grasp
            args: {object: glass, depth: 0.03}
        - type: hand                # each WSG finger travels 19 mm: pads 2 mm off the glass
          name: close_hand
          params: {opening: 0.019}
        - type: grasp
          name: grasp_glass
          params: {object: glass}
    - type: plan_configuration
      name: lift_glass
      params: {group: arm, goal: carry_top}
    - type: sampled_pose_set
      name: drive_to_table
      params:
        sampler: base_near
        args: {target: table_2, distance_min: 0.45, distance_max: 0.8}
    - type: sequence
      name: place
      children:
        - type: sampled_pose_set
          name: place_glass
          params:
            sampler: place_on_surface
            args: {object: glass, surface: table_2}
        - type: hand
          name: open_hand
          params: {opening: 0.0}
        - type: release
          name: release_glass
          params: {object: glass}

defaults:
  strategy: mcts
  seed: 0
  budget: 2000
  time_limit: 60
