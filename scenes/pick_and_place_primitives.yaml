# Pick and place among bodies given without URDF files (issue 24, deliverable 3).
#
# The task of scenes/pick_and_place.yaml (thesis §4.1, Fig. 4.1) with the same
# hierarchy and the same mobile Panda, in a world of primitives and meshes only:
# two box tables, a cylinder glass (the object moved), a movable plate mesh
# (assets/objects/plate/plate.obj, collision: its convex hull) and a static bin
# mesh (collision: its concave triangles). hcsp writes a URDF for each into the
# cache (~/.cache/hcsp/bodies, or $HCSP_CACHE/bodies). Plan it with
#
#     hcsp plan scenes/pick_and_place_primitives.yaml [--seed 3] [--json out.json]
#
# Primitives have their origin at the centre of their bottom face (a box
# [sx, sy, sz] spans z = 0 .. sz), meshes keep the mesh file's frame.

name: pick_and_place_primitives
description: >-
  Thesis §4.1's pick and place with a mobile manipulator, in a world of box,
  cylinder and mesh bodies (no URDF files): move the glass from one table to
  the other.

domain:
  type: manipulation
  params:
    robot:
      base: [-1.6, -1.4, 0.0]   # x, y (m), theta (rad) of the base on the floor
      arm: null                 # null: the tuck configuration
      gripper: 0.04             # opening of each finger (m): fully open
    bodies:
      # static boxes the size of pybullet_data's table (1.5 x 1.0 m, top at z = 0.625)
      - {name: table_1, box: [1.5, 1.0, 0.625], color: [0.62, 0.45, 0.30, 1.0],
         pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: table_2, box: [1.5, 1.0, 0.625], color: [0.62, 0.45, 0.30, 1.0],
         pose: [2.6, 2.2, 0.0, 0, 0, 0]}
      # the movable glass: a cylinder standing 1 mm above table_1's top
      # (mass: 1000 kg/m^3 times its volume, 0.34 kg)
      - name: glass
        cylinder: {radius: 0.03, length: 0.12}
        color: [0.70, 0.85, 0.95, 0.6]
        pose: [0.5, 0.25, 0.626, 0, 0, 0]
        movable: true
      # a movable plate (a mesh; movable meshes collide as their convex hull)
      - name: plate
        mesh: "assets:plate"
        color: [0.95, 0.95, 0.92, 1.0]
        mass: 0.35
        pose: [-0.35, -0.15, 0.626, 0, 0, 0]
        movable: true
      # a static bin on table_2's far corner, its concave triangles as they are
      # (a path relative to this file's folder)
      - name: bin
        mesh: ../assets/objects/bin/bin.obj
        scale: [0.8, 0.8, 0.6]
        collision: mesh
        color: [0.30, 0.45, 0.65, 1.0]
        pose: [3.1, 2.5, 0.626, 0, 0, 0]
    motion:                     # defaults for every planned edge
      planner: rrtconnect       # any OMPL geometric planner: rrt, prm, bitrrt, kpiece1, ...
      max_checks: 20000         # collision checks per planner call (a deterministic budget)
      time_limit: 5.0           # seconds per planner call (a safety net)
      simplify: true
      resolution: 0.02          # collision-check step along edges (rad or m)
      max_step: 0.05            # largest joint change between waypoints (rad or m)

# Fig. 4.1: drive, grasp, tuck, drive, place (as in pick_and_place.yaml).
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
