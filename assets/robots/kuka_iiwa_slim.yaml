# pybullet_data's KUKA LBR iiwa 7 on a planar base, as kuka_iiwa.yaml, with a slim
# two-finger gripper sized like the PR2's hand instead of the WSG 50
# (assets/robots/slim_gripper/slim_gripper.urdf: a 1.2 cm pole, 10 cm fingers turning
# about their knuckles). For grasps from the side between close neighbours: the
# hand is 2.4 cm wide for its first 20 cm behind the knuckles.
urdf: pybullet_data:kuka_iiwa/model.urdf
name: mobile_iiwa_slim
attach:
  - urdf: slim_gripper/slim_gripper.urdf   # relative to this file
    parent: lbr_iiwa_link_7
    pose: [0, 0, 0.045, 0, -1.5707963268, 0]   # the pole out of the flange face
base:
  type: planar
  mount: [0.1, 0.0, 0.40, 0, 0, 0]
  box: [0.60, 0.50, 0.40]
  mass: 60.0
  link: base_link
arm: {base_link: lbr_iiwa_link_0, tip_link: lbr_iiwa_link_7}
tool:
  link: slim_palm
  # 8 cm along the fingers from the knuckles; z along the pole, y along the closing
  offset: [0.28, 0, 0, 0, 1.5707963268, 0]
gripper:
  joints:                                  # [open, closed] (rad, each finger's turn)
    slim_left_finger_joint: [0.6, 0.0]
    slim_right_finger_joint: [0.6, 0.0]
configurations:
  tuck: [0.0, -0.35, 0.0, 2.0, 0.0, -1.1, 0.0]
  ready: [-0.207, 0.248, 0.265, -1.372, -0.064, 1.530, 1.624]
  carry_top: [-0.280, -0.076, 0.252, -1.334, 0.020, 1.881, 1.548]
  carry: [[-0.280, -0.076, 0.252, -1.334, 0.020, 1.881, 1.548]]
acm_configuration: ready
