# An automata action (thesis §3.3.2, Fig. 3.9): take the glass to the OTHER table.
#
# The same two tables and glass as scenes/pick_and_place.yaml. The hierarchy is
# an automaton whose nodes are subactions; each configuration a node produces
# is routed on by the transition rules, which are predicates of that
# configuration. Here the robot first fetches the glass wherever it stands;
# where the base then is decides which delivery node runs:
#
#     start --always--> fetch --BaseNear(table_1)--> deliver_to_table_2 --On(glass, table_2)--> goal
#                             \--BaseNear(table_2)--> deliver_to_table_1 --On(glass, table_1)--> goal
#
# Move the glass to table_2 (e.g. pose: [2.9, 2.3, 0.626, 0, 0, 0]) and plan
# again: the same automaton takes the other path (the two colours of Fig. 3.9).
#
#     hcsp plan scenes/automata_tidy_glass.yaml [--seed 3]
#
# A rule's `when` is `always`, a registered predicate, a geometric atom of the
# domain (On, NextTo, RobotIsGrasping, Graspable, BaseNear with body names), or
# `not` one of those. Rules are tried in order; every rule that holds is an
# alternative (the automaton is a repetition of a parallel over the nodes the
# rules allow), and a configuration no rule accepts is a dead end.

name: automata_tidy_glass
description: >-
  Thesis §3.3.2: an automaton fetches the glass, then routes the configuration
  to the delivery node for the other table by where the base stands.

domain:
  type: manipulation
  params:
    robot:
      base: [-1.6, -1.4, 0.0]
      arm: null
      gripper: 0.04
    bodies:
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: table_2, urdf: "pybullet_data:table/table.urdf", pose: [2.6, 2.2, 0.0, 0, 0, 0]}
      - name: glass
        urdf: "assets:glass"
        pose: [0.5, 0.25, 0.626, 0, 0, 0]
        movable: true
    motion: {planner: rrtconnect, max_checks: 20000, time_limit: 5.0}

hierarchy:
  type: automata
  name: tidy
  params:
    transitions:
      - {from: start, to: fetch}
      - {from: fetch, to: deliver_to_table_2, when: "BaseNear(table_1)"}
      - {from: fetch, to: deliver_to_table_1, when: "BaseNear(table_2)"}
      - {from: deliver_to_table_2, to: goal, when: "On(glass, table_2)"}
      - {from: deliver_to_table_1, to: goal, when: "On(glass, table_1)"}
  children:
    - type: sequence               # node: drive to the glass and grasp it
      name: fetch
      children:
        - type: sampled_pose_set
          name: drive_to_glass
          params:
            sampler: base_near
            args: {target: glass, distance_min: 0.55, distance_max: 0.75}
        - type: sampled_pose_set
          name: reach_glass
          params: {sampler: side_grasp, args: {object: glass}}
        - type: hand
          name: close_hand
          params: {opening: 0.034}
        - type: grasp
          name: grasp_glass
          params: {object: glass}
        - type: plan_configuration
          name: tuck_arm
          params: {group: arm, goal: carry_side}
    - type: sequence               # node: carry it to table_2 and set it down
      name: deliver_to_table_2
      children:
        - type: sampled_pose_set
          name: drive_to_table_2
          params:
            sampler: base_near
            args: {target: table_2, distance_min: 0.45, distance_max: 0.8}
        - type: sampled_pose_set
          name: place_on_table_2
          params: {sampler: place_on_surface, args: {object: glass, surface: table_2}}
        - type: hand
          name: open_on_table_2
          params: {opening: 0.04}
        - type: release
          name: release_on_table_2
          params: {object: glass}
    - type: sequence               # node: carry it to table_1 and set it down
      name: deliver_to_table_1
      children:
        - type: sampled_pose_set
          name: drive_to_table_1
          params:
            sampler: base_near
            args: {target: table_1, distance_min: 0.45, distance_max: 0.8}
        - type: sampled_pose_set
          name: place_on_table_1
          params: {sampler: place_on_surface, args: {object: glass, surface: table_1}}
        - type: hand
          name: open_on_table_1
          params: {opening: 0.04}
        - type: release
          name: release_on_table_1
          params: {object: glass}

defaults:
  strategy: mcts
  seed: 0
  budget: 2000
  time_limit: 60
