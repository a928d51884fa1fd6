# pybullet_data's UFactory xArm 6 with its gripper, on a fixed base; the arm, the
# gripper and the home state come from the SRDF (assets/robots/xarm6/xarm6.srdf).
urdf: pybullet_data:xarm/xarm6_with_gripper.urdf
srdf: xarm6/xarm6.srdf
name: xarm6
base:
  type: fixed
  pose: [0, 0, 0, 0, 0, 0]          # a scene places it with robot.description or its own file
tool:
  offset: [0, 0, 0.15, 0, 0, 0]     # between the finger pads (z out of the gripper)
configurations:
  tuck: [0.0, -0.6, -0.9, 0.0, 1.5, 0.0]
  ready: [0.0, 0.0, -1.2, 0.0, 1.2, 0.0]
acm_configuration: ready
