# The example plugin's scene: drive to the glass, grasp it from the plugin's ring
# of grasps, lift it straight up with the plugin's `lift` action.
#
#     pip install -e examples/plugin && hcsp plan examples/plugin/scenes/lift_glass.yaml
#     PYTHONPATH=examples/plugin hcsp plan examples/plugin/scenes/lift_glass.yaml \
#         --plugin hcsp_example_plugin          # without installing it
#
# `ring_grasp` and `lift` are plain names here, looked up in the registries the
# plugin filled (nothing in this file is imported or evaluated).

name: lift_glass
description: >-
  Example plugin: grasp a glass from a ring of approach directions (ring_grasp)
  and lift it 6 to 12 cm straight up (lift).

domain:
  type: manipulation
  params:
    robot: {base: [-1.6, -1.4, 0.0]}
    bodies:
      - {name: table_1, urdf: "pybullet_data:table/table.urdf", pose: [0.0, 0.0, 0.0, 0, 0, 0]}
      - {name: glass, urdf: "assets:glass", pose: [0.5, 0.25, 0.626, 0, 0, 0], movable: true}

hierarchy:
  type: sequence
  name: lift_glass
  children:
    - type: sampled_pose_set
      name: drive_to_glass
      params:
        sampler: base_near
        args: {target: glass, distance_min: 0.55, distance_max: 0.75}
    - type: sampled_pose_set
      name: reach_glass
      params:
        sampler: ring_grasp                 # from the plugin
        args: {object: glass, count: 12, height: 0.5}
    - type: hand
      name: close_hand
      params: {opening: 0.034}
    - type: grasp
      name: grasp_glass
      params: {object: glass}
    - type: lift                            # from the plugin
      name: lift_up
      params: {object: glass, height_min: 0.06, height_max: 0.12}

defaults:
  strategy: mcts
  seed: 0
  budget: 500
  time_limit: 60
