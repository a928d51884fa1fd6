# Pick and place with base movement (thesis §4.1, Fig. 4.1; the task of §5.4).
#
# A mobile Panda drives to the glass on table_1, grasps it, tucks its arm,
# drives to table_2 and places the glass there. Plan it with
#
#     hcsp plan scenes/pick_and_place.yaml [--strategy normalized] [--seed 3] [--json out.json]
#
# Scene files are plain data: every `type`, `sampler` and model name below is
# looked up in hcsp's registries (nothing is evaluated). The format is
# documented in hcsp/scene/__init__.py; `hcsp plan --help` lists the rest.

name: pick_and_place
description: >-
  Thesis §4.1: move a glass from one table to the other with a mobile
  manipulator; the base poses, grasps and placements are sampled during search.

domain:
  type: manipulation
  params:
    robot:
      base: [-1.6, -1.4, 0.0]   # x, y (m), theta (rad) of the base on the floor
      arm: null                 # null: the tuck configuration
      gripper: 0.04             # opening of each finger (m): fully open
    bodies:
      # static bodies; pybullet_data's table: a 1.5 x 1.0 m slab, top at z = 0.625
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: table_2, urdf: "pybullet_data:table/table.urdf", pose: [2.6, 2.2, 0.0, 0, 0, 0]}
      # the movable glass (assets/objects/glass: origin at its bottom centre)
      - name: glass
        urdf: "assets:glass"
        pose: [0.5, 0.25, 0.626, 0, 0, 0]   # x y z roll pitch yaw: 1 mm above the top
        movable: true
    motion:                     # defaults for every planned edge
      planner: rrtconnect       # any OMPL geometric planner: rrt, prm, bitrrt, kpiece1, ...
      max_checks: 20000         # collision checks per planner call (a deterministic budget)
      time_limit: 5.0           # seconds per planner call (a safety net)
      simplify: true
      resolution: 0.02          # collision-check step along edges (rad or m)
      max_step: 0.05            # largest joint change between waypoints (rad or m)

# Fig. 4.1: drive, grasp, tuck, drive, place.
hierarchy:
  type: sequence
  name: pick_and_place
  children:
    - type: sampled_pose_set        # §3.2.3 with a base sampler: an SE(2) base plan
      name: drive_to_glass
      params:
        sampler: base_near
        args: {target: glass, distance_min: 0.55, distance_max: 0.75}
    - type: sequence
      name: grasp
      children:
        - type: sampled_pose_set    # arm to a side grasp of the glass (IK + arm plan)
          name: reach_glass
          params:
            sampler: side_grasp
            args: {object: glass}
        - type: hand                # §3.2.5: close the fingers onto the glass
          name: close_hand
          params: {opening: 0.034}
        - type: grasp               # virtual: the glass is held from here on
          name: grasp_glass
          params: {object: glass}
    - type: plan_configuration      # §3.2.1: arm to a carrying configuration
      name: tuck_arm
      params: {group: arm, goal: carry_side}   # holds the glass upright
    - type: sampled_pose_set
      name: drive_to_table
      params:
        sampler: base_near
        args: {target: table_2, distance_min: 0.45, distance_max: 0.8}
    - type: sequence
      name: place
      children:
        - type: sampled_pose_set    # arm to a pose that sets the glass on table_2's top
          name: place_glass
          params:
            sampler: place_on_surface
            args: {object: glass, surface: table_2}
        - type: hand
          name: open_hand
          params: {opening: 0.04}
        - type: release             # virtual: the glass rests on table_2
          name: release_glass
          params: {object: glass}

defaults:
  strategy: mcts
  seed: 0
  budget: 2000
  time_limit: 60
  parallel: tree      # hcsp plan --workers N: measured best here (docs: parallel search)
