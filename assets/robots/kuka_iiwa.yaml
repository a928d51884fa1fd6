# pybullet_data's KUKA LBR iiwa 7 on a planar base (like KUKA's KMR iiwa), with a
# WSG 50 parallel gripper composed onto its flange from pybullet_data's gripper
# meshes (assets/robots/wsg50/wsg50.urdf). Everything inline (no SRDF).
urdf: pybullet_data:kuka_iiwa/model.urdf
name: mobile_iiwa
attach:
  - urdf: wsg50/wsg50.urdf          # relative to this file
    parent: lbr_iiwa_link_7
    pose: [0, 0, 0.045, 0, 0, 0]    # on the flange face
base:
  type: planar
  mount: [0.1, 0.0, 0.40, 0, 0, 0]
  box: [0.60, 0.50, 0.40]
  mass: 60.0
  link: base_link
arm: {base_link: lbr_iiwa_link_0, tip_link: lbr_iiwa_link_7}
tool:
  link: wsg50_base_link
  offset: [0, 0, 0.125, 0, 0, 1.5707963268]   # between the pads; y along the fingers' travel
gripper:
  joints:
    wsg50_left_finger_joint: [0.0, 0.05]     # [open, closed] (m of travel per finger)
configurations:
  # driving: folded over the base box, the gripper above its rear half
  tuck: [0.0, -0.35, 0.0, 2.0, 0.0, -1.1, 0.0]
  # the gripper pointing down 0.6 m in front of the base centre, 0.9 m up (the
  # allowed-contact configuration)
  ready: [-0.207, 0.248, 0.265, -1.372, -0.064, 1.530, 1.624]
  # carrying an upright object held from above: the gripper pointing down 0.45 m
  # in front of the base centre, 1.05 m up
  carry_top: [-0.280, -0.076, 0.252, -1.334, 0.020, 1.881, 1.548]
  carry: [[-0.280, -0.076, 0.252, -1.334, 0.020, 1.881, 1.548]]
acm_configuration: ready
