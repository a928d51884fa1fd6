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
  tuck: [0.0, -0.35, 0.0, 2.0, 0.0, -1.1, 0.0]
  ready: [0.0, 0.6, 0.0, -1.2, 0.0, -1.3, 0.0]
  carry: [0.0, -0.35, 0.0, 2.0, 0.0, -1.1, 0.0]
acm_configuration: ready
