<?xml version="1.0"?>
<!--
  CICESE two-link direct-drive arm moving in a vertical plane: the arm of
  "A Robust Velocity Field Control" (Sec. VI).

  Convention (the paper's): joint angles measured from the downward vertical,
  task coordinates y1 = world x (horizontal), y2 = world z (vertical, up),
  origin on the shoulder axis, so that
      y = (l1 s1 + l2 s12, -l1 c1 - l2 c12).
  Both joints turn about world -y, which makes a positive angle move the tip
  towards +x.  Gravity is Pinocchio's default, -9.81 m/s^2 along z.

  Parameters (F. Reyes, R. Kelly, Mechatronics 2001; F. Reyes, Robotica 2011):
    l1 = l2 = 0.45 m, lc1 = 0.091 m, lc2 = 0.048 m,
    m1 = 23.902 kg, m2 = 3.880 kg, I1 = 1.266 kg m^2, I2 = 0.093 kg m^2
    (about the centre of mass, about the joint axis),
    viscous friction 2.288, 0.175 N m s/rad; Coulomb friction 7.17, 1.734 N m
    (best available estimate); torque limits 200 N m (DM1200-A) and
    15 N m (DM1015-B).
  The inertias about the two axes normal to the joint axis never enter the
  planar dynamics; they are set to plausible values that satisfy the
  triangle inequality.
-->
<robot name="cicese_2dof">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="link_blue"><color rgba="0.15 0.35 0.75 1.0"/></material>
  <material name="link_orange"><color rgba="0.90 0.50 0.10 1.0"/></material>
  <material name="motor_black"><color rgba="0.10 0.10 0.10 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0.10 -0.30" rpy="0 0 0"/>
      <geometry><box size="0.12 0.08 0.72"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="200.0" velocity="6.0"/>
    <dynamics damping="2.288" friction="7.17"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.091" rpy="0 0 0"/>
      <mass value="23.902"/>
      <inertia ixx="1.266" ixy="0" ixz="0" iyy="1.266" iyz="0" izz="0.05"/>
    </inertial>
    <visual>
      <origin xyz="0 0.04 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.09" length="0.08"/></geometry>
      <material name="motor_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><box size="0.06 0.03 0.45"/></geometry>
      <material name="link_blue"/>
    </visual>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="15.0" velocity="10.0"/>
    <dynamics damping="0.175" friction="1.734"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.048" rpy="0 0 0"/>
      <mass value="3.880"/>
      <inertia ixx="0.093" ixy="0" ixz="0" iyy="0.093" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.04 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="motor_black"/>
    </visual>
    <visual>
      <origin xyz="0 -0.04 -0.225" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.45"/></geometry>
      <material name="link_orange"/>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
  </joint>

  <link name="tip">
    <visual>
      <origin xyz="0 -0.04 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="motor_black"/>
    </visual>
  </link>
</robot>
