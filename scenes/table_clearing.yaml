# Table clearing with reconfiguration (thesis §4.3, Fig. 4.2).
#
# The robot must end up holding the plate, but a plate can be grasped only at
# the table's edge: it must first be slid to the +x edge, and glasses in the
# slide's way must be moved first — possibly glasses blocking those. Nobody
# says which glasses or how many: a repetition tries, each time, either to
# move one glass or to slide the plate, and feeds every state in which the
# plate is not yet at the edge back into its own start set.
#
#     hcsp plan scenes/table_clearing.yaml [--seed 3] [--json out.json]
#
# This file: 4 glasses, two of them in the plate's way — glass_1 in the slide
# corridor and glass_2 in the corridor's far end (layout "2 blocking").
# scenes/table_clearing_blocked_0.yaml and _1.yaml are the same task with 0
# and 1 blocking glasses: only the glass poses differ. To change the number of
# glasses, add or remove a `glass_i` body and its `move_glass_i` branch (every
# branch is the same seven steps with the glass's name).
#
# As §4.3 assumes, the base stands where the arm reaches the table (it never
# drives). Scene files are plain data: every `type`, `sampler` and model name
# is looked up in hcsp's registries. Format: hcsp/scene/__init__.py.

name: table_clearing
description: >-
  Thesis §4.3: slide the plate to the table's edge, moving the glasses in its
  way first (a repetition of pick-and-place or slide), then grasp the plate
  by the rim that overhangs the edge.

domain:
  type: manipulation
  params:
    robot:
      base: [0.60, -0.85, 1.5707963]   # fixed beside table_1's -y side, facing +y
      arm: null                        # the tuck configuration
      gripper: 0.04
    bodies:
      # pybullet_data's table: a 1.5 x 1.0 m slab, top at z = 0.625 (legs are visual only)
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      # the plate (radius 0.11 m) slides along y = -0.15 to the +x edge (x = 0.75)
      - {name: plate, urdf: "assets:plate", pose: [0.28, -0.15, 0.626, 0, 0, 0], movable: true}
      # glasses (radius 0.03 m); the slide corridor is |y + 0.15| < 0.145, x > 0.28 - 0.145:
      # glass_1 stands in its middle, glass_2 where the plate ends; glass_3 and glass_4
      # are in nobody's way (but the search does not know that)
      - {name: glass_1, urdf: "assets:glass", pose: [0.50, -0.17, 0.626, 0, 0, 0], movable: true}
      - {name: glass_2, urdf: "assets:glass", pose: [0.66, -0.06, 0.626, 0, 0, 0], movable: true}
      - {name: glass_3, urdf: "assets:glass", pose: [-0.05, -0.30, 0.626, 0, 0, 0], movable: true}
      - {name: glass_4, urdf: "assets:glass", pose: [0.45, 0.10, 0.626, 0, 0, 0], movable: true}
    workspace: [-1.0, 1.5, -1.5, 1.0]
    motion:
      planner: rrtconnect
      max_checks: 20000
      time_limit: 5.0
      simplify: true
      resolution: 0.02
      max_step: 0.05

