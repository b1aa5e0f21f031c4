<?xml version="1.0"?>
<!--
  Planar 2-DOF arm of the paper's section 4 (Zanchettin, Lacevic, Rocco), eq 16.

  Two uniform thin rods of length 1 m and mass 1 kg moving in the horizontal x-y plane:
  both revolute axes are vertical (z), so gravity (along -z) does no work and g(q) = 0.

  Kinematics: joint1 at the origin of base_link; joint2 at (1, 0, 0) in link1's frame;
  the fixed end-effector frame "tool" at (1, 0, 0) in link2's frame. Each rod lies along
  its link's x axis, centre of mass at (0.5, 0, 0).

  Inertia (the dynamics of eq 16): thin rod about its centre, m l^2 / 12 = 1/12 kg m^2 about
  y and z (perpendicular to the rod). ixx (about the rod's own axis) is 1e-6 instead of 0
  only to keep the tensor strictly positive definite for the simulator; with both joint axes
  along z it does not enter B(q) at all, which is exactly
    B11 = 5/3 + cos q2,  B12 = 1/3 + 0.5 cos q2,  B22 = 1/3
  (eq 16 as printed has B11 = 1/6 + 1.5 cos q2, a typo: see DESIGN.md, "Known traps").

  Geometry: visual shapes are 1 m x 4 cm x 4 cm boxes along each rod; collision shapes are
  capsules of radius 2 cm whose axes are the rods (the wire model of the danger field), so
  that distances have a closed form (dfgym.distances). Neither defines the inertia (load with
  URDF_USE_INERTIA_FROM_FILE). The base and tool links are massless, with explicit zero
  inertial blocks (without one PyBullet gives a link 1 kg), and have no geometry.

  Limits (our choice; the paper gives none):
    joint1: [-pi, pi] rad (a full turn of the shoulder);
    joint2: [-2.9, 2.9] rad, stopping about 14 degrees short of folding link2 back onto link1;
    velocity 10 rad/s and effort 50 N m on both joints (the controllers of section 4, with
    gamma = 10 and K_D = 10 I, ask for torques of the order of 10 N m).
-->
<robot name="planar_2dof">
  <link name="base_link">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="10" effort="50"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.04 0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.02" length="1.0"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="10" effort="50"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.04 0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.02" length="1.0"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
