# The default robot: pybullet_data's Franka Panda on a planar base of our own
# (a 0.56 x 0.56 x 0.30 m box; panda_link0 on its top at (0.12, 0, 0.30)).
# The format: docs/robots.md (hcsp/domains/manipulation/robot_description.py).
urdf: pybullet_data:franka_panda/panda.urdf
name: mobile_panda
base:
  type: planar
  mount: [0.12, 0.0, 0.30, 0, 0, 0]
  box: [0.56, 0.56, 0.30]
  mass: 40.0
  range: 10.0
arm: {base_link: panda_link0, tip_link: panda_hand}
tool:
  link: panda_hand
  offset: [0, 0, 0.1034, 0, 0, 0]   # between the fingertip pads, as MoveIt's panda_hand_tcp
gripper:
  joints:                           # [open, closed]: each finger's opening (m)
    panda_finger_joint1: [0.04, 0.0]
    panda_finger_joint2: [0.04, 0.0]
configurations:
  # driving: the arm folded over the base, every link within 0.33 m of its axis
  tuck: [0.0, -1.45, 0.0, -2.65, 0.0, 0.8, 0.785]
  # neutral: elbow up, hand in front pointing down (the allowed-contact configuration)
  ready: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  # carrying close to the base: tool z forward and x up (an upright object held from
  # the side), or pointing down (held from above)
  carry_side: [0.0, -1.6, 0.0, -2.87, 0.0, 2.8, 0.785]
  carry_top: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  carry:
    - [0.0, -1.6, 0.0, -2.87, 0.0, 2.8, 0.785]
    - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
acm_configuration: ready