# Fig. 4.2: Sequence(Repetition(Parallel(move glass_1 .. glass_4, slide plate)), grasp plate)
hierarchy:
  type: sequence
  name: table_clearing
  children:
    - type: repetition
      name: clear_the_way               # until the plate overhangs the edge
      params: {until: plate_at_edge, max_repeats: 5}   # at most one more than glasses
      child:
        type: parallel
        name: move_a_glass_or_slide     # each repetition does one of these
        # a node picks its branch at random with these odds: sliding as often as
        # moving any glass (equal odds would try the slide only 1 time in 5)
        params: {weights: [1, 1, 1, 1, 4]}
        children:
          # -- pick and place glass_1 (§4.1 without the drive: the base is fixed) ----
          - type: sequence
            name: move_glass_1
            children:
              - {type: sampled_pose_set, name: reach_glass_1,
                 params: {sampler: side_grasp, args: {object: glass_1}}}
              - {type: hand, name: close_on_glass_1, params: {opening: 0.034}}
              - {type: grasp, name: grasp_glass_1, params: {object: glass_1}}
              - type: sampled_pose_set   # a free spot on the table, out of the slide's way
                name: place_glass_1
                params:
                  sampler: place_clear_of_slide
                  args: &place {object: glass_1, surface: table_1, plate: plate, edge: "+x",
                                spread: 1.2}
              - {type: hand, name: open_on_glass_1, params: {opening: 0.04}}
              - {type: release, name: release_glass_1, params: {object: glass_1}}
              - type: cartesian_move     # back the hand out along its approach axis
                name: retreat_from_glass_1
                params: &retreat {offset: [0.0, 0.0, -0.08], frame: tool}
          # -- pick and place glass_2 ----------------------------------------------------
          - type: sequence
            name: move_glass_2
            children:
              - {type: sampled_pose_set, name: reach_glass_2,
                 params: {sampler: side_grasp, args: {object: glass_2}}}
              - {type: hand, name: close_on_glass_2, params: {opening: 0.034}}
              - {type: grasp, name: grasp_glass_2, params: {object: glass_2}}
              - {type: sampled_pose_set, name: place_glass_2,
                 params: {sampler: place_clear_of_slide, args: {<<: *place, object: glass_2}}}
              - {type: hand, name: open_on_glass_2, params: {opening: 0.04}}
              - {type: release, name: release_glass_2, params: {object: glass_2}}
              - {type: cartesian_move, name: retreat_from_glass_2, params: *retreat}
          # -- pick and place glass_3 ----------------------------------------------------
          - type: sequence
            name: move_glass_3
            children:
              - {type: sampled_pose_set, name: reach_glass_3,
                 params: {sampler: side_grasp, args: {object: glass_3}}}
              - {type: hand, name: close_on_glass_3, params: {opening: 0.034}}
              - {type: grasp, name: grasp_glass_3, params: {object: glass_3}}
              - {type: sampled_pose_set, name: place_glass_3,
                 params: {sampler: place_clear_of_slide, args: {<<: *place, object: glass_3}}}
              - {type: hand, name: open_on_glass_3, params: {opening: 0.04}}
              - {type: release, name: release_glass_3, params: {object: glass_3}}
              - {type: cartesian_move, name: retreat_from_glass_3, params: *retreat}
          # -- pick and place glass_4 ----------------------------------------------------
          - type: sequence
            name: move_glass_4
            children:
              - {type: sampled_pose_set, name: reach_glass_4,
                 params: {sampler: side_grasp, args: {object: glass_4}}}
              - {type: hand, name: close_on_glass_4, params: {opening: 0.034}}
              - {type: grasp, name: grasp_glass_4, params: {object: glass_4}}
              - {type: sampled_pose_set, name: place_glass_4,
                 params: {sampler: place_clear_of_slide, args: {<<: *place, object: glass_4}}}
              - {type: hand, name: open_on_glass_4, params: {opening: 0.04}}
              - {type: release, name: release_glass_4, params: {object: glass_4}}
              - {type: cartesian_move, name: retreat_from_glass_4, params: *retreat}
          # -- slide the plate to the +x edge -------------------------------------------
          - type: sequence
            name: slide_plate
            children:
              - type: sampled_pose_set   # the hand pointing down just above the plate
                name: reach_plate_top
                params: {sampler: plate_top_contact, args: {object: plate, edge: "+x"}}
              - type: grasp              # virtual attach: the hand presses on the plate
                name: attach_plate
                params: {object: plate, max_distance: 0.08}
              - type: slide              # straight along the top, level and upright;
                name: slide_to_edge      # a glass in the way fails this edge
                params: {object: plate, edge: "+x", overhang_min: 0.06, overhang_max: 0.08}
              - {type: release, name: detach_plate, params: {object: plate}}
    # -- grasp the plate by its rim, over the overhang only ------------------------------
    - type: sequence
      name: grasp_plate
      children:
        - type: sampled_pose_set         # fingers above and below the overhanging rim
          name: reach_plate_rim
          params: {sampler: plate_edge_grasp, args: {object: plate}}
        - {type: hand, name: close_on_plate, params: {opening: 0.018}}
        - {type: grasp, name: grasp_plate_rim, params: {object: plate, max_distance: 0.12}}
        - {type: cartesian_move, name: lift_plate, params: {offset: [0.0, 0.0, 0.05]}}

defaults:
  strategy: mcts
  seed: 0
  budget: 3000
  time_limit: 120
