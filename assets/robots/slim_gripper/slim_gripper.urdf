<?xml version="1.0" ?>
<!-- A slim two-finger gripper on a pole, sized like the PR2's hand (after
     pybullet_data's pr2_gripper.urdf: a 0.2 m pole of 1 cm radius, two 10 cm
     fingers turning about their knuckles), with collision boxes of our own.
     Frame: x out of the gripper along the pole; the fingers turn about z at
     x = 0.2 m, y = -+0.012 m, and close along y. Joint value q (rad): each
     finger's turn outwards; q = 0 is closed (4 mm between the pads). The gap
     between the pads at 8 cm along the fingers (hcsp's tool point): 3.6 cm at
     q = 0.2, 5.3 cm at 0.3, 10.9 cm at 0.6 (pybullet ray tests). -->
<robot name="slim_gripper">
  <material name="slim_grey"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="slim_dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <link name="slim_palm">
    <inertial>
      <origin rpy="0 0 0" xyz="0.1 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin rpy="0 1.5707963268 0" xyz="0.1 0 0"/>
      <geometry><cylinder length="0.2" radius="0.012"/></geometry>
      <material name="slim_grey"/>
    </visual>
    <collision>
      <origin rpy="0 1.5707963268 0" xyz="0.1 0 0"/>
      <geometry><cylinder length="0.2" radius="0.012"/></geometry>
    </collision>
    <visual>
      <origin rpy="0 0 0" xyz="0.19 0 0"/>
      <geometry><box size="0.03 0.04 0.025"/></geometry>
      <material name="slim_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.19 0 0"/>
      <geometry><box size="0.03 0.04 0.025"/></geometry>
    </collision>
  </link>
  <link name="slim_left_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.05 -0.005 0"/>
      <geometry><box size="0.1 0.01 0.02"/></geometry>
      <material name="slim_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.05 -0.005 0"/>
      <geometry><box size="0.1 0.01 0.02"/></geometry>
    </collision>
  </link>
  <link name="slim_right_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0.05 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0.05 0.005 0"/>
      <geometry><box size="0.1 0.01 0.02"/></geometry>
      <material name="slim_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0.05 0.005 0"/>
      <geometry><box size="0.1 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="slim_left_finger_joint" type="revolute">
    <parent link="slim_palm"/>
    <child link="slim_left_finger"/>
    <origin rpy="0 0 0" xyz="0.2 0.012 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" lower="0" upper="0.8" velocity="1.0"/>
  </joint>
  <joint name="slim_right_finger_joint" type="revolute">
    <parent link="slim_palm"/>
    <child link="slim_right_finger"/>
    <origin rpy="0 0 0" xyz="0.2 -0.012 0"/>
    <axis xyz="0 0 -1"/>
    <limit effort="50" lower="0" upper="0.8" velocity="1.0"/>
  </joint>
</robot>
