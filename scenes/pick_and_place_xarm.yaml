# Pick and place on a fixed base: pybullet_data's UFactory xArm 6 with its gripper
# (assets/robots/xarm6.yaml: the URDF and an SRDF; the gripper's knuckles and
# fingers follow drive_joint through the URDF's <mimic> tags). The arm stands on
# table_1 at the edge it shares with table_2; it grasps the glass from the side and
# sets it down on table_2 behind it.
#
#     hcsp plan scenes/pick_and_place_xarm.yaml [--seed 3] [--json out.json]

name: pick_and_place_xarm
description: >-
  Pick and place with a fixed-base xArm 6 (URDF + SRDF): move a glass from table_1
  to table_2; grasps and placements are sampled during search.

domain:
  type: manipulation
  params:
    robot:
      model: xarm6                          # assets/robots/xarm6.yaml
      base: [0.0, 0.42, 0.628, 0, 0, 0]     # fixed: x y z roll pitch yaw, on table_1's top
      arm: null                             # null: the tuck configuration
      gripper: null                         # null: open (drive_joint 0)
    bodies:
      # pybullet_data's table: a 1.5 x 1.0 m slab, top at z = 0.625; table_2 touches
      # table_1 along y = 0.5
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: table_2, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 1.0, 0.0, 0, 0, 0]}
      - name: glass
        urdf: "assets:glass"
        pose: [0.2, 0.05, 0.626, 0, 0, 0]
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
    - type: sequence
      name: grasp
      children:
        - type: sampled_pose_set
          name: reach_glass
          params:
            sampler: side_grasp
            args: {object: glass}
        - type: hand                # drive_joint 0.2 rad: a 65 mm gap, 2.4 mm off the glass
          name: close_hand
          params: {opening: 0.2}
        - type: grasp
          name: grasp_glass
          params: {object: glass}
    - type: sequence
      name: place
      children:
        - type: sampled_pose_set
          name: place_glass
          params:
            sampler: place_on_surface
            args: {object: glass, surface: table_2, reach: 0.6}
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
